//! `kitfleet bench planner`.

use clap::Args;
use std::process::ExitCode;

/// Arguments of `kitfleet bench planner`.
#[derive(Args)]
pub struct PlannerBenchArgs {}

/// Run the planner benchmark.
pub fn run(_args: PlannerBenchArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
