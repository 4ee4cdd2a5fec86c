//! `kitfleet kb ...`.

use clap::Subcommand;
use std::process::ExitCode;

/// Knowledge-base commands.
#[derive(Subcommand)]
pub enum KbCommand {
    /// Not implemented yet.
    Serve,
}

/// Run a `kb` subcommand.
pub fn run(_cmd: KbCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
