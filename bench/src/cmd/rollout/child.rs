//! The one-agent child process whose resident memory `bench rollout` reports: a real
//! `kitfleet` process that joins the fleet with a FleetLink and a SkillHandle, exactly as
//! `kitfleet cell run` does, but with no CRCL cell behind it (BuildKit's world model and
//! robot link are not part of what a skill rollout costs).
//!
//! Protocol with the parent, one line each on stdout: `applied <set hash>` every time a set is
//! swapped in. The child leaves the fleet and exits when its stdin closes.

use std::io::Write;
use std::process::ExitCode;
use std::sync::{Arc, RwLock};

use anyhow::Context;
use cell_agent::buildkit::SkillHandle;
use cell_agent::fleet::FleetLink;
use ontology::skill::SkillSet;
use tokio::io::AsyncReadExt;
use wire::FleetKeys;

/// The cell name the child joins as.
pub const CELL: &str = "rss-probe";

/// Join `fleet` through `endpoint` as [`CELL`]; report each applied set; leave on stdin EOF.
pub fn run(endpoint: &str, fleet: &str) -> anyhow::Result<ExitCode> {
    let rt = crate::measure::runtime()?;
    rt.block_on(agent(endpoint, fleet))
}

async fn agent(endpoint: &str, fleet: &str) -> anyhow::Result<ExitCode> {
    let keys = FleetKeys::new(fleet).context("--fleet")?;
    let config = wire::config::loopback(None, &[endpoint.to_string()])?;
    let session = wire::session::open(config).await?;
    let handle: SkillHandle = Arc::new(RwLock::new(Arc::new(SkillSet::default())));
    let link = FleetLink::start(&session, &keys, CELL, handle).await?;
    let mut applied = link.watch_applied();
    let reporter = tokio::spawn(async move {
        while applied.changed().await.is_ok() {
            let hash = applied.borrow_and_update().as_ref().map(|s| s.hash.clone());
            if let Some(hash) = hash {
                let mut out = std::io::stdout().lock();
                // The parent going away is the only way this fails; stdin EOF follows.
                let _ = writeln!(out, "applied {hash}").and_then(|()| out.flush());
            }
        }
    });
    // Stdin closing is the parent's signal to leave (it also covers the parent dying).
    let mut sink = Vec::new();
    let _ = tokio::io::stdin().read_to_end(&mut sink).await;
    reporter.abort();
    link.close().await?;
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    Ok(ExitCode::SUCCESS)
}
