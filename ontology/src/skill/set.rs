//! A validated set of skill documents, as a cell runs it; replaced whole when a document is
//! pushed, so that a rejected push leaves the running set untouched.

use super::NameMap;
use super::error::{SkillError, SkillProblem};
use super::model::*;
use super::types::TypeTree;
use super::validate;
use crate::xml::SourceLoc;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The hash naming a skill set: SHA-256 over `name<TAB>content_hash<LF>` of each document, in
/// name order. kb-store and every cell hash sets this way, so a `skill_set_hash` in a status or
/// plan request means exactly the versions kb-store recorded under it.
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

/// Which checks building a set runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Checks {
    /// Merge conflicts and every cross-reference.
    All,
    /// Merge conflicts only: the set was validated elsewhere.
    MergeOnly,
}

/// Where an active definition lives: document index, item index.
type At = (usize, usize);

/// Active definitions of one kind in first-definition order, by name.
#[derive(Debug, Clone, Default)]
struct Table {
    order: Vec<At>,
    by_name: NameMap<String, usize>,
}

impl Table {
    fn get(&self, name: &str) -> Option<At> {
        self.by_name.get(name).map(|&i| self.order[i])
    }
}

/// The merged definitions of every kind.
#[derive(Debug, Clone, Default)]
struct Index {
    constants: Table,
    functions: Table,
    relations: Table,
    predicates: Table,
    robot_actions: Table,
    vision_actions: Table,
}

/// The merged, validated skill documents of a cell or the fleet.
#[derive(Debug, Clone, Default)]
pub struct SkillSet {
    docs: Vec<Arc<SkillDocument>>,
    /// Shared with the next set when a push leaves every declared name where it was.
    types: Arc<TypeTree>,
    /// Shared likewise; it holds positions into `docs`, which such a push does not move.
    index: Arc<Index>,
}

/// What merging needs to know of a definition.
struct Entry<'a> {
    name: &'a str,
    overrides: bool,
    loc: &'a SourceLoc,
}

/// Whether two documents declare the same names in the same order, each with the same
/// parent or override flag: everything merging reads of a document.
fn declares_same(a: &SkillDocument, b: &SkillDocument) -> bool {
    fn same<T>(a: &[T], b: &[T], key: impl Fn(&T) -> (&str, bool)) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| key(x) == key(y))
    }
    fn action(a: &ActionSignature) -> (&str, bool) {
        (a.name.as_str(), a.overrides)
    }
    a.name == b.name
        && a.types.len() == b.types.len()
        && a.types
            .iter()
            .zip(&b.types)
            .all(|(x, y)| x.name == y.name && x.parent == y.parent)
        && same(&a.constants, &b.constants, |c| (c.name.as_str(), false))
        && same(&a.functions, &b.functions, |f| {
            (f.name.as_str(), f.overrides)
        })
        && same(&a.relations, &b.relations, |r| {
            (r.name.as_str(), r.overrides)
        })
        && same(&a.predicates, &b.predicates, |p| {
            (p.name.as_str(), p.overrides)
        })
        && same(&a.robot_actions, &b.robot_actions, |r| action(&r.action))
        && same(&a.vision_actions, &b.vision_actions, |v| action(&v.action))
}

/// Add a document's definitions of one kind; an `override="true"` definition supersedes a
/// plain one of the same name, any other clash is an error.
fn merge<'a>(
    table: &mut Table,
    kind: &'static str,
    doc: usize,
    entries: impl Iterator<Item = Entry<'a>>,
    entry_of: &dyn Fn(At) -> (bool, SourceLoc),
    errors: &mut Vec<SkillError>,
) {
    for (item, e) in entries.enumerate() {
        let Some(&slot) = table.by_name.get(e.name) else {
            table.by_name.insert(e.name.to_string(), table.order.len());
            table.order.push((doc, item));
            continue;
        };
        let (old_overrides, old_loc) = entry_of(table.order[slot]);
        match (old_overrides, e.overrides) {
            (false, true) => table.order[slot] = (doc, item),
            (true, false) => {}
            _ => errors.push(SkillError::new(
                e.loc,
                SkillProblem::Duplicate {
                    kind,
                    name: e.name.to_string(),
                    first: old_loc,
                },
            )),
        }
    }
}

impl SkillSet {
    /// Merge and validate documents; every problem found is reported, not only the first.
    pub fn from_documents(docs: Vec<SkillDocument>) -> Result<SkillSet, Vec<SkillError>> {
        Self::build(docs.into_iter().map(Arc::new).collect(), Checks::All)
    }

    /// Merge and validate documents already shared with another set (a cache of parsed
    /// documents, or the running set), without copying them; the same checks and results as
    /// [`Self::from_documents`] on the same documents in the same order.
    pub fn from_shared(docs: Vec<Arc<SkillDocument>>) -> Result<SkillSet, Vec<SkillError>> {
        Self::build(docs, Checks::All)
    }

    /// Merge documents that a validator (kb-store) already checked as exactly this set: the
    /// same set as [`Self::from_shared`], without the cross-reference checks, which are most
    /// of its cost. Merge conflicts (a type or definition twice) are still errors.
    pub fn from_validated(docs: Vec<Arc<SkillDocument>>) -> Result<SkillSet, Vec<SkillError>> {
        Self::build(docs, Checks::MergeOnly)
    }

    /// [`Self::from_validated`], reusing `base`'s type tree and name index when each document
    /// declares the same names, in the same order, as `base`'s document in its place (a push
    /// that edits conditions or commands, not names): merging would rebuild them unchanged,
    /// and that rebuild and its later teardown were about a third of a cell's apply of a push.
    pub fn from_validated_like(
        base: &SkillSet,
        docs: Vec<Arc<SkillDocument>>,
    ) -> Result<SkillSet, Vec<SkillError>> {
        let same = base.docs.len() == docs.len()
            && base
                .docs
                .iter()
                .zip(&docs)
                .all(|(a, b)| Arc::ptr_eq(a, b) || declares_same(a, b));
        if !same {
            return Self::from_validated(docs);
        }
        Ok(SkillSet {
            docs,
            types: Arc::clone(&base.types),
            index: Arc::clone(&base.index),
        })
    }

    /// A new set with `doc` added, or replacing the document of the same name; `self` is
    /// left as it was, so that a rejected push keeps the running set.
    pub fn with(&self, doc: SkillDocument) -> Result<SkillSet, Vec<SkillError>> {
        let mut docs = self.docs.clone();
        match docs.iter().position(|d| d.name == doc.name) {
            Some(i) => docs[i] = Arc::new(doc),
            None => docs.push(Arc::new(doc)),
        }
        Self::build(docs, Checks::All)
    }

    fn build(docs: Vec<Arc<SkillDocument>>, checks: Checks) -> Result<SkillSet, Vec<SkillError>> {
        let mut errors = Vec::new();
        let mut set = SkillSet {
            types: Arc::new(Self::type_tree(&docs, &mut errors)),
            docs,
            index: Arc::default(),
        };
        set.index = Arc::new(set.merge_all(&mut errors));
        if checks == Checks::All {
            errors.extend(validate::check(&set));
        }
        if errors.is_empty() {
            Ok(set)
        } else {
            Err(errors)
        }
    }

    fn type_tree(docs: &[Arc<SkillDocument>], errors: &mut Vec<SkillError>) -> TypeTree {
        let mut tree = TypeTree::ontology();
        let mut declared: NameMap<&str, &SourceLoc> = NameMap::default();
        for t in docs.iter().flat_map(|d| &d.types) {
            if tree.contains(&t.name) {
                let first = declared.get(t.name.as_str()).map_or_else(
                    || SourceLoc {
                        file: "the ontology".into(),
                        ..Default::default()
                    },
                    |l| (*l).clone(),
                );
                errors.push(SkillError::new(
                    &t.loc,
                    SkillProblem::Duplicate {
                        kind: "type",
                        name: t.name.clone(),
                        first,
                    },
                ));
                continue;
            }
            tree.declare(&t.name, &t.parent);
            declared.insert(&t.name, &t.loc);
        }
        tree
    }

    fn merge_all(&self, errors: &mut Vec<SkillError>) -> Index {
        let mut ix = Index::default();
        for (d, doc) in self.docs.iter().enumerate() {
            let docs = &self.docs;
            merge(
                &mut ix.constants,
                "SystemConstant",
                d,
                doc.constants.iter().map(|c| Entry {
                    name: &c.name,
                    overrides: false,
                    loc: &c.loc,
                }),
                &|(d, i)| (false, docs[d].constants[i].loc.clone()),
                errors,
            );
            merge(
                &mut ix.functions,
                "function",
                d,
                doc.functions.iter().map(|f| Entry {
                    name: &f.name,
                    overrides: f.overrides,
                    loc: &f.loc,
                }),
                &|(d, i)| {
                    let f = &docs[d].functions[i];
                    (f.overrides, f.loc.clone())
                },
                errors,
            );
            merge(
                &mut ix.relations,
                "ISR",
                d,
                doc.relations.iter().map(|r| Entry {
                    name: &r.name,
                    overrides: r.overrides,
                    loc: &r.loc,
                }),
                &|(d, i)| {
                    let r = &docs[d].relations[i];
                    (r.overrides, r.loc.clone())
                },
                errors,
            );
            merge(
                &mut ix.predicates,
                "predicate",
                d,
                doc.predicates.iter().map(|p| Entry {
                    name: &p.name,
                    overrides: p.overrides,
                    loc: &p.loc,
                }),
                &|(d, i)| {
                    let p = &docs[d].predicates[i];
                    (p.overrides, p.loc.clone())
                },
                errors,
            );
            // Robot and vision actions share one PDDL namespace, so they merge into one table
            // first to catch a clash between kinds, then split.
            let action = |a: &'_ ActionSignature| (a.overrides, a.loc.clone());
            merge(
                &mut ix.robot_actions,
                "action",
                d,
                doc.robot_actions.iter().map(|a| Entry {
                    name: &a.action.name,
                    overrides: a.action.overrides,
                    loc: &a.action.loc,
                }),
                &|(d, i)| action(&docs[d].robot_actions[i].action),
                errors,
            );
            merge(
                &mut ix.vision_actions,
                "action",
                d,
                doc.vision_actions.iter().map(|a| Entry {
                    name: &a.action.name,
                    overrides: a.action.overrides,
                    loc: &a.action.loc,
                }),
                &|(d, i)| action(&docs[d].vision_actions[i].action),
                errors,
            );
        }
        for (name, &slot) in &ix.vision_actions.by_name {
            if let Some(r) = ix.robot_actions.get(name) {
                let (d, i) = ix.vision_actions.order[slot];
                errors.push(SkillError::new(
                    &self.docs[d].vision_actions[i].action.loc,
                    SkillProblem::Duplicate {
                        kind: "action",
                        name: name.clone(),
                        first: self.docs[r.0].robot_actions[r.1].action.loc.clone(),
                    },
                ));
            }
        }
        ix
    }

    /// The documents, in the order they were added.
    pub fn documents(&self) -> &[Arc<SkillDocument>] {
        &self.docs
    }

    /// A document by name.
    pub fn document(&self, name: &str) -> Option<&SkillDocument> {
        self.docs.iter().find(|d| d.name == name).map(|d| &**d)
    }

    /// The hash naming this set as the fleet does ([`set_hash`] of its documents), so that a
    /// cell's events, its status and kb-store's plan library agree on which set is meant.
    pub fn hash(&self) -> String {
        set_hash(self.hashes())
    }

    /// Each document's name and content hash (SHA-256, hex), in order.
    pub fn hashes(&self) -> Vec<(&str, &str)> {
        self.docs
            .iter()
            .map(|d| (d.name.as_str(), d.hash.as_str()))
            .collect()
    }

    /// The type tree: ontology classes plus declared types.
    pub fn types(&self) -> &TypeTree {
        &self.types
    }

    /// A SystemConstant by name.
    pub fn constant(&self, name: &str) -> Option<&SystemConstant> {
        let (d, i) = self.index.constants.get(name)?;
        Some(&self.docs[d].constants[i])
    }

    /// Every SystemConstant, in definition order.
    pub fn constants(&self) -> impl Iterator<Item = &SystemConstant> {
        self.index
            .constants
            .order
            .iter()
            .map(|&(d, i)| &self.docs[d].constants[i])
    }

    /// The sensing tolerance its measurable ISRs are decided within; an error only for a
    /// set that skipped validation (`from_validated`) without valid tolerance constants.
    pub fn sensing_tolerance(&self) -> Result<super::SensingTolerance, SkillError> {
        super::SensingTolerance::of(self)
    }

    /// How its finished kits are checked against their designs (`SLOT_TOLERANCE`,
    /// `KIT_CHECK_SIGHTINGS`); `None` when it does not say.
    pub fn kit_check(&self) -> Result<Option<super::tolerance::KitCheck>, SkillError> {
        super::tolerance::KitCheck::of(self)
    }

    /// A function (numeric fluent) by name.
    pub fn function(&self, name: &str) -> Option<&Function> {
        let (d, i) = self.index.functions.get(name)?;
        Some(&self.docs[d].functions[i])
    }

    /// Every active function, in definition order.
    pub fn functions(&self) -> impl Iterator<Item = &Function> {
        self.index
            .functions
            .order
            .iter()
            .map(|&(d, i)| &self.docs[d].functions[i])
    }

    /// An intermediate state relation by name.
    pub fn relation(&self, name: &str) -> Option<&IntermediateStateRelation> {
        let (d, i) = self.index.relations.get(name)?;
        Some(&self.docs[d].relations[i])
    }

    /// Every active ISR, in definition order.
    pub fn relations(&self) -> impl Iterator<Item = &IntermediateStateRelation> {
        self.index
            .relations
            .order
            .iter()
            .map(|&(d, i)| &self.docs[d].relations[i])
    }

    /// A predicate by name.
    pub fn predicate(&self, name: &str) -> Option<&Predicate> {
        let (d, i) = self.index.predicates.get(name)?;
        Some(&self.docs[d].predicates[i])
    }

    /// Every active predicate, in definition order.
    pub fn predicates(&self) -> impl Iterator<Item = &Predicate> {
        self.index
            .predicates
            .order
            .iter()
            .map(|&(d, i)| &self.docs[d].predicates[i])
    }

    /// A robot action by name.
    pub fn robot_action(&self, name: &str) -> Option<&RobotAction> {
        let (d, i) = self.index.robot_actions.get(name)?;
        Some(&self.docs[d].robot_actions[i])
    }

    /// Every active robot action, in definition order.
    pub fn robot_actions(&self) -> impl Iterator<Item = &RobotAction> {
        self.index
            .robot_actions
            .order
            .iter()
            .map(|&(d, i)| &self.docs[d].robot_actions[i])
    }

    /// A vision action by name.
    pub fn vision_action(&self, name: &str) -> Option<&VisionAction> {
        let (d, i) = self.index.vision_actions.get(name)?;
        Some(&self.docs[d].vision_actions[i])
    }

    /// Every active vision action, in definition order.
    pub fn vision_actions(&self) -> impl Iterator<Item = &VisionAction> {
        self.index
            .vision_actions
            .order
            .iter()
            .map(|&(d, i)| &self.docs[d].vision_actions[i])
    }

    /// The signature of a robot or vision action by name (PDDL plans name either kind).
    pub fn action(&self, name: &str) -> Option<&ActionSignature> {
        self.robot_action(name)
            .map(|a| &a.action)
            .or_else(|| self.vision_action(name).map(|a| &a.action))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skill::{parse_dir, parse_str, shipped_dir};

    /// The shipped documents plus inspect-part as `text`, shared.
    fn with_inspect_part(text: &str) -> Vec<Arc<SkillDocument>> {
        let mut docs = parse_dir(&shipped_dir()).unwrap();
        docs.push(parse_str("inspect-part.xml", text).unwrap());
        docs.into_iter().map(Arc::new).collect()
    }

    fn inspect_part() -> String {
        std::fs::read_to_string(shipped_dir().join("extra/inspect-part.xml")).unwrap()
    }

    #[test]
    fn a_push_that_keeps_every_name_shares_the_index_and_one_that_renames_rebuilds_it() {
        let text = inspect_part();
        let base = SkillSet::from_shared(with_inspect_part(&text)).unwrap();

        let edited = text.replace("the held part", "the part in the gripper");
        assert_ne!(edited, text);
        let docs = with_inspect_part(&edited);
        let like = SkillSet::from_validated_like(&base, docs.clone()).unwrap();
        assert!(Arc::ptr_eq(&like.index, &base.index) && Arc::ptr_eq(&like.types, &base.types));
        let fresh = SkillSet::from_shared(docs).unwrap();
        assert_eq!(
            like.pddl_domain().to_string(),
            fresh.pddl_domain().to_string()
        );
        let described = |s: &SkillSet| {
            s.vision_action("inspect-part")
                .unwrap()
                .action
                .description
                .clone()
        };
        assert_eq!(described(&like), described(&fresh));
        assert!(described(&like).unwrap().contains("in the gripper"));

        let renamed = text.replace(
            r#"<VisionAction name="inspect-part""#,
            r#"<VisionAction name="inspect-part-again""#,
        );
        let docs = with_inspect_part(&renamed);
        let like = SkillSet::from_validated_like(&base, docs.clone()).unwrap();
        assert!(!Arc::ptr_eq(&like.index, &base.index));
        assert!(like.vision_action("inspect-part").is_none());
        assert!(like.vision_action("inspect-part-again").is_some());
        assert_eq!(
            like.pddl_domain().to_string(),
            SkillSet::from_shared(docs)
                .unwrap()
                .pddl_domain()
                .to_string()
        );
    }
}
