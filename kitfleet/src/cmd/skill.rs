//! `kitfleet skill ...`.

use clap::Subcommand;
use std::process::ExitCode;

/// Skill commands.
#[derive(Subcommand)]
pub enum SkillCommand {
    /// Not implemented yet.
    List,
}

/// Run a `skill` subcommand.
pub fn run(_cmd: SkillCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
