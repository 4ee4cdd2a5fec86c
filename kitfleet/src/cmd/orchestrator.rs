//! `kitfleet orchestrator ...`: the orchestrator service.

use clap::{Args, Subcommand};
use std::process::ExitCode;

use super::fleet_args::FleetArgs;

/// Orchestrator commands.
#[derive(Subcommand)]
pub enum OrchestratorCommand {
    /// Serve the orders queryable and assign kits across the fleet's cells.
    Serve(ServeArgs),
}

/// `kitfleet orchestrator serve`.
#[derive(Args)]
pub struct ServeArgs {
    #[command(flatten)]
    fleet: FleetArgs,
}

/// Run an `orchestrator` subcommand.
pub fn run(cmd: OrchestratorCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        OrchestratorCommand::Serve(_) => anyhow::bail!("orchestrator serve: not yet"),
    }
}
