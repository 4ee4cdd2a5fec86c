//! kitfleet skill documents (the paper's 2014 extension, sections 2 and 4): system constants,
//! functional predicates, intermediate state relations, predicates, robot and vision actions.
//!
//! The format is XML in the namespace `urn:kitfleet:skills`, described by
//! `ontology/schema/kitfleet-skills.xsd`. Only the basis set of primitives (`basis`) is code;
//! every ISR, predicate and action is data. `parse_str` checks a document's own structure and
//! its basis-set names; `SkillSet` merges documents and checks every reference across them.

pub mod basis;
mod cycles;
mod error;
mod model;
mod parse;
mod pddl;
mod set;
pub mod tolerance;
pub mod types;
mod validate;

pub use error::{SkillError, SkillProblem};
pub use model::*;
pub use parse::{NAMESPACE, parse_file, parse_str};
pub use pddl::DOMAIN_NAME;
pub use set::{SkillSet, set_hash};
pub use tolerance::SensingTolerance;

/// A map keyed by names from skill documents: every cell validates the whole set on each push,
/// and SipHash's DoS resistance buys nothing for names an operator pushed.
type NameMap<K, V> = std::collections::HashMap<K, V, foldhash::fast::RandomState>;

/// The directory of the shipped kitting skill set (`ontology/skills`).
pub fn shipped_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("skills")
}

/// Parse every `*.xml` directly in `dir`, in file-name order; all parse errors are returned.
pub fn parse_dir(dir: &std::path::Path) -> Result<Vec<SkillDocument>, Vec<SkillError>> {
    let label = dir.display().to_string();
    let entries = std::fs::read_dir(dir).map_err(|e| {
        vec![SkillError::new(
            &crate::xml::SourceLoc {
                file: label.clone(),
                pos: Default::default(),
            },
            SkillProblem::Structure(format!("cannot read directory: {e}")),
        )]
    })?;
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "xml"))
        .collect();
    paths.sort();
    let (docs, errors): (Vec<_>, Vec<_>) =
        paths.iter().map(|p| parse_file(p)).partition(Result::is_ok);
    if errors.is_empty() {
        Ok(docs.into_iter().filter_map(Result::ok).collect())
    } else {
        Err(errors.into_iter().filter_map(Result::err).collect())
    }
}

/// The shipped kitting skill set (`ontology/skills/*.xml`), merged and validated.
pub fn shipped() -> Result<SkillSet, Vec<SkillError>> {
    SkillSet::from_documents(parse_dir(&shipped_dir())?)
}
