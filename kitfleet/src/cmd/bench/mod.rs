//! `kitfleet bench ...`: benchmarks that print their figure beside a baseline, in one run.

mod orchestrate;
mod planner;

use clap::Subcommand;
use std::process::ExitCode;

/// Benchmarks.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// Planner speed and plan length against Fast Downward and ENHSP.
    Planner(planner::PlannerBenchArgs),
    /// Kit assignment across cells in simulated time: quickest finish against round-robin.
    Orchestrate(orchestrate::OrchestrateBenchArgs),
}

/// Run a benchmark.
pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Planner(a) => planner::run(a),
        BenchCommand::Orchestrate(a) => orchestrate::run(a),
    }
}
