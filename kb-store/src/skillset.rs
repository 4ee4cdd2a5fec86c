//! A skill set as the fleet shares it: the current version of each document, merged and
//! validated by the ontology, and the hash that names the whole set.
//!
//! kb-store and every cell build the set the same way (documents in name order) and hash it
//! the same way, so a cell's `skill_set_hash` in a status or plan request means exactly the
//! versions kb-store recorded under that hash.

use std::collections::BTreeMap;

use ontology::skill::{self, SkillError, SkillProblem, SkillSet};
use sha2::{Digest, Sha256};
use wire::msg;

/// The hash naming a skill set: SHA-256 over `name<TAB>content_hash<LF>` of each document,
/// in name order.
pub fn set_hash<'a>(docs: impl IntoIterator<Item = (&'a str, &'a str)>) -> String {
    let sorted: BTreeMap<&str, &str> = docs.into_iter().collect();
    let mut hasher = Sha256::new();
    for (name, hash) in sorted {
        hasher.update(name.as_bytes());
        hasher.update(b"\t");
        hasher.update(hash.as_bytes());
        hasher.update(b"\n");
    }
    hex::encode(hasher.finalize())
}

/// Lower-case hex SHA-256 of a document's text (the `content_hash` of `SkillDocument`).
pub fn content_hash(xml: &str) -> String {
    hex::encode(Sha256::digest(xml.as_bytes()))
}

/// The label a stored or received document carries in its parse and validation errors.
pub fn label(name: &str, version: u64) -> String {
    format!("kb:{name}@v{version}")
}

/// One set of skill documents, each at one version, with its merged, validated `SkillSet`.
#[derive(Debug, Clone)]
pub struct VersionedSet {
    /// The documents by name, as published (xml included).
    pub documents: BTreeMap<String, msg::SkillDocument>,
    /// The merged set, as BuildKit and the PDDL generator use it.
    pub set: SkillSet,
    /// [`set_hash`] of the documents.
    pub hash: String,
}

impl VersionedSet {
    /// Parse and validate documents (any order; the set is built in name order).
    pub fn build(
        documents: impl IntoIterator<Item = msg::SkillDocument>,
    ) -> Result<VersionedSet, Vec<SkillError>> {
        let documents: BTreeMap<String, msg::SkillDocument> =
            documents.into_iter().map(|d| (d.name.clone(), d)).collect();
        let mut parsed = Vec::new();
        let mut errors = Vec::new();
        for doc in documents.values() {
            match skill::parse_str(&label(&doc.name, doc.version), &doc.xml) {
                Ok(p) if p.name != doc.name => errors.push(SkillError::new(
                    &p.loc,
                    SkillProblem::Structure(format!(
                        "the document is named `{}` but was published as `{}`",
                        p.name, doc.name
                    )),
                )),
                Ok(p) => parsed.push(p),
                Err(e) => errors.push(e),
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let set = SkillSet::from_documents(parsed)?;
        let hash = set_hash(
            documents
                .values()
                .map(|d| (d.name.as_str(), d.content_hash.as_str())),
        );
        Ok(VersionedSet {
            documents,
            set,
            hash,
        })
    }

    /// Each document's name and version.
    pub fn versions(&self) -> BTreeMap<String, u64> {
        self.documents
            .iter()
            .map(|(n, d)| (n.clone(), d.version))
            .collect()
    }
}
