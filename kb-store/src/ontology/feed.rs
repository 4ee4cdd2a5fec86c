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
use tokio::task::JoinHandle;
use wire::{FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::sample::SampleKind;

use super::catalog::Catalog;
use crate::client::query_all;
use crate::error::ClientError;

/// How long the feed waits for kb-store to answer a resync query.
const RESYNC_TIMEOUT: Duration = Duration::from_secs(10);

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
    rx: watch::Receiver<Option<Arc<Catalog>>>,
    task: JoinHandle<()>,
}

impl Drop for OntologyFeed {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl OntologyFeed {
    /// Subscribe; the first catalog arrives as soon as kb-store answers.
    pub async fn start(session: &Session, keys: &FleetKeys) -> Result<OntologyFeed, ClientError> {
        let key = keys.ontology_workstations();
        let live = session
            .declare_subscriber(&key)
            .await
            .map_err(|e| WireError::zenoh(format!("subscriber on {key}"), e))?;
        let alive_key = keys.alive_kb();
        let alive = session
            .liveliness()
            .declare_subscriber(&alive_key)
            .history(true)
            .await
            .map_err(|e| WireError::zenoh(format!("liveliness subscriber on {alive_key}"), e))?;
        let (tx, rx) = watch::channel(None);
        let session = session.clone();
        let task = tokio::spawn(async move {
            let mut merged = Merged::default();
            loop {
                let changed = tokio::select! {
                    sample = live.recv_async() => match sample {
                        Ok(s) => match msg::decode_payload::<msg::OntologyDocument>(s.payload()) {
                            Ok(doc) => merged.merge(doc),
                            Err(e) => {
                                tracing::warn!("ontology put on {}: {e}", s.key_expr());
                                false
                            }
                        },
                        Err(_) => break,
                    },
                    token = alive.recv_async() => match token {
                        Ok(t) if t.kind() == SampleKind::Put => {
                            resync(&session, &key, &mut merged).await
                        }
                        Ok(_) => false,
                        Err(_) => break,
                    },
                };
                if changed
                    && let Some(catalog) = merged.next()
                    && tx.send(Some(catalog)).is_err()
                {
                    break;
                }
            }
        });
        Ok(OntologyFeed { rx, task })
    }

    /// A receiver of every catalog from now on (`None` until kb-store first answers).
    pub fn subscribe(&self) -> watch::Receiver<Option<Arc<Catalog>>> {
        self.rx.clone()
    }

    /// The newest catalog received so far.
    pub fn current(&self) -> Option<Arc<Catalog>> {
        self.rx.borrow().clone()
    }

    /// Wait up to `timeout` for a catalog that `ready` accepts; the newest catalog received
    /// (or `None`) when none did in time.
    pub async fn wait_for(
        &self,
        timeout: Duration,
        ready: impl Fn(&Catalog) -> bool,
    ) -> Result<Arc<Catalog>, Option<Arc<Catalog>>> {
        let mut rx = self.rx.clone();
        let found =
            tokio::time::timeout(timeout, rx.wait_for(|c| c.as_deref().is_some_and(&ready))).await;
        match found {
            Ok(Ok(c)) => c.clone().ok_or(None),
            _ => Err(self.current()),
        }
    }
}

/// Query the whole ontology and merge it; true when anything newer arrived, or on the first
/// answer (so that an empty ontology is yielded too).
async fn resync(session: &Session, key: &str, merged: &mut Merged) -> bool {
    match query_all::<msg::OntologyDocument>(session, key, None, RESYNC_TIMEOUT).await {
        Ok(docs) => {
            let mut newer = merged.yielded.is_none();
            for doc in docs {
                newer |= merged.merge(doc);
            }
            newer
        }
        Err(e) => {
            tracing::warn!("querying the ontology: {e}");
            false
        }
    }
}
