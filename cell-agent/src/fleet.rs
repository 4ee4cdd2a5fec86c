//! A cell on the fleet: [`FleetLink`] joins one cell agent to Zenoh.
//!
//! It declares the cell's liveliness token `alive/cell/<cell>`, publishes `CellStatus` on
//! `cells/<cell>/status`, forwards BuildKit's events to `cells/<cell>/events` (through
//! [`FleetLink::event_sink`]) and runs a task that takes each new skill set from kb-store's
//! [`SkillFeed`], swaps it into the agent's [`SkillHandle`] and acknowledges it with one
//! `SkillApplied` per changed document on `cells/<cell>/acks`.
//!
//! The swap only replaces what the handle points to: BuildKit reads the handle once per
//! action, so a new set takes effect between actions, never in the middle of one. Only sets
//! kb-store accepted arrive (the feed validates each merged set), so a rejected push never
//! changes what the cell runs.

use std::sync::{Arc, Mutex, PoisonError};

use kb_store::{SkillFeed, VersionedSet, feed};
use tokio::sync::{mpsc, watch};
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
    Feed(#[from] kb_store::ClientError),
}

/// One cell's presence on the fleet; see the module doc. Dropping it stops its tasks.
pub struct FleetLink {
    cell: String,
    status: Arc<StatusPublisher>,
    events: mpsc::UnboundedSender<BuildKitEvent>,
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
    last: Mutex<CellStatus>,
}

impl StatusPublisher {
    /// Publish `status` (cell name, skills and time filled in) and remember it.
    async fn publish(
        &self,
        mut status: CellStatus,
        set: Option<&VersionedSet>,
    ) -> Result<(), WireError> {
        status.cell = self.cell_name();
        if let Some(set) = set {
            status.skill_versions = set.versions().into_iter().collect();
            status.skill_set_hash = set.hash.clone();
        }
        status.updated_at_ms = kb_store::store::now_ms();
        let bytes = msg::encode(&status);
        *self.last.lock().unwrap_or_else(PoisonError::into_inner) = status;
        let key = self.publisher.key_expr().to_string();
        self.publisher
            .put(bytes)
            .await
            .map_err(|e| WireError::zenoh(format!("put on {key}"), e))
    }

    fn cell_name(&self) -> String {
        self.last
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .cell
            .clone()
    }

    fn last(&self) -> CellStatus {
        self.last
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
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
        let alive_key = keys.alive_cell(cell)?;
        let status_key = keys.cell_status(cell)?;
        let events_key = keys.cell_events(cell)?;
        let acks_key = keys.cell_acks(cell)?;

        let status = Arc::new(StatusPublisher {
            publisher: declare_publisher(session, status_key).await?,
            last: Mutex::new(CellStatus {
                cell: cell.to_string(),
                state: msg::CellState::Idle as i32,
                ..Default::default()
            }),
        });
        let events_pub = declare_publisher(session, events_key).await?;
        let acks_pub = declare_publisher(session, acks_key).await?;
        let mut skill_feed = SkillFeed::start(session, keys).await?;

        let (events_tx, mut events_rx) = mpsc::unbounded_channel::<BuildKitEvent>();
        let events_task = tokio::spawn(async move {
            while let Some(event) = events_rx.recv().await {
                if let Err(e) = events_pub.put(msg::encode(&event)).await {
                    tracing::warn!("publishing a BuildKit event: {e}");
                }
            }
        });

        let (applied_tx, applied) = watch::channel(None);
        let cell_name = cell.to_string();
        let status_for_feed = Arc::clone(&status);
        let feed_task = tokio::spawn(async move {
            let mut before: Option<Arc<VersionedSet>> = None;
            while let Some(set) = skill_feed.changed().await {
                swap(&skills, &set);
                for ack in feed::acks(&cell_name, &set, before.as_deref()) {
                    if let Err(e) = acks_pub.put(msg::encode(&ack)).await {
                        tracing::warn!("publishing the ack of {}: {e}", ack.skill);
                    }
                }
                tracing::info!(cell = %cell_name, hash = %set.hash, "skill set applied");
                let last = status_for_feed.last();
                if let Err(e) = status_for_feed.publish(last, Some(&set)).await {
                    tracing::warn!("publishing the status after a skill swap: {e}");
                }
                before = Some(Arc::clone(&set));
                // Nobody watching the applied set is fine: the swap and the acks happened.
                let _ = applied_tx.send(Some(set));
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
            tasks: vec![events_task, feed_task],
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
        Arc::new(ZenohEvents(self.events.clone()))
    }

    /// The skill set most recently swapped in from kb-store, if any yet.
    pub fn applied(&self) -> Option<Arc<VersionedSet>> {
        self.applied.borrow().clone()
    }

    /// A receiver of each skill set as it is swapped in (for waiting on a rollout).
    pub fn watch_applied(&self) -> watch::Receiver<Option<Arc<VersionedSet>>> {
        self.applied.clone()
    }

    /// Leave the fleet: undeclare the liveliness token (seen at once by watchers) and stop.
    pub async fn close(mut self) -> Result<(), FleetError> {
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

/// Point the agent's handle at `set`; the next action reads it.
fn swap(skills: &SkillHandle, set: &VersionedSet) {
    let new = Arc::new(set.set.clone());
    match skills.write() {
        Ok(mut s) => *s = new,
        Err(e) => *e.into_inner() = new,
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

/// Forwards events to the link's publishing task; building never waits on the network.
struct ZenohEvents(mpsc::UnboundedSender<BuildKitEvent>);

impl EventSink for ZenohEvents {
    fn emit(&self, event: BuildKitEvent) {
        // A closed channel means the link is gone; building goes on without the fleet.
        let _ = self.0.send(event);
    }
}
