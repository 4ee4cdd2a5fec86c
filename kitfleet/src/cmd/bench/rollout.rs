//! `kitfleet bench rollout`: skill push to every cell applied, against a raw Zenoh fan-out.

use clap::Args;
use std::process::ExitCode;

/// `kitfleet bench rollout`.
#[derive(Args)]
pub struct RolloutBenchArgs {}

/// Run the benchmark.
pub fn run(_args: RolloutBenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("bench rollout: not yet")
}
