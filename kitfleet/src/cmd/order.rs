//! `kitfleet order ...`: submit kit orders and follow them, through the orchestrator.

use clap::Subcommand;
use std::process::ExitCode;

/// Order commands.
#[derive(Subcommand)]
pub enum OrderCommand {
    /// Submit an order (not yet).
    Submit,
}

/// Run an `order` subcommand.
pub fn run(_cmd: OrderCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("order: not yet")
}
