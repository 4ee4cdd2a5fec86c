//! `kitfleet pddl ...`: PDDL generated from the ontology.

use clap::Subcommand;
use std::process::ExitCode;

/// PDDL generation commands.
#[derive(Subcommand)]
pub enum PddlCommand {
    /// Write the PDDL domain generated from the SOAP ontology.
    Domain,
}

/// Run a `pddl` subcommand.
pub fn run(_cmd: PddlCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not implemented yet")
}
