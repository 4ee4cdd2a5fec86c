//! The loop every kb-store feed runs ([`crate::SkillFeed`], [`crate::OntologyFeed`]):
//! live puts on a key expression, and a query of everything under it whenever kb-store's
//! liveliness token `alive/kb` appears (at start, after a restart, after a partition heals),
//! so that a feed never depends on having seen a put (kb-store's `publish` module says why).
//!
//! A DELETE sample or a payload that does not decode is logged and skipped: neither may jam
//! the feed or reach the consumer. In a secured fleet, so is a document that kb-store's key
//! (as the roster pinned at start has it) did not sign over those exact bytes: a forged high
//! version never reaches [`Follower::merge`], so it cannot pin the feed.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;
use tokio::task::JoinHandle;
use wire::{FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::sample::{Sample, SampleKind};

use crate::client::query_all;
use crate::error::ClientError;

/// How long a feed waits for kb-store to answer a resync query.
const RESYNC_TIMEOUT: Duration = Duration::from_secs(10);
/// Answers a resync waits for when kb-store refuses it as busy or rate limited.
const RESYNC_TRIES: u32 = 6;

/// What a feed keeps of the documents it has seen, and what it yields from them.
pub(crate) trait Follower: Send + 'static {
    /// The published document.
    type Doc: prost::Message + prost::Name + Default + Send;
    /// What the consumer gets.
    type Out: Send + Sync + 'static;
    /// What the documents are, for log lines (e.g. "skill").
    const WHAT: &'static str;

    /// Keep `doc` if it is newer than what is held of its name; true if kept.
    fn merge(&mut self, doc: Self::Doc) -> bool;

    /// Whether kb-store signed `doc`.
    fn verify(verifier: &trust::Verifier, doc: &Self::Doc) -> Result<(), trust::TrustError>;

    /// True when a resync answer must be offered to [`Follower::next`] even with nothing
    /// newer in it (before anything was yielded, so an empty answer is yielded too).
    fn wants_first_answer(&self) -> bool {
        false
    }

    /// What the merged documents make now, if it is new and complete; `None` holds back.
    fn next(&mut self) -> Option<Arc<Self::Out>>;
}

/// A running feed: its receiver and the task that fills it (aborted when dropped).
pub(crate) struct Followed<O> {
    /// `None` until kb-store first answers.
    pub rx: watch::Receiver<Option<Arc<O>>>,
    task: JoinHandle<()>,
}

impl<O> Drop for Followed<O> {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Subscribe to `key` and to `alive/kb`, and feed `state`'s yields to the receiver.
pub(crate) async fn follow<F: Follower>(
    session: &Session,
    keys: &FleetKeys,
    key: String,
    state: F,
    verifier: Option<trust::Verifier>,
) -> Result<Followed<F::Out>, ClientError> {
    let mut state = Admitted { state, verifier };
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
        loop {
            let changed = tokio::select! {
                sample = live.recv_async() => match sample {
                    Ok(s) => on_put(&mut state, &s),
                    Err(_) => break,
                },
                token = alive.recv_async() => match token {
                    Ok(t) if t.kind() == SampleKind::Put => {
                        resync(&session, &key, &mut state).await
                    }
                    Ok(_) => false,
                    Err(_) => break,
                },
            };
            if changed
                && let Some(out) = state.state.next()
                && tx.send(Some(out)).is_err()
            {
                break;
            }
        }
    });
    Ok(Followed { rx, task })
}

/// A follower behind its door: only documents that verify are merged.
struct Admitted<F> {
    state: F,
    verifier: Option<trust::Verifier>,
}

impl<F: Follower> Admitted<F> {
    /// Merge `doc` if it verifies (or nothing is checked); true if kept.
    fn merge(&mut self, doc: F::Doc, from: &str) -> bool {
        if let Some(v) = &self.verifier
            && let Err(e) = F::verify(v, &doc)
        {
            tracing::warn!("refused a {} document from {from}: {e}", F::WHAT);
            return false;
        }
        self.state.merge(doc)
    }
}

/// Merge one live sample; true when it brought something newer.
fn on_put<F: Follower>(state: &mut Admitted<F>, sample: &Sample) -> bool {
    if sample.kind() == SampleKind::Delete {
        tracing::warn!("{} key {} deleted: ignored", F::WHAT, sample.key_expr());
        return false;
    }
    match msg::decode_payload::<F::Doc>(sample.payload()) {
        Ok(doc) => state.merge(doc, sample.key_expr().as_str()),
        Err(e) => {
            tracing::warn!("{} put on {}: {e}", F::WHAT, sample.key_expr());
            false
        }
    }
}

/// Query everything under `key` and merge it; true when anything newer arrived.
async fn resync<F: Follower>(session: &Session, key: &str, state: &mut Admitted<F>) -> bool {
    match resync_query::<F>(session, key).await {
        Ok(docs) => {
            // Every document is merged, so no short-circuiting `any`.
            let mut newer = state.state.wants_first_answer();
            for doc in docs {
                newer |= state.merge(doc, key);
            }
            newer
        }
        Err(e) => {
            tracing::warn!("querying every {} document: {e}", F::WHAT);
            false
        }
    }
}

/// Ask a few times: when kb-store starts, every cell of the fleet resyncs at once, and kb-store
/// refuses those past its bound on queries in flight as busy. The pause doubles from a start
/// spread by the session's id, so that the askers do not come back all together.
async fn resync_query<F: Follower>(
    session: &Session,
    key: &str,
) -> Result<Vec<F::Doc>, ClientError> {
    let spread = session
        .zid()
        .to_string()
        .bytes()
        .map(u64::from)
        .sum::<u64>()
        % 100;
    let mut pause = Duration::from_millis(100 + spread);
    let mut tries = 1;
    loop {
        match query_all::<F::Doc>(session, key, None, RESYNC_TIMEOUT).await {
            Err(ClientError::Refused { reason, .. }) if tries < RESYNC_TRIES => {
                tracing::debug!("resync of {key} refused ({reason}); asking again in {pause:?}");
            }
            done => return done,
        }
        tokio::time::sleep(pause).await;
        pause *= 2;
        tries += 1;
    }
}
