//! Checking a push: every pushed file is parsed, and the set it would make (the current
//! documents with the pushed ones replacing theirs) is validated whole by the ontology.
//!
//! The check is pure: it reads the current set and returns either the documents to store or
//! the errors, so a rejected push changes nothing anywhere.

use std::collections::BTreeMap;
use std::sync::Arc;

use ontology::skill::{self, SkillError};
use wire::msg;

use crate::store::NewVersion;
use kb_client::skillset::{VersionedSet, content_hash};

/// What an accepted push will change.
#[derive(Debug, Clone)]
pub struct Accepted {
    /// The documents that differ from their current version, to store as new versions.
    pub new: Vec<NewVersion>,
    /// The pushed documents identical to the current version: nothing to store for them.
    pub unchanged: Vec<String>,
}

/// A located validation error for the pusher.
pub fn validation_error(e: &SkillError) -> msg::ValidationError {
    msg::ValidationError {
        file: e.loc.file.clone(),
        line: e.loc.pos.line,
        column: e.loc.pos.col,
        message: e.problem.to_string(),
    }
}

fn error_at(file: &str, message: String) -> msg::ValidationError {
    msg::ValidationError {
        file: file.to_string(),
        message,
        ..Default::default()
    }
}

/// Parse the pushed sources; errors are labelled with each source's file name.
fn parse_sources(
    sources: &[msg::SkillSource],
) -> Result<Vec<(&msg::SkillSource, skill::SkillDocument)>, Vec<msg::ValidationError>> {
    let mut parsed = Vec::new();
    let mut errors = Vec::new();
    let mut files_by_name: BTreeMap<String, &str> = BTreeMap::new();
    for source in sources {
        let doc = match skill::parse_str(&source.file, &source.xml) {
            Ok(doc) => doc,
            Err(e) => {
                errors.push(validation_error(&e));
                continue;
            }
        };
        let at = |message: String| msg::ValidationError {
            file: source.file.clone(),
            line: doc.loc.pos.line,
            column: doc.loc.pos.col,
            message,
        };
        if let Err(e) = wire::keys::validate_name("skill", &doc.name) {
            errors.push(at(e.to_string()));
        } else if let Some(first) = files_by_name.insert(doc.name.clone(), &source.file) {
            errors.push(at(format!(
                "skill document `{}` is also pushed by {first}",
                doc.name
            )));
        }
        parsed.push((source, doc));
    }
    if errors.is_empty() {
        Ok(parsed)
    } else {
        Err(errors)
    }
}

/// Check a push against the current set; `Err` holds every problem found, located.
pub fn check(
    current: &VersionedSet,
    sources: &[msg::SkillSource],
) -> Result<Accepted, Vec<msg::ValidationError>> {
    if sources.is_empty() {
        return Err(vec![error_at(
            "",
            "the push holds no skill document".into(),
        )]);
    }
    let parsed = parse_sources(sources)?;
    let mut accepted = Accepted {
        new: Vec::new(),
        unchanged: Vec::new(),
    };
    for (source, doc) in &parsed {
        let hash = content_hash(&source.xml);
        let existing = current.documents.get(&doc.name);
        if existing.is_some_and(|d| d.content_hash == hash) {
            accepted.unchanged.push(doc.name.clone());
            continue;
        }
        accepted.new.push(NewVersion {
            name: doc.name.clone(),
            content_hash: hash,
            xml: source.xml.clone(),
        });
    }
    // The pushed documents carry their file names, so their errors point into the files;
    // the documents kept from the current set carry their stored labels. Those are shared
    // with the running set, not copied: a push costs its own documents, not the whole set's.
    let mut candidate: Vec<Arc<skill::SkillDocument>> =
        parsed.into_iter().map(|(_, d)| Arc::new(d)).collect();
    let kept: Vec<Arc<skill::SkillDocument>> = current
        .set
        .documents()
        .iter()
        .filter(|d| !candidate.iter().any(|p| p.name == d.name))
        .cloned()
        .collect();
    candidate.extend(kept);
    candidate.sort_by(|a, b| a.name.cmp(&b.name));
    skill::SkillSet::from_shared(candidate)
        .map_err(|errs| errs.iter().map(validation_error).collect::<Vec<_>>())?;
    Ok(accepted)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped_file(name: &str) -> String {
        std::fs::read_to_string(skill::shipped_dir().join(name)).unwrap()
    }

    fn source(file: &str, xml: String) -> msg::SkillSource {
        msg::SkillSource {
            file: file.into(),
            xml,
        }
    }

    fn shipped_set() -> VersionedSet {
        let docs = skill::parse_dir(&skill::shipped_dir()).unwrap();
        VersionedSet::build(docs.iter().map(|d| {
            let xml = std::fs::read_to_string(&d.loc.file).unwrap();
            msg::SkillDocument {
                name: d.name.clone(),
                version: 1,
                content_hash: content_hash(&xml),
                xml,
                ..Default::default()
            }
        }))
        .unwrap()
    }

    #[test]
    fn an_unchanged_document_stores_nothing_and_a_new_one_is_new() {
        let set = shipped_set();
        let sources = [
            source("constants.xml", shipped_file("constants.xml")),
            source("inspect-part.xml", shipped_file("extra/inspect-part.xml")),
        ];
        let accepted = check(&set, &sources).unwrap();
        assert_eq!(accepted.unchanged, ["constants"]);
        assert_eq!(accepted.new.len(), 1);
        assert_eq!(accepted.new[0].name, "inspect-part");
    }

    #[test]
    fn one_name_twice_and_empty_pushes_are_rejected() {
        let set = shipped_set();
        let xml = shipped_file("constants.xml");
        let errors =
            check(&set, &[source("a.xml", xml.clone()), source("b.xml", xml)]).unwrap_err();
        assert_eq!(errors[0].file, "b.xml");
        assert!(
            errors[0].message.contains("also pushed by a.xml"),
            "{errors:?}"
        );
        assert!(check(&set, &[]).is_err());
    }

    #[test]
    fn a_document_breaking_another_is_rejected_where_the_reference_is() {
        let set = shipped_set();
        // Without the FOUND_* constants the shipped actions that use them no longer validate.
        let gutted = shipped_file("constants.xml")
            .lines()
            .filter(|l| !l.contains("FOUND_SLOT"))
            .collect::<Vec<_>>()
            .join("\n");
        let errors = check(&set, &[source("constants.xml", gutted)]).unwrap_err();
        assert!(
            errors
                .iter()
                .any(|e| e.message.contains("FOUND_SLOT") && e.line > 0),
            "{errors:?}"
        );
    }
}
