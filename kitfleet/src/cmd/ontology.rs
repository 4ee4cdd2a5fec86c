//! `kitfleet ontology ...`: loading and checking documents.

use clap::Subcommand;
use std::process::ExitCode;

/// Ontology commands.
#[derive(Subcommand)]
pub enum OntologyCommand {
    /// Check files; exit non-zero with precise errors if any is invalid.
    Check {
        /// Files to check.
        files: Vec<std::path::PathBuf>,
    },
}

/// Run an `ontology` subcommand.
pub fn run(_cmd: OntologyCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
