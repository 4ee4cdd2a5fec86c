//! A skill set as the fleet shares it: the current version of each document, merged and
//! validated by the ontology, and the hash that names the whole set.
//!
//! kb-store and every cell build the set the same way (documents in name order) and hash it
//! the same way, so a cell's `skill_set_hash` in a status or plan request means exactly the
//! versions kb-store recorded under that hash.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use ontology::skill::{self, SkillError, SkillProblem, SkillSet};
use sha2::{Digest, Sha256};
use wire::msg;

/// The hash naming a skill set ([`ontology::skill::set_hash`]).
pub use ontology::skill::set_hash;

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
    /// The documents by name, as published (xml included); shared with the sets before and
    /// after it, so a push copies only the document it changes.
    pub documents: BTreeMap<String, Arc<msg::SkillDocument>>,
    /// The merged set, as BuildKit and the PDDL generator use it; shared, so that a cell's
    /// swap points its handle at it instead of copying it.
    pub set: Arc<SkillSet>,
    /// [`set_hash`] of the documents.
    pub hash: String,
}

impl VersionedSet {
    /// Parse and validate documents (any order; the set is built in name order).
    pub fn build<D: Into<Arc<msg::SkillDocument>>>(
        documents: impl IntoIterator<Item = D>,
    ) -> Result<VersionedSet, Vec<SkillError>> {
        ParsedDocs::default().build(documents)
    }

    /// Each document's name and version.
    pub fn versions(&self) -> BTreeMap<String, u64> {
        self.documents
            .iter()
            .map(|(n, d)| (n.clone(), d.version))
            .collect()
    }
}

/// One parsed document and what it was parsed from.
#[derive(Debug, Clone)]
struct Parsed {
    version: u64,
    content_hash: String,
    doc: Arc<skill::SkillDocument>,
}

/// Parsed documents kept from one set to the next, so that building a set parses only the
/// documents that changed; the set is still merged and validated whole every time.
///
/// An entry is reused only for the same name, version and content hash: the version is in
/// every location label of the parsed document ([`label`]), so a document re-pushed with old
/// content under a new version is parsed again, and every set is exactly what
/// [`VersionedSet::build`] of the same documents would give.
#[derive(Debug, Clone, Default)]
pub struct ParsedDocs {
    by_name: HashMap<String, Parsed>,
    /// The set last built, whose merged names a vouched set of the same names reuses.
    last: Option<Arc<SkillSet>>,
}

impl ParsedDocs {
    /// [`VersionedSet::build`], parsing only documents not parsed by an earlier call; parsed
    /// documents of names no longer in the set are forgotten.
    pub fn build<D: Into<Arc<msg::SkillDocument>>>(
        &mut self,
        documents: impl IntoIterator<Item = D>,
    ) -> Result<VersionedSet, Vec<SkillError>> {
        self.build_vouched(documents, |_| false)
    }

    /// [`Self::build`], except that when `vouched` says kb-store validated the set these
    /// documents hash to, they are only merged ([`SkillSet::from_validated`]): the hash names
    /// the exact documents, so the cross-reference checks would find what kb-store found.
    pub(crate) fn build_vouched<D: Into<Arc<msg::SkillDocument>>>(
        &mut self,
        documents: impl IntoIterator<Item = D>,
        vouched: impl FnOnce(&str) -> bool,
    ) -> Result<VersionedSet, Vec<SkillError>> {
        let documents: BTreeMap<String, Arc<msg::SkillDocument>> = documents
            .into_iter()
            .map(|d| {
                let d = d.into();
                (d.name.clone(), d)
            })
            .collect();
        self.by_name.retain(|name, _| documents.contains_key(name));
        let mut parsed = Vec::with_capacity(documents.len());
        let mut errors = Vec::new();
        for doc in documents.values() {
            match self.parse(doc) {
                Ok(p) => parsed.push(p),
                Err(e) => errors.push(e),
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        // Over the hashes of the texts parsed, not the `content_hash` fields beside them: a
        // vouch then covers exactly what was parsed, even if a field disagrees with its text.
        let hash = set_hash(parsed.iter().map(|p| (p.name.as_str(), p.hash.as_str())));
        let trusted = vouched(&hash);
        tracing::debug!(set = %hash, trusted, "building a skill set");
        let set = Arc::new(match (trusted, &self.last) {
            (true, Some(last)) => SkillSet::from_validated_like(last, parsed)?,
            (true, None) => SkillSet::from_validated(parsed)?,
            (false, _) => SkillSet::from_shared(parsed)?,
        });
        self.last = Some(Arc::clone(&set));
        Ok(VersionedSet {
            documents,
            set,
            hash,
        })
    }

    /// The parsed `doc`, from the cache or parsed now and kept. A document that does not
    /// parse, or names itself differently, is not kept: it is an error every time, as it
    /// would be without the cache.
    fn parse(&mut self, doc: &msg::SkillDocument) -> Result<Arc<skill::SkillDocument>, SkillError> {
        if let Some(p) = self.by_name.get(&doc.name)
            && p.version == doc.version
            && p.content_hash == doc.content_hash
        {
            return Ok(Arc::clone(&p.doc));
        }
        let p = skill::parse_str(&label(&doc.name, doc.version), &doc.xml)?;
        if p.name != doc.name {
            return Err(SkillError::new(
                &p.loc,
                SkillProblem::Structure(format!(
                    "the document is named `{}` but was published as `{}`",
                    p.name, doc.name
                )),
            ));
        }
        let p = Arc::new(p);
        self.by_name.insert(
            doc.name.clone(),
            Parsed {
                version: doc.version,
                content_hash: doc.content_hash.clone(),
                doc: Arc::clone(&p),
            },
        );
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(name: &str, version: u64, xml: String) -> msg::SkillDocument {
        msg::SkillDocument {
            name: name.into(),
            version,
            content_hash: content_hash(&xml),
            xml,
            ..Default::default()
        }
    }

    /// The shipped documents at version 1, plus inspect-part.
    fn shipped_docs() -> BTreeMap<String, msg::SkillDocument> {
        let dir = skill::shipped_dir();
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "xml"))
            .collect();
        files.push(dir.join("extra/inspect-part.xml"));
        files
            .iter()
            .map(|p| {
                let name = p.file_stem().unwrap().to_string_lossy().into_owned();
                let d = doc(&name, 1, std::fs::read_to_string(p).unwrap());
                (name, d)
            })
            .collect()
    }

    /// `d`'s text without the FOUND_SLOT constant, which the shipped actions need.
    fn without_found_slot(d: &msg::SkillDocument) -> String {
        d.xml
            .lines()
            .filter(|l| !l.contains("FOUND_SLOT"))
            .collect::<Vec<_>>()
            .join("\n")
    }

    fn tagged(d: &msg::SkillDocument, version: u64, tag: &str) -> msg::SkillDocument {
        let xml = d.xml.replacen(
            "<SkillDocument",
            &format!("<!-- {tag} -->\n<SkillDocument"),
            1,
        );
        doc(&d.name, version, xml)
    }

    /// Everything a set is made of, comparable: documents, hash and parsed documents.
    fn same(a: &VersionedSet, b: &VersionedSet) {
        assert_eq!(a.documents, b.documents);
        assert_eq!(a.hash, b.hash);
        let parsed = |s: &VersionedSet| {
            s.set
                .documents()
                .iter()
                .map(|d| (**d).clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(parsed(a), parsed(b));
    }

    #[test]
    fn a_cached_build_parses_only_the_changed_document_and_equals_a_fresh_one() {
        let mut docs = shipped_docs();
        let mut cache = ParsedDocs::default();
        let first = cache.build(docs.values().cloned()).unwrap();
        same(
            &first,
            &VersionedSet::build(docs.values().cloned()).unwrap(),
        );

        let pushed = tagged(&docs["inspect-part"], 2, "push 2");
        docs.insert(pushed.name.clone(), pushed);
        let second = cache.build(docs.values().cloned()).unwrap();
        same(
            &second,
            &VersionedSet::build(docs.values().cloned()).unwrap(),
        );
        for (a, b) in first.set.documents().iter().zip(second.set.documents()) {
            assert_eq!(
                Arc::ptr_eq(a, b),
                a.name != "inspect-part",
                "only inspect-part is parsed again ({})",
                a.name
            );
        }
        assert_eq!(
            second.set.document("inspect-part").unwrap().loc.file,
            "kb:inspect-part@v2"
        );
    }

    #[test]
    fn the_same_text_under_a_new_version_is_parsed_again_for_its_label() {
        let mut docs = shipped_docs();
        let mut cache = ParsedDocs::default();
        cache.build(docs.values().cloned()).unwrap();
        let mut again = docs["constants"].clone();
        again.version = 3;
        docs.insert(again.name.clone(), again);
        let set = cache.build(docs.values().cloned()).unwrap();
        same(&set, &VersionedSet::build(docs.values().cloned()).unwrap());
        assert_eq!(
            set.set.document("constants").unwrap().loc.file,
            "kb:constants@v3"
        );
    }

    #[test]
    fn an_invalid_set_is_rejected_with_the_errors_of_a_fresh_build() {
        let mut docs = shipped_docs();
        let mut cache = ParsedDocs::default();
        cache.build(docs.values().cloned()).unwrap();
        // Without the FOUND_* constants the shipped actions that use them no longer validate.
        let gutted = without_found_slot(&docs["constants"]);
        docs.insert("constants".into(), doc("constants", 2, gutted));
        let cached = cache.build(docs.values().cloned()).unwrap_err();
        let fresh = VersionedSet::build(docs.values().cloned()).unwrap_err();
        assert!(!cached.is_empty());
        assert_eq!(cached, fresh);
        // A document that does not parse is an error every time, not remembered as parsed.
        docs.insert("constants".into(), doc("constants", 3, "<oops".into()));
        for _ in 0..2 {
            let errors = cache.build(docs.values().cloned()).unwrap_err();
            assert_eq!(
                errors,
                VersionedSet::build(docs.values().cloned()).unwrap_err()
            );
        }
    }

    #[test]
    fn a_vouched_set_is_the_validated_set_and_a_vouch_for_another_set_checks_in_full() {
        let mut docs = shipped_docs();
        let fresh = VersionedSet::build(docs.values().cloned()).unwrap();
        let mut cache = ParsedDocs::default();
        let vouched = cache
            .build_vouched(docs.values().cloned(), |h| h == fresh.hash)
            .unwrap();
        same(&vouched, &fresh);
        assert_eq!(
            vouched.set.pddl_domain().to_string(),
            fresh.set.pddl_domain().to_string()
        );

        // A set that does not validate, vouched for under some other hash, is still checked.
        let gutted = without_found_slot(&docs["constants"]);
        docs.insert("constants".into(), doc("constants", 2, gutted));
        let errors = cache
            .build_vouched(docs.values().cloned(), |h| h == fresh.hash)
            .unwrap_err();
        assert_eq!(
            errors,
            VersionedSet::build(docs.values().cloned()).unwrap_err()
        );

        // The same text under the validated set's content hash: the vouch names texts, so it
        // does not cover this one, and the set is checked in full.
        let mut lying = docs["constants"].clone();
        lying.content_hash = fresh.documents["constants"].content_hash.clone();
        docs.insert("constants".into(), lying);
        let errors = cache
            .build_vouched(docs.values().cloned(), |h| h == fresh.hash)
            .unwrap_err();
        assert!(!errors.is_empty());
    }

    #[test]
    fn successive_vouched_sets_equal_fresh_builds_whether_or_not_names_move() {
        let mut docs = shipped_docs();
        let mut cache = ParsedDocs::default();
        cache
            .build_vouched(docs.values().cloned(), |_| true)
            .unwrap();
        let renamed = docs["inspect-part"].xml.replace(
            r#"<VisionAction name="inspect-part""#,
            r#"<VisionAction name="inspect-part-again""#,
        );
        let edits = [
            tagged(&docs["inspect-part"], 2, "names kept"),
            doc("inspect-part", 3, renamed),
            tagged(&docs["inspect-part"], 4, "names back"),
        ];
        for pushed in edits {
            docs.insert(pushed.name.clone(), pushed);
            let vouched = cache
                .build_vouched(docs.values().cloned(), |_| true)
                .unwrap();
            let fresh = VersionedSet::build(docs.values().cloned()).unwrap();
            same(&vouched, &fresh);
            assert_eq!(
                vouched.set.pddl_domain().to_string(),
                fresh.set.pddl_domain().to_string()
            );
            for name in ["inspect-part", "inspect-part-again"] {
                assert_eq!(
                    vouched.set.vision_action(name).is_some(),
                    fresh.set.vision_action(name).is_some(),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn a_document_published_under_another_name_is_rejected_cached_or_not() {
        let mut docs = shipped_docs();
        let mut cache = ParsedDocs::default();
        cache.build(docs.values().cloned()).unwrap();
        let mut renamed = docs["inspect-part"].clone();
        renamed.name = "not-inspect-part".into();
        renamed.version = 2;
        docs.insert(renamed.name.clone(), renamed);
        for _ in 0..2 {
            let errors = cache.build(docs.values().cloned()).unwrap_err();
            assert!(
                errors
                    .iter()
                    .any(|e| e.to_string().contains("published as `not-inspect-part`")),
                "{errors:?}"
            );
        }
    }
}
