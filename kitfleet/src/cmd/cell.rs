//! `kitfleet cell ...`.

use clap::Subcommand;
use std::process::ExitCode;

/// Cell agent commands.
#[derive(Subcommand)]
pub enum CellCommand {
    /// Not implemented yet.
    Run,
}

/// Run a `cell` subcommand.
pub fn run(_cmd: CellCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
