//! `kitfleet pddl ...`: PDDL generated from the ontology.

use anyhow::Context as _;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ontology::{pddl, soap, workstation};

/// PDDL generation commands.
#[derive(Subcommand)]
pub enum PddlCommand {
    /// Write the PDDL domain generated from the SOAP ontology.
    Domain(DomainArgs),
    /// Write the PDDL problem generated from an init and a goal workstation file.
    Problem(ProblemArgs),
}

/// Arguments of `pddl domain`.
#[derive(Args)]
pub struct DomainArgs {
    /// The SOAP ontology [default: NIST's soapInstances.xml, shipped with kitfleet].
    #[arg(long)]
    soap: Option<PathBuf>,
    /// Write here instead of standard output.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

/// Arguments of `pddl problem`.
#[derive(Args)]
pub struct ProblemArgs {
    /// The init workstation [default: NIST's kittingInstancesInit1.xml].
    #[arg(long)]
    init: Option<PathBuf>,
    /// The goal workstation [default: NIST's kittingInstancesGoal1.xml].
    #[arg(long)]
    goal: Option<PathBuf>,
    /// The SOAP ontology whose domain the problem is for [default: NIST's soapInstances.xml].
    #[arg(long)]
    soap: Option<PathBuf>,
    /// Write here instead of standard output.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

/// Run a `pddl` subcommand.
pub fn run(cmd: PddlCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        PddlCommand::Domain(a) => {
            let domain = load_domain(a.soap)?;
            write(a.output.as_deref(), &domain.to_string())?;
        }
        PddlCommand::Problem(a) => {
            let domain = load_domain(a.soap)?;
            let init = workstation_file(a.init, crate::nist::INIT1)?;
            let goal = workstation_file(a.goal, crate::nist::GOAL1)?;
            let problem = pddl::problem_from_workstations(&init, &goal, &domain)?;
            write(a.output.as_deref(), &problem.to_string())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// NIST's file `rel` under el-robotics-core, from the copy shipped with kitfleet.
fn nist(rel: &str) -> anyhow::Result<PathBuf> {
    Ok(crate::nist::default_dir()?.join(rel))
}

fn load_domain(soap_path: Option<PathBuf>) -> anyhow::Result<pddl::ast::Domain> {
    let path = match soap_path {
        Some(p) => p,
        None => nist(crate::nist::SOAP)?,
    };
    Ok(pddl::domain_from_soap(&soap::load_file(&path)?))
}

fn workstation_file(
    path: Option<PathBuf>,
    default: &str,
) -> anyhow::Result<workstation::Workstation> {
    let path = match path {
        Some(p) => p,
        None => nist(default)?,
    };
    Ok(workstation::load_file(&path)?)
}

fn write(output: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match output {
        Some(p) => std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
