//! A cell on the fleet: [`FleetLink`] joins one cell agent to Zenoh.
//!
//! It declares the cell's liveliness token `alive/cell/<cell>`, publishes `CellStatus` on
//! `cells/<cell>/status`, forwards BuildKit's events to `cells/<cell>/events` (through
//! [`FleetLink::event_sink`]) and runs a task that takes each new skill set from kb-store's
//! [`SkillFeed`], swaps it into the agent's [`SkillHandle`] and acknowledges it with one
//! `SkillApplied` per changed document on `cells/<cell>/acks`; the status with the new
//! versions follows a moment later (`AFTER_ACK`).
//!
//! The swap only replaces what the handle points to: BuildKit reads the handle once per
//! action, so a new set takes effect between actions, never in the middle of one. Only sets
//! kb-store accepted arrive (see [`SkillFeed`]), so a rejected push never
//! changes what the cell runs.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use kb_client::{SkillFeed, VersionedSet, feed};
use ontology::skill::SkillSet;
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinHandle;
use wire::msg::{self, BuildKitEvent, CellStatus};
use wire::{FleetKeys, KeyError, WireError};
use zenoh::Session;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Publisher;

use crate::buildkit::SkillHandle;
use crate::events::EventSink;

/// Why a cell could not join the fleet or publish on it.
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    /// The cell name is not a valid key chunk.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A Zenoh declaration or put failed.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// The skill feed could not start.
    #[error("starting the skill feed: {0}")]
    Feed(#[from] kb_client::ClientError),
}

/// Events queued for the publisher at most. A cell emits a few events per action, and the
/// publisher puts them in microseconds; a queue this full means the network is stuck, and the
/// newest events are dropped (counted and logged) rather than building waiting on it or
/// memory growing without bound.
pub const EVENT_QUEUE: usize = 4_096;

/// How long after its acks a cell frees the replaced set and refreshes its status: about
/// the time a 100-cell push takes to reach every cell on one host.
const AFTER_ACK: std::time::Duration = std::time::Duration::from_millis(50);

/// One cell's presence on the fleet; see the module doc. Dropping it stops its tasks.
pub struct FleetLink {
    cell: String,
    status: Arc<StatusPublisher>,
    events: mpsc::Sender<Outgoing>,
    applied: watch::Receiver<Option<Arc<VersionedSet>>>,
    tasks: Vec<JoinHandle<()>>,
    token: Option<LivelinessToken>,
}

impl Drop for FleetLink {
    fn drop(&mut self) {
        for task in &self.tasks {
            task.abort();
        }
    }
}

/// The status publisher and the last status, refreshed with the applied skill versions.
struct StatusPublisher {
    publisher: Publisher<'static>,
    /// Held across the put, so a refresh never publishes a status older than the last one.
    last: tokio::sync::Mutex<CellStatus>,
}

impl StatusPublisher {
    /// Publish `status` (cell name, skills and time filled in) and remember it.
    async fn publish(
        &self,
        status: CellStatus,
        set: Option<&VersionedSet>,
    ) -> Result<(), WireError> {
        let mut last = self.last.lock().await;
        let cell = last.cell.clone();
        *last = status;
        self.put(&mut last, cell, set).await
    }

    /// Publish the last status again with `set`'s skill versions.
    async fn refresh(&self, set: &VersionedSet) -> Result<(), WireError> {
        let mut last = self.last.lock().await;
        let cell = last.cell.clone();
        self.put(&mut last, cell, Some(set)).await
    }

    async fn put(
        &self,
        status: &mut CellStatus,
        cell: String,
        set: Option<&VersionedSet>,
    ) -> Result<(), WireError> {
        status.cell = cell;
        if let Some(set) = set {
            status.skill_versions = set.versions().into_iter().collect();
            status.skill_set_hash = set.hash.clone();
        }
        status.updated_at_ms = sql_store::now_ms();
        let key = self.publisher.key_expr().to_string();
        self.publisher
            .put(msg::encode(&*status))
            .await
            .map_err(|e| WireError::zenoh(format!("put on {key}"), e))
    }
}

impl FleetLink {
    /// Join the fleet as `cell` on `session`; new skill sets from kb-store go into `skills`.
    pub async fn start(
        session: &Session,
        keys: &FleetKeys,
        cell: &str,
        skills: SkillHandle,
    ) -> Result<FleetLink, FleetError> {
        Self::start_verified(session, keys, cell, skills, None).await
    }

    /// As [`Self::start`], applying only skill documents `verifier` accepts (when given): in
    /// a secured fleet, those a kb-store key of the roster pinned at start signed.
    pub async fn start_verified(
        session: &Session,
        keys: &FleetKeys,
        cell: &str,
        skills: SkillHandle,
        verifier: Option<trust::Verifier>,
    ) -> Result<FleetLink, FleetError> {
        let alive_key = keys.alive_cell(cell)?;
        let status_key = keys.cell_status(cell)?;
        let events_key = keys.cell_events(cell)?;
        let acks_key = keys.cell_acks(cell)?;

        let status = Arc::new(StatusPublisher {
            publisher: declare_publisher(session, status_key).await?,
            last: tokio::sync::Mutex::new(CellStatus {
                cell: cell.to_string(),
                state: msg::CellState::Idle as i32,
                ..Default::default()
            }),
        });
        let events_pub = declare_publisher(session, events_key).await?;
        let acks_pub = declare_publisher(session, acks_key).await?;
        let mut skill_feed = SkillFeed::start_verified(session, keys, verifier).await?;

        let (events_tx, mut events_rx) = mpsc::channel::<Outgoing>(EVENT_QUEUE);
        let events_task = tokio::spawn(async move {
            while let Some(out) = events_rx.recv().await {
                match out {
                    Outgoing::Event(event) => {
                        if let Err(e) = events_pub.put(msg::encode(&event)).await {
                            tracing::warn!("publishing a BuildKit event: {e}");
                        }
                    }
                    Outgoing::Flush(done) => {
                        let _ = done.send(());
                    }
                }
            }
        });

        let (applied_tx, applied) = watch::channel(None);
        let cell_name = cell.to_string();
        let (retired_tx, retired_rx) = mpsc::unbounded_channel();
        let after_task = tokio::spawn(after_acks(retired_rx, applied.clone(), Arc::clone(&status)));
        let feed_task = tokio::spawn(async move {
            let mut before: Option<Arc<VersionedSet>> = None;
            while let Some(set) = skill_feed.changed().await {
                // Swapped and visible through `applied()` before any ack goes out, so whoever
                // sees an ack sees the set in force.
                let old_set = swap(&skills, &set);
                let acks = feed::acks(&cell_name, &set, before.as_deref(), sql_store::now_ms());
                let old_before = before.replace(Arc::clone(&set));
                let old_applied = applied_tx.send_replace(Some(Arc::clone(&set)));
                for ack in acks {
                    if let Err(e) = acks_pub.put(msg::encode(&ack)).await {
                        tracing::warn!("publishing the ack of {}: {e}", ack.skill);
                    }
                }
                tracing::info!(cell = %cell_name, hash = %set.hash, "skill set applied");
                // A closed channel means the link is closing: the old sets go now.
                let _ = retired_tx.send(Retired(old_set, old_before, old_applied));
            }
        });

        let token = session
            .liveliness()
            .declare_token(&alive_key)
            .await
            .map_err(|e| WireError::zenoh(format!("liveliness token {alive_key}"), e))?;

        Ok(FleetLink {
            cell: cell.to_string(),
            status,
            events: events_tx,
            applied,
            tasks: vec![events_task, feed_task, after_task],
            token: Some(token),
        })
    }

    /// The cell's name.
    pub fn cell(&self) -> &str {
        &self.cell
    }

    /// Publish `status` on `cells/<cell>/status`, with the cell name, the applied skill
    /// versions and set hash, and the time filled in.
    pub async fn publish_status(&self, status: CellStatus) -> Result<(), FleetError> {
        let set = self.applied();
        Ok(self.status.publish(status, set.as_deref()).await?)
    }

    /// An [`EventSink`] that forwards every event, in order, to `cells/<cell>/events`.
    pub fn event_sink(&self) -> Arc<dyn EventSink> {
        Arc::new(ZenohEvents {
            queue: self.events.clone(),
            dropped: AtomicU64::new(0),
        })
    }

    /// The skill set most recently swapped in from kb-store, if any yet.
    pub fn applied(&self) -> Option<Arc<VersionedSet>> {
        self.applied.borrow().clone()
    }

    /// A receiver of each skill set as it is swapped in (for waiting on a rollout).
    pub fn watch_applied(&self) -> watch::Receiver<Option<Arc<VersionedSet>>> {
        self.applied.clone()
    }

    /// Wait until every event emitted so far has been put on `cells/<cell>/events`.
    pub async fn flush_events(&self) {
        let (done, flushed) = oneshot::channel();
        if self.events.send(Outgoing::Flush(done)).await.is_ok() {
            // An error means the publishing task is gone: nothing more will be put anyway.
            let _ = flushed.await;
        }
    }

    /// Leave the fleet: publish the events still queued, undeclare the liveliness token
    /// (seen at once by watchers) and stop.
    pub async fn close(mut self) -> Result<(), FleetError> {
        self.flush_events().await;
        for task in &self.tasks {
            task.abort();
        }
        if let Some(token) = self.token.take() {
            let key = format!("liveliness token of cell {}", self.cell);
            token
                .undeclare()
                .await
                .map_err(|e| WireError::zenoh(key, e))?;
        }
        Ok(())
    }
}

/// What a swap replaced: the handle's set, and the link's own references to the old set.
#[expect(dead_code, reason = "held only to be dropped later")]
struct Retired(
    Arc<SkillSet>,
    Option<Arc<VersionedSet>>,
    Option<Arc<VersionedSet>>,
);

/// After each swap's acks: wait [`AFTER_ACK`], free what the swaps since replaced and put the
/// status with the newest applied set. Neither is urgent, and on a host shared by many cells
/// both compete for CPU with the other cells' acks of the same push (tearing down a set is a
/// good part of an apply's cost).
async fn after_acks(
    mut retired: mpsc::UnboundedReceiver<Retired>,
    applied: watch::Receiver<Option<Arc<VersionedSet>>>,
    status: Arc<StatusPublisher>,
) {
    while let Some(first) = retired.recv().await {
        tokio::time::sleep(AFTER_ACK).await;
        drop(first);
        while let Ok(more) = retired.try_recv() {
            drop(more);
        }
        let newest = applied.borrow().clone();
        if let Some(set) = newest
            && let Err(e) = status.refresh(&set).await
        {
            tracing::warn!("publishing the status after a skill swap: {e}");
        }
    }
}

/// Point the agent's handle at `set` (the next action reads it); the set it pointed at.
fn swap(skills: &SkillHandle, set: &VersionedSet) -> Arc<SkillSet> {
    let new = Arc::clone(&set.set);
    match skills.write() {
        Ok(mut s) => std::mem::replace(&mut *s, new),
        Err(e) => std::mem::replace(&mut *e.into_inner(), new),
    }
}

async fn declare_publisher(
    session: &Session,
    key: String,
) -> Result<Publisher<'static>, WireError> {
    session
        .declare_publisher(key.clone())
        .await
        .map_err(|e| WireError::zenoh(format!("publisher on {key}"), e))
}

/// What the event-publishing task takes, in order.
#[expect(
    clippy::large_enum_variant,
    reason = "nearly every message is an event; boxing each would add an allocation per event"
)]
enum Outgoing {
    /// An event to put.
    Event(BuildKitEvent),
    /// Answer once everything before this has been put.
    Flush(oneshot::Sender<()>),
}

/// Forwards events to the link's publishing task; building never waits on the network.
struct ZenohEvents {
    queue: mpsc::Sender<Outgoing>,
    /// Events dropped because the queue was full.
    dropped: AtomicU64,
}

impl EventSink for ZenohEvents {
    fn emit(&self, event: BuildKitEvent) {
        match self.queue.try_send(Outgoing::Event(event)) {
            Ok(()) => {}
            Err(mpsc::error::TrySendError::Full(_)) => {
                let n = self.dropped.fetch_add(1, Ordering::Relaxed) + 1;
                if n == 1 || n.is_multiple_of(1_000) {
                    tracing::warn!(
                        dropped = n,
                        "event queue full ({EVENT_QUEUE}): events dropped"
                    );
                }
            }
            // The link is gone; building goes on without the fleet.
            Err(mpsc::error::TrySendError::Closed(_)) => {}
        }
    }
}
