//! `kitfleet bench ...`: benchmarks that print their figure beside a baseline, in one run. The
//! `kitfleet` binary parses these arguments and forwards them here.

mod faults;
mod orchestrate;
mod planner;
mod planner_runs;
mod rollout;
mod verify;

use clap::Subcommand;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Writes NIST's init and goal workstations (with their schema) under a folder and returns
/// their paths: the `kitfleet` binary embeds them, so that its faults bench runs from an
/// installed binary with nothing beside it.
pub type NistWorkstations = fn(&Path) -> anyhow::Result<(PathBuf, PathBuf)>;

/// Benchmarks.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// Planner speed and plan length against Fast Downward and ENHSP.
    Planner(planner::PlannerBenchArgs),
    /// Kit assignment across cells in simulated time: quickest finish against round-robin.
    Orchestrate(orchestrate::OrchestrateBenchArgs),
    /// Cost of verifying one action's preconditions and effects, BVH against all-pairs.
    Verify(verify::VerifyBenchArgs),
    /// Skill push to every cell applied (p50/p99/max) against a raw Zenoh fan-out.
    Rollout(rollout::RolloutBenchArgs),
    /// BuildKit under ARIAC's faults and vision noise, beside the blind baseline.
    Faults(faults::FaultsBenchArgs),
}

/// Run a benchmark; `nist` writes the workstations the faults bench runs on.
pub fn run(cmd: BenchCommand, nist: NistWorkstations) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Planner(a) => planner::run(a),
        BenchCommand::Orchestrate(a) => orchestrate::run(a),
        BenchCommand::Verify(a) => verify::run(a),
        BenchCommand::Rollout(a) => rollout::run(a),
        BenchCommand::Faults(a) => faults::run(a, nist),
    }
}
