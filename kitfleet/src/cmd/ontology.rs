//! `kitfleet ontology check`: load every document as the fleet would, and report what is wrong;
//! `ontology push|list|show` ([`super::ontology_kb`]): the fleet's workstations and kit designs
//! in kb-store.

use clap::Subcommand;
use ontology::skill::{SkillDocument, SkillSet};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Ontology commands.
#[derive(Subcommand)]
pub enum OntologyCommand {
    /// Check workstation, SOAP and skill files; exit non-zero with file:line:col errors.
    ///
    /// Skill documents are checked together, on top of the shipped kitting skill set (a given
    /// document replaces the shipped one of the same name), as a push to the fleet would be.
    Check {
        /// Files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Push workstation files to kb-store (goals define kit designs); `--cell ID` binds cells
    /// to the pushed workstation. All are stored or none, errors as file:line:col.
    Push(super::ontology_kb::PushArgs),
    /// List the current version of every workstation document kb-store holds.
    List(super::ontology_kb::ListArgs),
    /// Print one workstation document (the current version, or `--version N`).
    Show(super::ontology_kb::ShowArgs),
}

/// What a file turned out to be.
enum Kind {
    Workstation,
    Soap,
    Skill,
}

/// Run an `ontology` subcommand.
pub fn run(cmd: OntologyCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        OntologyCommand::Check { files } => check(&files),
        OntologyCommand::Push(a) => super::ontology_kb::push(a),
        OntologyCommand::List(a) => super::ontology_kb::list(a),
        OntologyCommand::Show(a) => super::ontology_kb::show(a),
    }
}

/// `ontology check`.
fn check(files: &[PathBuf]) -> anyhow::Result<ExitCode> {
    let mut failures = 0usize;
    let mut skills: Vec<(PathBuf, SkillDocument)> = Vec::new();
    for file in files {
        match check_one(file) {
            Ok(Some(doc)) => skills.push((file.clone(), doc)),
            Ok(None) => {}
            Err(messages) => {
                failures += messages.len();
                messages.iter().for_each(|m| eprintln!("{m}"));
            }
        }
    }
    if !skills.is_empty() {
        failures += check_skill_set(skills);
    }
    if failures == 0 {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("{failures} problem(s) found");
        Ok(ExitCode::FAILURE)
    }
}

/// Load one file; a skill document is returned for the set-wide check.
fn check_one(file: &Path) -> Result<Option<SkillDocument>, Vec<String>> {
    let kind = kind_of(file).map_err(|e| vec![e])?;
    match kind {
        Kind::Workstation => ontology::workstation::load_file(file)
            .map(|ws| {
                println!(
                    "ok  {}: workstation {} ({} objects, {} SKUs, {} kit designs)",
                    file.display(),
                    ws.name,
                    ws.objects.len(),
                    ws.skus.len(),
                    ws.kit_designs.len()
                );
                None
            })
            .map_err(|e| vec![e.to_string()]),
        Kind::Soap => ontology::soap::load_file(file)
            .map(|soap| {
                println!(
                    "ok  {}: SOAP domain {} ({} predicates, {} actions)",
                    file.display(),
                    soap.name,
                    soap.predicates.len(),
                    soap.actions.len()
                );
                None
            })
            .map_err(|e| vec![e.to_string()]),
        Kind::Skill => ontology::skill::parse_file(file)
            .map(Some)
            .map_err(|e| vec![e.to_string()]),
    }
}

/// Decide what a file is from its root element.
fn kind_of(file: &Path) -> Result<Kind, String> {
    let doc = ontology::xml::parse_file(file).map_err(|e| e.to_string())?;
    Ok(match doc.root.name.as_str() {
        "SOAP" => Kind::Soap,
        "SkillDocument" => Kind::Skill,
        _ => Kind::Workstation,
    })
}

/// Validate the given skill documents together, on top of the shipped set; returns the
/// error count. All documents go in at once so that their order on the command line is free.
fn check_skill_set(given: Vec<(PathBuf, SkillDocument)>) -> usize {
    let mut docs: Vec<SkillDocument> = match ontology::skill::shipped() {
        Ok(set) => set.documents().iter().map(|d| (**d).clone()).collect(),
        Err(errors) => {
            errors.iter().for_each(|e| eprintln!("{e}"));
            return errors.len();
        }
    };
    for (_, doc) in &given {
        match docs.iter().position(|d| d.name == doc.name) {
            Some(i) => docs[i] = doc.clone(),
            None => docs.push(doc.clone()),
        }
    }
    match SkillSet::from_documents(docs) {
        Ok(_) => {
            for (file, _) in &given {
                println!("ok  {}: skill document", file.display());
            }
            0
        }
        Err(errors) => {
            errors.iter().for_each(|e| eprintln!("{e}"));
            errors.len()
        }
    }
}
