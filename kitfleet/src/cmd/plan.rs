//! `kitfleet plan` and `kitfleet validate-plan`.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `kitfleet plan`.
#[derive(Args)]
pub struct PlanArgs {
    /// PDDL domain file.
    pub domain: PathBuf,
    /// PDDL problem file.
    pub problem: PathBuf,
}

/// Arguments of `kitfleet validate-plan`.
#[derive(Args)]
pub struct ValidatePlanArgs {
    /// PDDL domain file.
    pub domain: PathBuf,
    /// PDDL problem file.
    pub problem: PathBuf,
    /// Plan file in IPC format.
    pub plan: PathBuf,
}

/// Run `kitfleet plan`.
pub fn run_plan(_args: PlanArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}

/// Run `kitfleet validate-plan`.
pub fn run_validate(_args: ValidatePlanArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
