//! `kitfleet sim ...`: the simulated kitting workcell.

use clap::Subcommand;
use std::process::ExitCode;

/// Simulator commands.
#[derive(Subcommand)]
pub enum SimCommand {
    /// Serve CRCL over TCP for a simulated cell built from a workstation file.
    Serve,
}

/// Run a `sim` subcommand.
pub fn run(_cmd: SimCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
