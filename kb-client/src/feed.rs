//! A cell's view of the fleet's skills: [`SkillFeed`] yields each new validated skill set.
//!
//! It subscribes to `kb/skills/**` and, whenever kb-store's liveliness token `alive/kb`
//! appears (at start if kb-store is up, after kb-store restarts, after a partition heals),
//! queries the whole current set; kb-store's `publish` module says why. Documents are merged by
//! version (a higher version of a name replaces a lower one, never the reverse); only the
//! documents not seen before are parsed (see [`ParsedDocs`]). Each document kb-store sends
//! names the set it validated it in (`set_hash`): merged documents that hash to such a set are
//! that set, and are only merged, not checked again (the checks were most of a cell's cost of
//! a push). Any other merged set — an older kb-store's, or a mix after a partition — is
//! validated in full by the ontology, and one that does not validate (the first documents of
//! a multi-document push, before the rest have arrived) is held back, never yielded: the
//! consumer only ever sees sets kb-store accepted.
//!
//! The consumer swaps sets in when it chooses (BuildKit: between actions), with
//! [`SkillFeed::latest`], and acknowledges with [`acks`]. While kb-store is down nothing new
//! arrives and the consumer keeps the set it has.

use std::collections::BTreeMap;
use std::sync::Arc;

use wire::{FleetKeys, msg};
use zenoh::Session;

use crate::error::ClientError;
use crate::follow::{Followed, Follower, follow};
use crate::skillset::{ParsedDocs, VersionedSet, set_hash};

/// The latest versions seen, the hash of the last set yielded, and the documents parsed so far.
#[derive(Default)]
struct Merged {
    docs: BTreeMap<String, Arc<msg::SkillDocument>>,
    /// Per name, the set kb-store said it validated with the version held (`set_hash`).
    vouched: BTreeMap<String, String>,
    yielded: String,
    /// So that a change parses only the documents that changed, not the whole set: with many
    /// cells on one host, re-parsing every document on every push was most of a rollout.
    parsed: ParsedDocs,
}

impl Merged {
    /// Keep `doc` if it is newer than what is known of its name.
    fn merge(&mut self, mut doc: msg::SkillDocument) -> bool {
        let known = self.docs.get(&doc.name).map(|d| d.version);
        // Kept apart, so the documents are exactly those kb-store stored.
        let vouch = std::mem::take(&mut doc.set_hash);
        if known.is_none_or(|v| doc.version >= v) && !vouch.is_empty() {
            self.vouched.insert(doc.name.clone(), vouch);
        }
        let newer = known.is_none_or(|v| doc.version > v);
        if newer {
            self.docs.insert(doc.name.clone(), Arc::new(doc));
        }
        newer
    }

    /// The merged set if it validates and differs from the last one yielded.
    fn next_set(&mut self) -> Option<VersionedSet> {
        // The same names and contents as the set last yielded are never yielded again, so
        // there is nothing to parse or validate.
        let hash = set_hash(
            self.docs
                .values()
                .map(|d| (d.name.as_str(), d.content_hash.as_str())),
        );
        if hash == self.yielded {
            return None;
        }
        let vouched = |h: &str| self.vouched.values().any(|v| v == h);
        match self
            .parsed
            .build_vouched(self.docs.values().cloned(), vouched)
        {
            Ok(set) => {
                self.yielded = set.hash.clone();
                Some(set)
            }
            Err(errors) => {
                // Expected between the puts of one multi-document push; anything else means
                // kb-store and this cell disagree about the ontology.
                tracing::debug!(?errors, "merged skills do not validate yet; holding");
                None
            }
        }
    }
}

/// Yields each new skill set kb-store publishes; see the module doc.
pub struct SkillFeed {
    followed: Followed<VersionedSet>,
}

impl Follower for Merged {
    type Doc = msg::SkillDocument;
    type Out = VersionedSet;
    const WHAT: &'static str = "skill";

    fn merge(&mut self, doc: msg::SkillDocument) -> bool {
        Merged::merge(self, doc)
    }

    fn verify(v: &trust::Verifier, doc: &msg::SkillDocument) -> Result<(), trust::TrustError> {
        v.skill_document(doc)
    }

    fn next(&mut self) -> Option<Arc<VersionedSet>> {
        self.next_set().map(Arc::new)
    }
}

impl SkillFeed {
    /// Subscribe; the first set arrives as soon as kb-store answers (see [`Self::changed`]).
    pub async fn start(session: &Session, keys: &FleetKeys) -> Result<SkillFeed, ClientError> {
        Self::start_verified(session, keys, None).await
    }

    /// As [`Self::start`], taking only documents `verifier` accepts (when given).
    pub async fn start_verified(
        session: &Session,
        keys: &FleetKeys,
        verifier: Option<trust::Verifier>,
    ) -> Result<SkillFeed, ClientError> {
        let key = keys.skills_all();
        let followed = follow(session, keys, key, Merged::default(), verifier).await?;
        Ok(SkillFeed { followed })
    }

    /// The newest set, if one arrived since the last call to this or [`Self::changed`]; never
    /// waits. BuildKit calls it between actions.
    pub fn latest(&mut self) -> Option<Arc<VersionedSet>> {
        if self.followed.rx.has_changed().unwrap_or(false) {
            self.followed.rx.borrow_and_update().clone()
        } else {
            None
        }
    }

    /// Wait for a set newer than the last one returned; `None` once the feed has stopped.
    pub async fn changed(&mut self) -> Option<Arc<VersionedSet>> {
        loop {
            self.followed.rx.changed().await.ok()?;
            if let Some(set) = self.followed.rx.borrow_and_update().clone() {
                return Some(set);
            }
        }
    }

    /// The newest set received so far, without marking it seen.
    pub fn current(&self) -> Option<Arc<VersionedSet>> {
        self.followed.rx.borrow().clone()
    }
}

/// The acknowledgements a cell publishes on `cells/<cell>/acks` after swapping `set` in at
/// `at` (Unix ms): one per document whose version differs from `before` (all of them when
/// `before` is none).
pub fn acks(
    cell: &str,
    set: &VersionedSet,
    before: Option<&VersionedSet>,
    at: i64,
) -> Vec<msg::SkillApplied> {
    set.documents
        .values()
        .filter(|d| {
            before
                .and_then(|b| b.documents.get(&d.name))
                .is_none_or(|old| old.version != d.version)
        })
        .map(|d| msg::SkillApplied {
            cell: cell.to_string(),
            skill: d.name.clone(),
            version: d.version,
            content_hash: d.content_hash.clone(),
            applied_at_ms: at,
        })
        .collect()
}
