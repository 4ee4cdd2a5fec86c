//! [`OntologyFeed`]: each new ontology [`Catalog`] kb-store publishes, for a cell (its model
//! and the kit designs' goals), the orchestrator (the designs it takes orders for) and
//! `kitfleet watch`.
//!
//! As [`crate::SkillFeed`]: it subscribes to `kb/ontology/workstations/*` and queries the
//! whole ontology whenever kb-store's token `alive/kb` appears. A document replaces the one
//! held when its version is higher, or equal with other cells (a rebinding). A merged set that
//! is not a catalog (between the two puts of a cell moving to another workstation) is held
//! back. The first answered query yields a catalog even when it is empty, so that a waiting
//! client can tell "kb-store has nothing" from "kb-store did not answer".

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;
use wire::{FleetKeys, msg};
use zenoh::Session;

use crate::catalog::Catalog;
use crate::error::ClientError;
use crate::follow::{Followed, Follower, follow};

/// The documents seen, and the catalog last yielded.
#[derive(Default)]
struct Merged {
    docs: BTreeMap<String, Arc<msg::OntologyDocument>>,
    yielded: Option<Arc<Catalog>>,
}

impl Merged {
    /// Keep `doc` if it is newer than what is held of its name.
    fn merge(&mut self, doc: msg::OntologyDocument) -> bool {
        let newer = self.docs.get(&doc.name).is_none_or(|held| {
            doc.version > held.version || (doc.version == held.version && doc.cells != held.cells)
        });
        if newer {
            self.docs.insert(doc.name.clone(), Arc::new(doc));
        }
        newer
    }

    /// The merged catalog, if it is one; logged and held back otherwise.
    fn next(&mut self) -> Option<Arc<Catalog>> {
        match Catalog::build(self.docs.values().cloned(), self.yielded.as_deref()) {
            Ok(c) => {
                let c = Arc::new(c);
                self.yielded = Some(Arc::clone(&c));
                Some(c)
            }
            Err(e) => {
                tracing::debug!("merged ontology is not a catalog yet ({e}); holding");
                None
            }
        }
    }
}

/// Yields each new catalog kb-store publishes; see the module doc.
pub struct OntologyFeed {
    followed: Followed<Catalog>,
}

impl Follower for Merged {
    type Doc = msg::OntologyDocument;
    type Out = Catalog;
    const WHAT: &'static str = "ontology";

    fn merge(&mut self, doc: msg::OntologyDocument) -> bool {
        Merged::merge(self, doc)
    }

    fn verify(v: &trust::Verifier, doc: &msg::OntologyDocument) -> Result<(), trust::TrustError> {
        v.ontology_document(doc)
    }

    fn wants_first_answer(&self) -> bool {
        self.yielded.is_none()
    }

    fn next(&mut self) -> Option<Arc<Catalog>> {
        Merged::next(self)
    }
}

impl OntologyFeed {
    /// Subscribe; the first catalog arrives as soon as kb-store answers.
    pub async fn start(session: &Session, keys: &FleetKeys) -> Result<OntologyFeed, ClientError> {
        Self::start_verified(session, keys, None).await
    }

    /// As [`Self::start`], taking only documents `verifier` accepts (when given).
    pub async fn start_verified(
        session: &Session,
        keys: &FleetKeys,
        verifier: Option<trust::Verifier>,
    ) -> Result<OntologyFeed, ClientError> {
        let key = keys.ontology_workstations();
        let followed = follow(session, keys, key, Merged::default(), verifier).await?;
        Ok(OntologyFeed { followed })
    }

    /// A receiver of every catalog from now on (`None` until kb-store first answers).
    pub fn subscribe(&self) -> watch::Receiver<Option<Arc<Catalog>>> {
        self.followed.rx.clone()
    }

    /// The newest catalog received so far.
    pub fn current(&self) -> Option<Arc<Catalog>> {
        self.followed.rx.borrow().clone()
    }

    /// Wait up to `timeout` for a catalog that `ready` accepts; the newest catalog received
    /// (or `None`) when none did in time.
    pub async fn wait_for(
        &self,
        timeout: Duration,
        ready: impl Fn(&Catalog) -> bool,
    ) -> Result<Arc<Catalog>, Option<Arc<Catalog>>> {
        let mut rx = self.followed.rx.clone();
        let found =
            tokio::time::timeout(timeout, rx.wait_for(|c| c.as_deref().is_some_and(&ready))).await;
        match found {
            Ok(Ok(c)) => c.clone().ok_or(None),
            _ => Err(self.current()),
        }
    }
}
