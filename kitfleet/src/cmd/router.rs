//! `kitfleet router`: a bare Zenoh router for a host without kb-store, so that the host's
//! processes (and other hosts' routers) have somewhere to meet.

use std::process::ExitCode;

use clap::Args;
use wire::HostRole;

use super::fleet_args::{FleetArgs, runtime, shutdown};

/// `kitfleet router`.
#[derive(Args)]
pub struct RouterArgs {
    /// Where to listen (default: the host's router endpoint) and which routers to join.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Run the router until Ctrl-C or SIGTERM.
pub fn run(args: RouterArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(async {
        let security = args
            .fleet
            .security(trust::Identity::Router("main".into()))?;
        let (_, session) = args.fleet.open_as(HostRole::Router, &security).await?;
        let listening = args.fleet.listen.clone();
        let shown = if listening.is_empty() {
            vec![wire::config::host_router()]
        } else {
            listening
        };
        eprintln!(
            "kitfleet router {} listening on {}",
            session.zid(),
            shown.join(", ")
        );
        shutdown().await?;
        session
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
        Ok(ExitCode::SUCCESS)
    })
}
