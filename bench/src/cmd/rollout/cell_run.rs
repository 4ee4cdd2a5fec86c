//! The memory of a real agent: a `kitfleet cell run --kit` process that joins the bench's
//! fleet, takes kb-store's skill set, builds NIST's kit a2b1c1 against a `kitfleet sim serve`
//! process over CRCL and exits. Its peak resident memory is `planner::external::run_command`'s
//! (the process's own, not the bench's), so it covers the whole life of the process: joining,
//! planning, every action and its checks, and the verification report.

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use anyhow::Context;
use tokio::io::{AsyncBufReadExt, BufReader};

/// The cell name the measured agent and its sim use on the fleet.
const CELL: &str = "rss-cell";
/// NIST's kit design in `kittingInstancesGoal1.xml`.
pub const DESIGN: &str = "kit_design_a2b1c1";
/// NIST's init workstation, under an el-robotics-core folder.
const INIT: &str = "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml";
/// NIST's goal workstation (the kit built), under an el-robotics-core folder.
const GOAL: &str = "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesGoal1.xml";
/// A kit takes about a second with an instant sim; this only catches a hang.
const KIT_TIMEOUT: Duration = Duration::from_secs(180);

/// Peak resident memory, in KiB, of one `cell run --kit` on the fleet behind `endpoint`.
pub async fn peak_kib(endpoint: &str, fleet: &str, nist: &Path) -> anyhow::Result<i64> {
    let init = nist.join(INIT);
    let goal = nist.join(GOAL);
    for file in [&init, &goal] {
        anyhow::ensure!(
            file.is_file(),
            "{} not found: run the bench from the repository's root, or give --nist-dir",
            file.display()
        );
    }
    let exe = std::env::current_exe().context("finding the kitfleet binary")?;
    let scratch = std::env::temp_dir().join(format!("kitfleet-bench-cell-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).with_context(|| format!("creating {}", scratch.display()))?;
    let peak = build_one_kit(&exe, &init, &goal, &scratch, endpoint, fleet).await;
    // The cell's world model is the bench's scratch; a leftover one would only waste disk.
    let _ = std::fs::remove_dir_all(&scratch);
    peak
}

/// Start the sim, run the cell to its end, stop the sim; the cell's peak RSS in KiB.
async fn build_one_kit(
    exe: &Path,
    init: &Path,
    goal: &Path,
    scratch: &Path,
    endpoint: &str,
    fleet: &str,
) -> anyhow::Result<i64> {
    let fleet_flags = ["--fleet", fleet, "--mode", "peer", "--insecure"];
    // Peers do not route between two other peers: the sim listens, and the cell connects to
    // it as well as to kb-store's session (a fleet's router does this in production).
    let mut sim = tokio::process::Command::new(exe)
        .args([
            "sim",
            "serve",
            "--port",
            "0",
            "--time-scale",
            "instant",
            "--cell",
            CELL,
        ])
        .arg("--workstation")
        .arg(init)
        .args(["--listen", "tcp/127.0.0.1:0", "--connect", endpoint])
        .args(fleet_flags)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .context("starting `kitfleet sim serve`")?;
    let stderr = sim.stderr.take().context("the sim's stderr")?;
    let started = tokio::time::timeout(KIT_TIMEOUT, sim_started(stderr))
        .await
        .context("waiting for the sim to serve CRCL")??;

    let mut cell = std::process::Command::new(exe);
    cell.args(["cell", "run", "--kit", DESIGN, "--cell", CELL])
        .args(["--crcl", &started.crcl])
        .args(["--connect", endpoint, "--connect", &started.zenoh])
        .arg("--workstation")
        .arg(init)
        .arg("--goal")
        .arg(goal)
        .arg("--db")
        .arg(scratch.join("cell.sqlite"))
        .arg("--data")
        .arg(scratch)
        .args(fleet_flags);
    let stats = tokio::task::spawn_blocking(move || {
        planner::external::run_command(&mut cell, Some(KIT_TIMEOUT))
    })
    .await
    .context("the cell run's waiting thread")??;
    sim.kill().await.context("stopping the sim")?;
    anyhow::ensure!(
        stats.exit_code == Some(0) && stats.output_tail.contains(&format!("built {DESIGN}")),
        "`kitfleet cell run --kit {DESIGN}` did not build the kit (exit {:?}, timed out: {}):\n{}",
        stats.exit_code,
        stats.timed_out,
        stats.output_tail
    );
    Ok(stats.max_rss_kib)
}

/// Where a started sim serves: CRCL's `HOST:PORT` and its Zenoh loopback endpoint.
struct SimStarted {
    crcl: String,
    zenoh: String,
}

/// Read a sim's start-up lines from its stderr until both addresses are known; the rest of
/// the stream is drained so the sim never blocks on a full pipe.
async fn sim_started(stderr: tokio::process::ChildStderr) -> anyhow::Result<SimStarted> {
    let mut lines = BufReader::new(stderr).lines();
    let (mut crcl, mut zenoh) = (None, None);
    while let Some(line) = lines.next_line().await? {
        if let Some((_, rest)) = line.split_once(sim_cell::net::crcl::SERVING_LINE) {
            crcl = rest.split(',').next().map(|a| a.trim().to_string());
        }
        if let Some((_, rest)) = line.split_once(wire::session::LISTENING_LINE) {
            zenoh = wire::session::loopback_endpoint_in(rest);
        }
        if let (Some(crcl), Some(zenoh)) = (&crcl, &zenoh) {
            let started = SimStarted {
                crcl: crcl.clone(),
                zenoh: zenoh.clone(),
            };
            tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
            return Ok(started);
        }
    }
    anyhow::bail!("the sim exited before naming its CRCL and Zenoh addresses")
}
