//! `kitfleet bench ...`: benchmarks that print their figure beside a baseline, in one run.

mod planner;

use clap::Subcommand;
use std::process::ExitCode;

/// Benchmarks.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// Planner speed and plan length against Fast Downward and ENHSP.
    Planner(planner::PlannerBenchArgs),
}

/// Run a benchmark.
pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Planner(a) => planner::run(a),
    }
}
