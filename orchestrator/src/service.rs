//! The orchestrator on Zenoh: the [`Schedule`] and the [`Store`] behind the fleet's keys.
//!
//! - `orchestrator/orders` (queryable): `OrderSubmit` → `OrderSubmitReply` with the order id, or
//!   the reason it is refused (unknown design, no cell can build it, quantity 0 or over
//!   [`OrchestratorConfig::max_order_quantity`]).
//! - `orchestrator/kits` (queryable): `OrderQuery` → `OrderListing`, each kit's state and
//!   attempts.
//! - `orchestrator/cells` (queryable): → `CellHealthListing`, each cell's circuit breaker;
//!   `orchestrator/cells/<cell>/reset` (queryable): → `CellResetReply`, an operator's reset.
//! - `cells/*/status`: each cell's stock, capabilities and health become a [`CellReport`];
//!   `alive/cell/*` (with history): a lost token is [`Schedule::cell_lost`].
//! - `cells/<cell>/orders`: one [`msg::KitAssignment`] at a time per cell, re-put every
//!   [`OrchestratorConfig::redispatch`] until the cell reports the kit building or finished;
//!   a kit taken back is put again with `revoked: true`.
//! - `cells/*/kits`: the cells' `KitState` reports: building, built (completed once in SQL),
//!   blocked, failed (the kit is built again elsewhere, up to
//!   [`FailurePolicy::max_attempts`]; each end is an attempt, recorded in SQL). Reports of an
//!   older epoch are ignored, except a built one, which is reconciled.
//! - `alive/orchestrator`: declared once everything above is up, so that cells re-publishing
//!   their recent kits' final states on seeing it are heard.
//!
//! **Persist, then send.** Every change is written with [`Store::apply`] (or
//! [`Store::save_kit`], [`Store::complete`]) before anything about it goes on the wire, all under
//! one lock, so the SQL state is never behind what a cell was told; a restart restores the
//! schedule from the store and carries on.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use tokio::sync::{Mutex, mpsc};
use tokio::task::JoinHandle;
use wire::admission::{self, GateLimits, QueryGate};
use wire::{FleetKey, FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::liveliness::LivelinessToken;
use zenoh::query::Query;
use zenoh::sample::{Sample, SampleKind};

use crate::assign::{Change, Completion, Schedule};
use crate::attempt::{Attempt, FailurePolicy, Outcome};
use crate::breaker::Health;
use crate::cell::{CellReport, EndEffector};
use crate::design::KitDesign;
use crate::order::{CellId, Kit, KitId, KitState, OrderId, OrderRequest, Priority};
use crate::policy::PolicyName;
use crate::store::{Completed, Store, StoreError};

/// Settings of a running orchestrator.
#[derive(Clone, Debug)]
pub struct OrchestratorConfig {
    /// How often an assignment a cell has not yet acknowledged (by reporting it building or
    /// finished) is put again.
    pub redispatch: Duration,
    /// Seconds of one tool change for a cell that reports 0.
    pub default_tool_change_secs: f64,
    /// After a restart, how long a cell holding a restored building kit has to show its
    /// liveliness token before its kits are placed elsewhere.
    pub restore_grace: Duration,
    /// Attempts per kit, and when a cell whose kits keep failing is quarantined.
    pub failures: FailurePolicy,
    /// The most kits one order may ask for; a larger order is refused before anything is
    /// written ([`MAX_ORDER_QUANTITY`] unless set).
    pub max_order_quantity: u32,
    /// Each queryable's bound on queries in flight and per-asker rate.
    pub admission: GateLimits,
    /// Which eligible cell takes a kit.
    pub assign: PolicyName,
}

/// The default cap on kits per order: one order writes a row per kit in one transaction and
/// schedules them under one lock, so an order of 200,000 kits stalled the orchestrator.
pub const MAX_ORDER_QUANTITY: u32 = 10_000;

impl Default for OrchestratorConfig {
    fn default() -> Self {
        OrchestratorConfig {
            redispatch: Duration::from_millis(500),
            default_tool_change_secs: 8.0,
            restore_grace: Duration::from_secs(3),
            failures: FailurePolicy::default(),
            max_order_quantity: MAX_ORDER_QUANTITY,
            admission: GateLimits::default(),
            assign: PolicyName::default(),
        }
    }
}

/// Why the orchestrator could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// Reading the state to restore failed.
    #[error("restoring the orchestrator's state: {0}")]
    Store(#[from] StoreError),
    /// Declaring a subscriber, queryable or token failed.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// Two designs of one name.
    #[error("kit design {0:?} is given twice")]
    DuplicateDesign(String),
}

fn zenoh_err(what: String) -> impl FnOnce(zenoh::Error) -> ServiceError {
    move |e| ServiceError::Wire(WireError::zenoh(what, e))
}

/// An assignment put on a cell's key and not yet finished there.
struct Outstanding {
    kit: KitId,
    epoch: u32,
    assignment: msg::KitAssignment,
    /// The cell reported it building or finished: no more re-puts.
    acked: bool,
    /// Its kit row was written before the put; a failed write is retried before re-putting.
    persisted: bool,
}

struct State {
    schedule: Schedule,
    designs: BTreeMap<String, KitDesign>,
    /// Per cell, the one kit dispatched to it and not finished.
    outstanding: HashMap<CellId, Outstanding>,
    /// Cells whose liveliness token is up.
    alive: BTreeSet<CellId>,
    /// Each cell's last status as a report; given to the schedule while the cell is alive.
    statuses: HashMap<CellId, CellReport>,
    /// Cells whose current status the schedule has (since they last became alive).
    reported: BTreeSet<CellId>,
    /// Whether the restore grace has passed and absent cells' restored kits were released.
    grace_done: bool,
    stats: ServiceStats,
    /// Each kit's last final check, slot by slot, as its cell reported it (ARIAC's quality
    /// check); kept in memory with the schedule, not persisted.
    quality: HashMap<KitId, Vec<msg::SlotQuality>>,
}

/// Counters of what the orchestrator did since it started, for summaries (`kitfleet demo`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ServiceStats {
    /// Assignments dispatched to cells (re-puts of the same assignment not counted).
    pub dispatched: u64,
    /// Dispatched assignments taken back from their cell: the cell was lost or faulted, or the
    /// kit was completed elsewhere.
    pub revoked: u64,
    /// Completions recorded (first reports of a built kit).
    pub completed: u64,
    /// Of those, completions from a cell that no longer held the kit, reconciled.
    pub reconciled: u64,
    /// Completion reports of kits already completed, counted nowhere.
    pub duplicates: u64,
    /// BLOCKED reports taken.
    pub blocked: u64,
    /// FAILED reports taken (each an attempt; the kit is built again until its attempts run out).
    pub failed: u64,
}

struct Inner {
    keys: FleetKeys,
    store: Store,
    config: OrchestratorConfig,
    state: Mutex<State>,
    started: Instant,
    /// Unique per run: request ids of orders submitted through this run.
    run: String,
    seq: AtomicU64,
    /// Assignments and revocations for the sender task, in the order the state lock decided
    /// them: the lock is never held across a Zenoh put.
    outbox: mpsc::Sender<(CellId, msg::KitAssignment)>,
}

/// Assignments waiting for the sender task. Past it, whoever holds the state lock waits for
/// room (back-pressure, nothing dropped): a fleet's puts are small and the sender is never far
/// behind unless the link is.
const OUTBOX: usize = 4096;

/// A running orchestrator; [`Orchestrator::stop`] (or dropping it) stops its tasks.
pub struct Orchestrator {
    inner: Arc<Inner>,
    tasks: Vec<JoinHandle<()>>,
    token: Option<LivelinessToken>,
}

impl Drop for Orchestrator {
    fn drop(&mut self) {
        for task in &self.tasks {
            task.abort();
        }
    }
}

/// The `assignment_id` of a kit's assignment under an epoch: `<order>.<index>@<epoch>`.
pub fn assignment_id(kit: KitId, epoch: u32) -> String {
    format!("{}.{}@{epoch}", kit.order, kit.index)
}

fn wire_priority(p: Priority) -> msg::Priority {
    match p {
        Priority::Normal => msg::Priority::Normal,
        Priority::High => msg::Priority::High,
    }
}

fn assignment(kit: &Kit, cell: &CellId, epoch: u32) -> msg::KitAssignment {
    msg::KitAssignment {
        order_id: kit.id.order.to_string(),
        kit_index: kit.id.index,
        cell: cell.0.clone(),
        assignment_id: assignment_id(kit.id, epoch),
        epoch: u64::from(epoch),
        kit_design: kit.design.clone(),
        priority: wire_priority(kit.priority) as i32,
        revoked: false,
        assigned_at_ms: sql_store::now_ms(),
    }
}

/// A cell's status as the schedule's report of it.
pub fn report_of(
    status: &msg::CellStatus,
    cell: &CellId,
    default_tool_change_secs: f64,
) -> CellReport {
    let caps = status.capabilities.clone().unwrap_or_default();
    let fault = (status.state == msg::CellState::Faulted as i32).then(|| {
        status
            .last_verification
            .as_ref()
            .map(|v| v.reason.clone())
            .filter(|r| !r.is_empty())
            .unwrap_or_else(|| "CELL_STATE_FAULTED".to_string())
    });
    CellReport {
        cell: cell.clone(),
        stock: status.stock.iter().map(|(k, v)| (k.clone(), *v)).collect(),
        effectors: caps
            .effectors
            .iter()
            .map(|e| EndEffector {
                name: e.name.clone(),
                skus: e.skus.iter().cloned().collect(),
            })
            .collect(),
        skills: caps.skills.iter().cloned().collect(),
        speed: if caps.speed > 0.0 { caps.speed } else { 1.0 },
        tool_change_secs: if caps.tool_change_secs > 0.0 {
            caps.tool_change_secs
        } else {
            default_tool_change_secs
        },
        fault,
    }
}

/// An attempt as the wire shows it.
fn attempt_message(attempt: &Attempt) -> msg::KitAttempt {
    let outcome = match attempt.outcome {
        Outcome::Built => msg::KitPhase::Built,
        Outcome::Failed => msg::KitPhase::Failed,
    };
    msg::KitAttempt {
        cell: attempt.cell.0.clone(),
        epoch: u64::from(attempt.epoch),
        outcome: outcome as i32,
        reason: attempt.reason.clone(),
        at_ms: attempt.at_ms,
    }
}

/// A cell's breaker as the wire shows it.
fn health_message(cell: &CellId, alive: bool, health: Health) -> msg::CellHealth {
    let mut out = msg::CellHealth {
        cell: cell.0.clone(),
        alive,
        ..Default::default()
    };
    let breaker = match health {
        Health::Healthy { failures } => {
            out.consecutive_failures = failures;
            msg::CellBreaker::Closed
        }
        Health::Quarantined { until_ms } => {
            out.quarantined_until_ms = until_ms;
            msg::CellBreaker::Open
        }
        Health::Probation => msg::CellBreaker::HalfOpen,
    };
    out.breaker = breaker as i32;
    out
}

/// A kit's state and attempts as the wire shows them.
pub fn kit_message(kit: &Kit, attempts: &[Attempt]) -> msg::KitState {
    let mut out = msg::KitState {
        order_id: kit.id.order.to_string(),
        kit_index: kit.id.index,
        epoch: u64::from(kit.epoch),
        kit_design: kit.design.clone(),
        attempts: attempts.iter().map(attempt_message).collect(),
        ..Default::default()
    };
    let phase = match &kit.state {
        KitState::Queued => msg::KitPhase::Queued,
        KitState::Assigned { cell } => {
            out.cell = cell.0.clone();
            msg::KitPhase::Assigned
        }
        KitState::Building { cell, action } => {
            out.cell = cell.0.clone();
            out.current_action = action.clone();
            msg::KitPhase::Building
        }
        KitState::Done { cell, verified } => {
            out.cell = cell.0.clone();
            out.verified = *verified;
            msg::KitPhase::Built
        }
        KitState::Blocked { reason } => {
            out.reason = reason.clone();
            msg::KitPhase::Blocked
        }
        KitState::Failed { reason } => {
            out.reason = reason.clone();
            msg::KitPhase::Failed
        }
    };
    if !out.cell.is_empty() {
        out.assignment_id = assignment_id(kit.id, kit.epoch);
    }
    out.phase = phase as i32;
    out
}

fn order_message(order: &crate::order::Order) -> msg::KitOrder {
    msg::KitOrder {
        order_id: order.id.to_string(),
        kit_design: order.design.clone(),
        quantity: order.quantity,
        priority: wire_priority(order.priority) as i32,
        due_at_ms: order.due_ms.unwrap_or(0),
        submitted_at_ms: order.submitted_ms,
    }
}

fn submit_error(reason: String) -> msg::OrderSubmitReply {
    msg::OrderSubmitReply {
        outcome: Some(msg::order_submit_reply::Outcome::Error(reason)),
    }
}

impl Orchestrator {
    /// Restore the schedule from `store`, subscribe to the cells, declare the queryables, and
    /// declare `alive/orchestrator` last. The session stays the caller's.
    pub async fn start(
        session: &Session,
        keys: &FleetKeys,
        store: Store,
        designs: Vec<KitDesign>,
        config: OrchestratorConfig,
    ) -> Result<Orchestrator, ServiceError> {
        let mut by_name = BTreeMap::new();
        for d in &designs {
            if by_name.insert(d.name.clone(), d.clone()).is_some() {
                return Err(ServiceError::DuplicateDesign(d.name.clone()));
            }
        }
        let mut schedule = Schedule::new(designs);
        schedule.set_policy(config.failures);
        schedule.set_assign_policy(config.assign.build());
        let kits = store.kits().await?;
        let restored = kits.len();
        schedule.restore(kits);
        schedule.restore_attempts(store.attempts().await?);
        // A kit restored building stays on its cell: it is that cell's outstanding kit, so the
        // cell gets no second one before it reports. It is put again until the cell reports
        // it (cells deduplicate by kit and epoch): a cell whose agent restarted meanwhile
        // starts it again instead of leaving it building forever.
        let mut outstanding = HashMap::new();
        for kit in schedule.kits() {
            if let KitState::Building { cell, .. } = &kit.state {
                outstanding.insert(
                    cell.clone(),
                    Outstanding {
                        kit: kit.id,
                        epoch: kit.epoch,
                        assignment: assignment(kit, cell, kit.epoch),
                        acked: false,
                        persisted: true,
                    },
                );
            }
        }
        tracing::info!(
            designs = by_name.len(),
            restored,
            building = outstanding.len(),
            "orchestrator starting"
        );
        let (outbox, to_send) = mpsc::channel(OUTBOX);
        let inner = Arc::new(Inner {
            keys: keys.clone(),
            store,
            state: Mutex::new(State {
                schedule,
                designs: by_name,
                outstanding,
                alive: BTreeSet::new(),
                statuses: HashMap::new(),
                reported: BTreeSet::new(),
                grace_done: false,
                quality: HashMap::new(),
                stats: ServiceStats::default(),
            }),
            started: Instant::now(),
            run: format!("{}-{}", session.zid(), sql_store::now_ms()),
            seq: AtomicU64::new(0),
            config,
            outbox,
        });

        // Tasks go straight into the service, so a failure half-way stops those already running.
        let mut service = Orchestrator {
            inner: Arc::clone(&inner),
            tasks: Vec::new(),
            token: None,
        };
        let tasks = &mut service.tasks;
        tasks.push(tokio::spawn(send_assignments(
            session.clone(),
            keys.clone(),
            to_send,
        )));
        let alive_key = keys.alive_cells();
        let alive = session
            .liveliness()
            .declare_subscriber(&alive_key)
            .history(true)
            .await
            .map_err(zenoh_err(format!("liveliness subscriber on {alive_key}")))?;
        let me = Arc::clone(&inner);
        tasks.push(tokio::spawn(async move {
            while let Ok(sample) = alive.recv_async().await {
                me.on_liveliness(&sample).await;
            }
        }));
        for (key, kind) in [
            (keys.cells_status(), Feed::Status),
            (keys.cells_kits(), Feed::Kits),
        ] {
            let sub = session
                .declare_subscriber(&key)
                .await
                .map_err(zenoh_err(format!("subscriber on {key}")))?;
            let me = Arc::clone(&inner);
            tasks.push(tokio::spawn(async move {
                while let Ok(sample) = sub.recv_async().await {
                    match kind {
                        Feed::Status => me.on_status(&sample).await,
                        Feed::Kits => me.on_kit_report(&sample).await,
                    }
                }
            }));
        }
        for (key, kind) in [
            (keys.orchestrator_orders(), Ask::Submit),
            (keys.orchestrator_kits(), Ask::List),
            (keys.orchestrator_cells(), Ask::Cells),
            (keys.orchestrator_cell_resets(), Ask::Reset),
        ] {
            let queryable = session
                .declare_queryable(&key)
                .await
                .map_err(zenoh_err(format!("queryable on {key}")))?;
            let me = Arc::clone(&inner);
            let gate = QueryGate::new(key, inner.config.admission);
            tasks.push(tokio::spawn(admission::serve(
                queryable,
                gate,
                move |query| {
                    let me = Arc::clone(&me);
                    async move {
                        match kind {
                            Ask::Submit => me.on_submit(query).await,
                            Ask::List => me.on_list(query).await,
                            Ask::Cells => me.on_cells(query).await,
                            Ask::Reset => me.on_reset(query).await,
                        }
                    }
                },
            )));
        }
        let me = Arc::clone(&inner);
        tasks.push(tokio::spawn(async move {
            let mut tick = tokio::time::interval(me.config.redispatch);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tick.tick().await;
                me.on_tick().await;
            }
        }));
        let token_key = keys.alive_orchestrator();
        let token = session
            .liveliness()
            .declare_token(&token_key)
            .await
            .map_err(zenoh_err(format!("liveliness token {token_key}")))?;
        service.token = Some(token);
        Ok(service)
    }

    /// Every kit's current state, in order and index order.
    pub async fn snapshot(&self) -> Vec<Kit> {
        let st = self.inner.state.lock().await;
        let mut kits: Vec<Kit> = st.schedule.kits().cloned().collect();
        kits.sort_by_key(|k| k.id);
        kits
    }

    /// What it did since it started.
    pub async fn stats(&self) -> ServiceStats {
        self.inner.state.lock().await.stats.clone()
    }

    /// The store behind this orchestrator.
    pub fn store(&self) -> &Store {
        &self.inner.store
    }

    /// Learn kit designs while running (a goal pushed to kb-store's ontology, say): each is
    /// added, or replaces the one of its name, and orders for it are taken at once. Returns
    /// the names that were new or changed.
    pub async fn add_designs(&self, designs: Vec<KitDesign>) -> Vec<String> {
        let mut st = self.inner.state.lock().await;
        let mut learned = Vec::new();
        for design in designs {
            if st.designs.get(&design.name) == Some(&design) {
                continue;
            }
            tracing::info!(design = %design.name, "kit design learned");
            learned.push(design.name.clone());
            st.designs.insert(design.name.clone(), design.clone());
            st.schedule.add_design(design);
        }
        learned
    }

    /// The names of the kit designs it takes orders for.
    pub async fn designs(&self) -> Vec<String> {
        self.inner
            .state
            .lock()
            .await
            .designs
            .keys()
            .cloned()
            .collect()
    }

    /// Undeclare `alive/orchestrator` and stop every task; the session stays open.
    pub async fn stop(mut self) {
        if let Some(token) = self.token.take()
            && let Err(e) = token.undeclare().await
        {
            tracing::warn!("undeclaring alive/orchestrator: {e}");
        }
        for task in std::mem::take(&mut self.tasks) {
            task.abort();
            // An aborted task ends with a cancellation error; that is the point.
            let _ = task.await;
        }
    }
}

#[derive(Clone, Copy)]
enum Feed {
    Status,
    Kits,
}

#[derive(Clone, Copy)]
enum Ask {
    Submit,
    List,
    Cells,
    Reset,
}

/// Put each queued assignment on its cell's orders key, in order, until the service stops.
async fn send_assignments(
    session: Session,
    keys: FleetKeys,
    mut queued: mpsc::Receiver<(CellId, msg::KitAssignment)>,
) {
    while let Some((cell, assignment)) = queued.recv().await {
        let key = match keys.cell_orders(&cell.0) {
            Ok(k) => k,
            Err(e) => {
                tracing::warn!(%cell, "no orders key for cell: {e}");
                continue;
            }
        };
        if let Err(e) = session.put(&key, msg::encode(&assignment)).await {
            tracing::warn!(%cell, "put on {key}: {e}");
        }
    }
}

impl Inner {
    // --- sending -----------------------------------------------------------------------------

    /// Hand `assignment` to the sender task, which puts it on the cell's orders key.
    async fn put(&self, cell: &CellId, assignment: &msg::KitAssignment) {
        if self
            .outbox
            .send((cell.clone(), assignment.clone()))
            .await
            .is_err()
        {
            tracing::warn!(%cell, "the assignment sender has stopped; not sent");
        }
    }

    async fn revoke(&self, cell: &CellId, out: &Outstanding) {
        tracing::info!(%cell, kit = %out.kit, epoch = out.epoch, "revoking");
        let revoked = msg::KitAssignment {
            revoked: true,
            ..out.assignment.clone()
        };
        self.put(cell, &revoked).await;
    }

    /// Persist `changes`, revoke what they take back, then bring the dispatched kits in line.
    async fn commit(&self, st: &mut State, changes: Vec<Change>) {
        if !changes.is_empty()
            && let Err(e) = self.store.apply(&changes).await
        {
            // The dispatch path writes each kit's row again before putting it, so an assignment
            // never goes out unpersisted; a lost queued/blocked write is rewritten by the next.
            tracing::error!("persisting {} schedule change(s): {e}", changes.len());
        }
        for change in &changes {
            match change {
                Change::Assigned { kit, cell, epoch } => {
                    tracing::debug!(%kit, %cell, epoch, "assigned")
                }
                Change::Blocked { kit, reason } => tracing::info!(%kit, "blocked: {reason}"),
                Change::Failed { kit, reason } => tracing::warn!(%kit, "failed: {reason}"),
                Change::Queued { kit } => tracing::debug!(%kit, "queued"),
                Change::Revoked { kit, cell } => {
                    if st.outstanding.get(cell).is_some_and(|o| o.kit == *kit)
                        && let Some(out) = st.outstanding.remove(cell)
                    {
                        st.stats.revoked += 1;
                        self.revoke(cell, &out).await;
                    }
                }
            }
        }
        self.settle(st).await;
    }

    /// Revoke every outstanding assignment the schedule no longer gives its cell, then dispatch
    /// the next kit to every alive cell that has none.
    async fn settle(&self, st: &mut State) {
        let stale: Vec<CellId> = st
            .outstanding
            .iter()
            .filter(|(cell, out)| {
                !st.schedule.kit(out.kit).is_some_and(|k| {
                    k.epoch == out.epoch
                        && matches!(&k.state,
                            KitState::Assigned { cell: c } | KitState::Building { cell: c, .. }
                                if c == *cell)
                })
            })
            .map(|(cell, _)| cell.clone())
            .collect();
        for cell in stale {
            if let Some(out) = st.outstanding.remove(&cell) {
                st.stats.revoked += 1;
                self.revoke(&cell, &out).await;
            }
        }
        let idle: Vec<CellId> = st
            .alive
            .iter()
            .filter(|c| !st.outstanding.contains_key(*c))
            .cloned()
            .collect();
        for cell in idle {
            let Some(dispatch) = st.schedule.next_kit(&cell) else {
                continue;
            };
            let Some(kit) = st.schedule.kit(dispatch.kit).cloned() else {
                continue;
            };
            let persisted = match self.store.save_kit(&kit).await {
                Ok(_) => true,
                Err(e) => {
                    tracing::error!(kit = %kit.id, %cell, "persisting a dispatch: {e}");
                    false
                }
            };
            let out = Outstanding {
                kit: kit.id,
                epoch: dispatch.epoch,
                assignment: assignment(&kit, &cell, dispatch.epoch),
                acked: false,
                persisted,
            };
            tracing::info!(kit = %kit.id, %cell, epoch = dispatch.epoch, "dispatching");
            st.stats.dispatched += 1;
            if persisted {
                self.put(&cell, &out.assignment).await;
            }
            st.outstanding.insert(cell, out);
        }
    }

    // --- cells -------------------------------------------------------------------------------

    async fn on_liveliness(&self, sample: &Sample) {
        let Ok(FleetKey::AliveCell(name)) = self.keys.parse(sample.key_expr().as_str()) else {
            tracing::debug!(key = %sample.key_expr(), "ignoring a liveliness token");
            return;
        };
        let cell = CellId(name);
        let mut st = self.state.lock().await;
        match sample.kind() {
            SampleKind::Put => {
                tracing::info!(%cell, "cell alive");
                st.alive.insert(cell.clone());
                st.reported.remove(&cell);
                if let Some(report) = st.statuses.get(&cell).cloned() {
                    st.reported.insert(cell);
                    let changes = st.schedule.report_cell(report);
                    self.commit(&mut st, changes).await;
                }
            }
            SampleKind::Delete => {
                tracing::warn!(%cell, "cell lost");
                st.alive.remove(&cell);
                st.reported.remove(&cell);
                // A cell that comes back gets kits once it reports again, not on its old status.
                st.statuses.remove(&cell);
                let changes = st.schedule.cell_lost(&cell);
                // Its dispatched kit is placed elsewhere: `settle` revokes it from the cell, in
                // case it is only partitioned and hears the revocation.
                self.commit(&mut st, changes).await;
            }
        }
    }

    async fn on_status(&self, sample: &Sample) {
        let Ok(FleetKey::CellStatus(name)) = self.keys.parse(sample.key_expr().as_str()) else {
            tracing::debug!(key = %sample.key_expr(), "ignoring a status key");
            return;
        };
        let status: msg::CellStatus = match msg::decode_payload(sample.payload()) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(cell = %name, "ignoring a status: {e}");
                return;
            }
        };
        if !status.cell.is_empty() && status.cell != name {
            tracing::warn!(key = %sample.key_expr(), named = %status.cell, "ignoring a status published under another cell's key");
            return;
        }
        let cell = CellId(name);
        let report = report_of(&status, &cell, self.config.default_tool_change_secs);
        let mut st = self.state.lock().await;
        let changed = st.statuses.get(&cell) != Some(&report);
        st.statuses.insert(cell.clone(), report.clone());
        if !st.alive.contains(&cell) || (!changed && st.reported.contains(&cell)) {
            return;
        }
        st.reported.insert(cell.clone());
        // A fault is `cell_fault` with the new stock: the cell's kits are revoked and placed
        // elsewhere, and it gets none until a status without the fault.
        if let Some(reason) = &report.fault {
            tracing::warn!(%cell, "cell faulted: {reason}");
        }
        let changes = st.schedule.report_cell(report);
        self.commit(&mut st, changes).await;
    }

    async fn on_kit_report(&self, sample: &Sample) {
        let Ok(FleetKey::CellKits(name)) = self.keys.parse(sample.key_expr().as_str()) else {
            tracing::debug!(key = %sample.key_expr(), "ignoring a kits key");
            return;
        };
        let report: msg::KitState = match msg::decode_payload(sample.payload()) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(cell = %name, "ignoring a kit report: {e}");
                return;
            }
        };
        // The key names the reporter (only cell X may put on cells/X/kits, by the routers'
        // policy); a payload that names another cell is not believed.
        if !report.cell.is_empty() && report.cell != name {
            tracing::warn!(key = %sample.key_expr(), claimed = %report.cell, "ignoring a kit report naming another cell");
            return;
        }
        let cell = CellId(name);
        let Ok(order) = report.order_id.parse::<i64>() else {
            tracing::warn!(%cell, order = %report.order_id, "ignoring a kit report with a malformed order id");
            return;
        };
        let Ok(epoch) = u32::try_from(report.epoch) else {
            tracing::warn!(%cell, epoch = report.epoch, "ignoring a kit report with an epoch out of range");
            return;
        };
        let kit = KitId {
            order: OrderId(order),
            index: report.kit_index,
        };
        let phase = msg::KitPhase::try_from(report.phase).unwrap_or(msg::KitPhase::Unspecified);
        let mut st = self.state.lock().await;
        if !report.slots.is_empty() && st.schedule.kit(kit).is_some() {
            st.quality.insert(kit, report.slots.clone());
        }
        let finished_here = |st: &mut State| {
            if st
                .outstanding
                .get(&cell)
                .is_some_and(|o| o.kit == kit && o.epoch == epoch)
            {
                st.outstanding.remove(&cell);
            }
        };
        match phase {
            msg::KitPhase::Building => {
                let action = report.current_action.as_str();
                let before = st.schedule.kit(kit).map(|k| k.state.clone());
                match st.schedule.kit_started(kit, &cell, epoch, action) {
                    Ok(()) => {
                        if let Some(out) = st.outstanding.get_mut(&cell)
                            && out.kit == kit
                            && out.epoch == epoch
                        {
                            out.acked = true;
                        }
                        let now = st.schedule.kit(kit).cloned();
                        if let Some(now) = now
                            && before.as_ref() != Some(&now.state)
                            && let Err(e) = self.store.save_kit(&now).await
                        {
                            tracing::error!(%kit, "persisting building: {e}");
                        }
                    }
                    Err(stale) => tracing::debug!(%cell, "ignoring a building report: {stale}"),
                }
            }
            msg::KitPhase::Built => {
                match self
                    .store
                    .complete(kit, &cell, epoch, report.verified)
                    .await
                {
                    Ok(Completed::First { reconciled }) => {
                        st.stats.completed += 1;
                        if reconciled {
                            st.stats.reconciled += 1;
                        }
                        tracing::info!(%kit, %cell, epoch, reconciled, verified = report.verified, "kit built")
                    }
                    Ok(Completed::Duplicate {
                        cell: first,
                        epoch: e,
                    }) => {
                        st.stats.duplicates += 1;
                        tracing::debug!(%kit, %cell, "duplicate completion (first by {first} at epoch {e})")
                    }
                    Err(StoreError::UnknownKit(_)) => {
                        tracing::warn!(%kit, %cell, "ignoring a completion of an unknown kit");
                        return;
                    }
                    Err(e) => {
                        // Not taken: the cell re-publishes it when this orchestrator restarts.
                        tracing::error!(%kit, %cell, "recording a completion: {e}");
                        return;
                    }
                }
                finished_here(&mut st);
                let now = sql_store::now_ms();
                match st
                    .schedule
                    .kit_done(kit, &cell, epoch, report.verified, now)
                {
                    Completion::Reconciled { revoked } => {
                        tracing::info!(%kit, %cell, ?revoked, "stale completion reconciled");
                        self.record_last_attempt(&st, kit).await;
                    }
                    Completion::Recorded => self.record_last_attempt(&st, kit).await,
                    Completion::NeverHeld => {
                        tracing::warn!(%kit, %cell, epoch, "ignoring a completion from a cell that never held the kit at that epoch");
                    }
                    Completion::Duplicate | Completion::Unknown => {}
                }
                self.settle(&mut st).await;
            }
            msg::KitPhase::Blocked => {
                let mut reason = if report.reason.is_empty() {
                    "not enough parts".to_string()
                } else {
                    report.reason.clone()
                };
                if !report.missing.is_empty() {
                    let mut missing: Vec<_> = report.missing.iter().collect();
                    missing.sort();
                    let list: Vec<String> = missing
                        .iter()
                        .map(|(sku, n)| format!("{sku} x{n}"))
                        .collect();
                    reason = format!("{reason} (missing {})", list.join(", "));
                }
                // A cell given back a kit it once reported blocked (its stock changed since) may
                // answer the new assignment with that old final state: it is not building the
                // kit, so the report is taken for the epoch it holds now, rather than leaving
                // the kit (and the cell's one dispatch slot) waiting for a report that never
                // comes. Any other report of an older epoch is stale.
                let epoch = match st.outstanding.get(&cell) {
                    Some(out) if out.kit == kit && out.epoch > epoch && !out.acked => {
                        tracing::warn!(%cell, %kit, reported = epoch, current = out.epoch,
                            "the cell answered a new assignment with its old blocked report: taken as the current one");
                        out.epoch
                    }
                    _ => epoch,
                };
                match st.schedule.kit_blocked(kit, &cell, epoch, &reason) {
                    Ok(changes) => {
                        st.stats.blocked += 1;
                        if st
                            .outstanding
                            .get(&cell)
                            .is_some_and(|o| o.kit == kit && o.epoch == epoch)
                        {
                            st.outstanding.remove(&cell);
                        }
                        self.commit(&mut st, changes).await;
                    }
                    Err(stale) => tracing::debug!(%cell, "ignoring a blocked report: {stale}"),
                }
            }
            msg::KitPhase::Failed => {
                let reason = if report.reason.is_empty() {
                    "failed without a reason".to_string()
                } else {
                    report.reason.clone()
                };
                let now = sql_store::now_ms();
                match st.schedule.kit_failed(kit, &cell, epoch, &reason, now) {
                    Ok(changes) => {
                        st.stats.failed += 1;
                        tracing::warn!(%kit, %cell, epoch, "kit failed: {reason}");
                        self.record_last_attempt(&st, kit).await;
                        finished_here(&mut st);
                        self.commit(&mut st, changes).await;
                    }
                    Err(stale) => tracing::debug!(%cell, "ignoring a failed report: {stale}"),
                }
            }
            other => tracing::debug!(%cell, %kit, ?other, "ignoring a kit report"),
        }
    }

    /// Persist the attempt the schedule just recorded for `kit`; a lost write leaves the attempt
    /// in memory only (listed until a restart), never the kit's state behind.
    async fn record_last_attempt(&self, st: &State, kit: KitId) {
        let attempts = st.schedule.attempts(kit);
        let Some(last) = attempts.last() else { return };
        let number = u32::try_from(attempts.len()).unwrap_or(u32::MAX);
        if let Err(e) = self.store.add_attempt(kit, number, last).await {
            tracing::error!(%kit, "recording attempt {number}: {e}");
        }
    }

    async fn on_tick(&self) {
        let mut guard = self.state.lock().await;
        let st = &mut *guard;
        let probation = st.schedule.tick(sql_store::now_ms());
        if !probation.is_empty() {
            self.commit(st, probation).await;
        }
        if !st.grace_done && self.started.elapsed() >= self.config.restore_grace {
            st.grace_done = true;
            let absent: Vec<CellId> = st
                .schedule
                .cells_awaiting_report()
                .into_iter()
                .filter(|c| !st.alive.contains(c))
                .collect();
            for cell in absent {
                tracing::warn!(%cell, "cell holding restored kits did not come back");
                let changes = st.schedule.cell_lost(&cell);
                self.commit(st, changes).await;
            }
        }
        let mut unsent = Vec::new();
        for (cell, out) in st.outstanding.iter_mut() {
            if out.acked {
                continue;
            }
            if !out.persisted {
                if let Some(kit) = st.schedule.kit(out.kit)
                    && self.store.save_kit(kit).await.is_ok()
                {
                    out.persisted = true;
                } else {
                    continue;
                }
            }
            unsent.push((cell.clone(), out.assignment.clone()));
        }
        for (cell, a) in unsent {
            self.put(&cell, &a).await;
        }
        self.settle(st).await;
    }

    // --- queries -----------------------------------------------------------------------------

    async fn reply(&self, query: &Query, bytes: Vec<u8>) {
        if let Err(e) = query.reply(query.key_expr().clone(), bytes).await {
            tracing::warn!(key = %query.key_expr(), "replying: {e}");
        }
    }

    async fn on_submit(&self, query: Query) {
        let reply = match query.payload() {
            None => submit_error("the query carries no OrderSubmit payload".to_string()),
            Some(p) => match msg::decode_payload::<msg::OrderSubmit>(p) {
                Err(e) => submit_error(e.to_string()),
                Ok(submit) => self.submit(submit).await,
            },
        };
        self.reply(&query, msg::encode(&reply)).await;
    }

    async fn submit(&self, submit: msg::OrderSubmit) -> msg::OrderSubmitReply {
        let Some(order) = submit.order else {
            return submit_error("the submission has no order".to_string());
        };
        let priority = match msg::Priority::try_from(order.priority) {
            Ok(msg::Priority::Normal) => Priority::Normal,
            Ok(msg::Priority::High) => Priority::High,
            Err(_) => return submit_error(format!("unknown priority {}", order.priority)),
        };
        let cap = self.config.max_order_quantity;
        if order.quantity > cap {
            tracing::info!(quantity = order.quantity, cap, submitter = %submit.submitter, "order refused: over the cap");
            return submit_error(format!(
                "quantity {} is over the orchestrator's cap of {cap} kits per order \
                 (--max-order-quantity): split the order",
                order.quantity
            ));
        }
        let mut st = self.state.lock().await;
        if let Err(refusal) = st.schedule.check(&order.kit_design, order.quantity) {
            let mut reason = refusal.to_string();
            if let crate::assign::Refusal::UnknownDesign { .. } = refusal {
                let known: Vec<&str> = st.designs.keys().map(String::as_str).collect();
                reason = if known.is_empty() {
                    format!(
                        "{reason}: the orchestrator knows no design (push a goal workstation \
                         with `kitfleet ontology push`, or start it with --designs)"
                    )
                } else {
                    format!("{reason}: known designs are {}", known.join(", "))
                };
            }
            tracing::info!(design = %order.kit_design, submitter = %submit.submitter, "order refused: {reason}");
            return submit_error(reason);
        }
        let request_id = if submit.request_id.is_empty() {
            format!("{}-{}", self.run, self.seq.fetch_add(1, Ordering::Relaxed))
        } else {
            // Apart from the orchestrator's own ids, which are `<run>-<n>`.
            format!("client:{}", submit.request_id)
        };
        let request = OrderRequest {
            request_id,
            design: order.kit_design.clone(),
            quantity: order.quantity,
            priority,
            due_ms: (order.due_at_ms != 0).then_some(order.due_at_ms),
        };
        let submitted = match self.store.submit(&request).await {
            Ok(s) => s,
            Err(e @ crate::store::StoreError::RequestConflict { .. }) => {
                return submit_error(e.to_string());
            }
            Err(e) => {
                return submit_error(format!("the orchestrator could not store the order: {e}"));
            }
        };
        let id = submitted.order.id;
        if !submitted.fresh {
            // A retry of an order already stored, and scheduled since.
            tracing::info!(order = %id, request = %request.request_id, "order submitted again; nothing added");
            return msg::OrderSubmitReply {
                outcome: Some(msg::order_submit_reply::Outcome::OrderId(id.to_string())),
            };
        }
        let mut changes = match st.schedule.submit(submitted.kits) {
            Ok(c) => c,
            Err(refusal) => return submit_error(refusal.to_string()),
        };
        changes.extend(st.schedule.rebalance());
        tracing::info!(order = %id, design = %request.design, quantity = request.quantity, priority = priority.as_str(), "order accepted");
        self.commit(&mut st, changes).await;
        msg::OrderSubmitReply {
            outcome: Some(msg::order_submit_reply::Outcome::OrderId(id.to_string())),
        }
    }

    async fn on_cells(&self, query: Query) {
        let st = self.state.lock().await;
        let listing = msg::CellHealthListing {
            cells: st
                .schedule
                .health()
                .into_iter()
                .map(|(cell, alive, health)| health_message(&cell, alive, health))
                .collect(),
            error: String::new(),
        };
        drop(st);
        self.reply(&query, msg::encode(&listing)).await;
    }

    async fn on_reset(&self, query: Query) {
        let reply = match self.keys.parse(query.key_expr().as_str()) {
            Ok(FleetKey::OrchestratorCellReset(name)) => self.reset(CellId(name)).await,
            _ => msg::CellResetReply {
                reset: false,
                error: format!("{} is not a cell's reset key", query.key_expr()),
            },
        };
        self.reply(&query, msg::encode(&reply)).await;
    }

    async fn reset(&self, cell: CellId) -> msg::CellResetReply {
        let mut st = self.state.lock().await;
        match st.schedule.reset_cell(&cell) {
            Some(changes) => {
                tracing::info!(%cell, "circuit breaker reset by an operator");
                self.commit(&mut st, changes).await;
                msg::CellResetReply {
                    reset: true,
                    error: String::new(),
                }
            }
            None => msg::CellResetReply {
                reset: false,
                error: format!("unknown cell {cell}"),
            },
        }
    }

    async fn on_list(&self, query: Query) {
        let wanted = match query.payload() {
            None => Ok(msg::OrderQuery::default()),
            Some(p) => msg::decode_payload::<msg::OrderQuery>(p),
        };
        let listing = match wanted {
            Err(e) => msg::OrderListing {
                error: e.to_string(),
                ..Default::default()
            },
            Ok(q) => self.listing(&q.order_id).await,
        };
        self.reply(&query, msg::encode(&listing)).await;
    }

    async fn listing(&self, order_id: &str) -> msg::OrderListing {
        let failed = |error: String| msg::OrderListing {
            error,
            ..Default::default()
        };
        let orders = if order_id.is_empty() {
            match self.store.orders().await {
                Ok(o) => o,
                Err(e) => return failed(format!("reading orders: {e}")),
            }
        } else {
            let Ok(id) = order_id.parse::<i64>() else {
                return failed(format!("{order_id:?} is not an order id (a number)"));
            };
            match self.store.order(OrderId(id)).await {
                Ok(Some(o)) => vec![o],
                Ok(None) => return failed(format!("unknown order {order_id}")),
                Err(e) => return failed(format!("reading order {order_id}: {e}")),
            }
        };
        let mut summaries = Vec::with_capacity(orders.len());
        let mut missing = Vec::new();
        {
            let st = self.state.lock().await;
            for (i, order) in orders.iter().enumerate() {
                let mut kits = Vec::with_capacity(order.quantity as usize);
                for index in 0..order.quantity {
                    match st.schedule.kit(KitId {
                        order: order.id,
                        index,
                    }) {
                        Some(kit) => {
                            let mut k = kit_message(kit, st.schedule.attempts(kit.id));
                            k.slots = st.quality.get(&kit.id).cloned().unwrap_or_default();
                            kits.push(k);
                        }
                        None => {
                            missing.push(i);
                            break;
                        }
                    }
                }
                summaries.push(msg::OrderSummary {
                    order: Some(order_message(order)),
                    kits,
                });
            }
        }
        // Kits the schedule does not hold (a design no longer served): as stored.
        for i in missing {
            match self.store.kits_of(orders[i].id).await {
                Ok(kits) => summaries[i].kits = kits.iter().map(|k| kit_message(k, &[])).collect(),
                Err(e) => return failed(format!("reading kits of order {}: {e}", orders[i].id)),
            }
        }
        msg::OrderListing {
            orders: summaries,
            error: String::new(),
        }
    }
}
