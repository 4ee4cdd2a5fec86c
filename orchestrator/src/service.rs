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
//! The protocol is the [`Dispatcher`]'s (pure: event in, effects out). This module is its I/O
//! shell: every stream (liveliness, statuses, kit reports, the redispatch tick, queries and the
//! handle's own calls) is forwarded into one bounded channel of [`Input`]s, read by one task
//! that owns the dispatcher and carries out its effects in order. **Persist, then send.** Every
//! change is written with [`Store::apply`] (or [`Store::save_kit`], [`Store::complete`]) before
//! anything about it is handed to the sender task, so the SQL state is never behind what a cell
//! was told; a restart restores the schedule from the store and carries on.

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use tokio::sync::{mpsc, oneshot};
use tokio::task::JoinHandle;
use wire::admission::{self, GateLimits, QueryGate};
use wire::{FleetKey, FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::query::Query;
use zenoh::sample::{Sample, SampleKind};

use crate::assign::Schedule;
use crate::attempt::FailurePolicy;
use crate::design::KitDesign;
pub use crate::dispatch::ServiceStats;
use crate::dispatch::{DispatchConfig, Dispatcher, Effect, Event, KitReport};
pub use crate::messages::{assignment_id, kit_message, report_of};
use crate::messages::{health_message, order_message, submit_error};
use crate::order::{CellId, Kit, KitId, Order, OrderId, OrderRequest};
use crate::policy::PolicyName;
use crate::store::{Store, StoreError};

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
/// schedules them in one step, so an order of 200,000 kits stalled the orchestrator.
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

/// Inputs waiting for the dispatcher's task. Past it, each stream waits for room
/// (back-pressure onto Zenoh's own bounded channels, nothing dropped).
const INPUTS: usize = 1024;

/// Assignments waiting for the sender task. Past it, the dispatcher's task waits for room
/// (back-pressure, nothing dropped): a fleet's puts are small and the sender is never far
/// behind unless the link is.
const OUTBOX: usize = 4096;

/// Everything the dispatcher's task reads: the service's streams, merged.
enum Input {
    /// A cell's liveliness token came or went.
    Liveliness(Sample),
    /// A put on `cells/*/status`.
    Status(Sample),
    /// A put on `cells/*/kits`.
    Kits(Sample),
    /// The redispatch period passed.
    Tick,
    /// A query's or the handle's request.
    Command(Command),
}

/// The kits the schedule holds for each order listed, and the indexes of orders whose kits it
/// does not hold (a design no longer served), to be read from the store.
type Listed = (Vec<msg::OrderSummary>, Vec<usize>);

/// A request to the dispatcher's task, answered on its channel.
enum Command {
    Submit(msg::OrderSubmit, oneshot::Sender<msg::OrderSubmitReply>),
    Listing(Vec<Order>, oneshot::Sender<Listed>),
    Cells(oneshot::Sender<msg::CellHealthListing>),
    Reset(CellId, oneshot::Sender<msg::CellResetReply>),
    Snapshot(oneshot::Sender<Vec<Kit>>),
    Stats(oneshot::Sender<ServiceStats>),
    AddDesigns(Vec<KitDesign>, oneshot::Sender<Vec<String>>),
    Designs(oneshot::Sender<Vec<String>>),
}

/// A running orchestrator; [`Orchestrator::stop`] (or dropping it) stops its tasks.
pub struct Orchestrator {
    inputs: mpsc::Sender<Input>,
    store: Store,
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

/// Forward every sample of `sub` into `inputs` as `wrap(sample)` until either closes.
fn forward(
    sub: Subscriber<FifoChannelHandler<Sample>>,
    inputs: mpsc::Sender<Input>,
    wrap: fn(Sample) -> Input,
) -> JoinHandle<()> {
    tokio::spawn(async move {
        while let Ok(sample) = sub.recv_async().await {
            if inputs.send(wrap(sample)).await.is_err() {
                return;
            }
        }
    })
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
        let dispatch_config = DispatchConfig {
            default_tool_change_secs: config.default_tool_change_secs,
            restore_grace_ms: i64::try_from(config.restore_grace.as_millis()).unwrap_or(i64::MAX),
            max_order_quantity: config.max_order_quantity,
        };
        let designs = by_name.len();
        let dispatcher = Dispatcher::new(schedule, by_name, dispatch_config, sql_store::now_ms());
        tracing::info!(designs, restored, "orchestrator starting");
        let (outbox, to_send) = mpsc::channel(OUTBOX);
        let (inputs, from_streams) = mpsc::channel(INPUTS);
        let shell = Shell {
            dispatcher,
            keys: keys.clone(),
            store: store.clone(),
            outbox,
            run: format!("{}-{}", session.zid(), sql_store::now_ms()),
            seq: 0,
        };

        // Tasks go straight into the service, so a failure half-way stops those already running.
        let mut service = Orchestrator {
            inputs: inputs.clone(),
            store,
            tasks: Vec::new(),
            token: None,
        };
        let tasks = &mut service.tasks;
        tasks.push(tokio::spawn(send_assignments(
            session.clone(),
            keys.clone(),
            to_send,
        )));
        tasks.push(tokio::spawn(shell.run(from_streams)));
        let alive_key = keys.alive_cells();
        let alive = session
            .liveliness()
            .declare_subscriber(&alive_key)
            .history(true)
            .await
            .map_err(zenoh_err(format!("liveliness subscriber on {alive_key}")))?;
        tasks.push(forward(alive, inputs.clone(), Input::Liveliness));
        for (key, wrap) in [
            (keys.cells_status(), Input::Status as fn(Sample) -> Input),
            (keys.cells_kits(), Input::Kits),
        ] {
            let sub = session
                .declare_subscriber(&key)
                .await
                .map_err(zenoh_err(format!("subscriber on {key}")))?;
            tasks.push(forward(sub, inputs.clone(), wrap));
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
            let asks = Asks {
                inputs: inputs.clone(),
                store: service.store.clone(),
                keys: keys.clone(),
            };
            let gate = QueryGate::new(key, config.admission);
            tasks.push(tokio::spawn(admission::serve(
                queryable,
                gate,
                move |query| asks.clone().answer(kind, query),
            )));
        }
        let ticks = inputs.clone();
        let period = config.redispatch;
        tasks.push(tokio::spawn(async move {
            let mut tick = tokio::time::interval(period);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tick.tick().await;
                if ticks.send(Input::Tick).await.is_err() {
                    return;
                }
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

    /// Ask the dispatcher's task; `None` once it has stopped.
    async fn ask<T>(&self, command: impl FnOnce(oneshot::Sender<T>) -> Command) -> Option<T> {
        ask(&self.inputs, command).await
    }

    /// Every kit's current state, in order and index order.
    pub async fn snapshot(&self) -> Vec<Kit> {
        self.ask(Command::Snapshot).await.unwrap_or_default()
    }

    /// What it did since it started.
    pub async fn stats(&self) -> ServiceStats {
        self.ask(Command::Stats).await.unwrap_or_default()
    }

    /// The store behind this orchestrator.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Learn kit designs while running (a goal pushed to kb-store's ontology, say): each is
    /// added, or replaces the one of its name, and orders for it are taken at once. Returns
    /// the names that were new or changed.
    pub async fn add_designs(&self, designs: Vec<KitDesign>) -> Vec<String> {
        self.ask(|reply| Command::AddDesigns(designs, reply))
            .await
            .unwrap_or_default()
    }

    /// The names of the kit designs it takes orders for.
    pub async fn designs(&self) -> Vec<String> {
        self.ask(Command::Designs).await.unwrap_or_default()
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

/// Send `command` to the dispatcher's task and wait for its answer; `None` once it has stopped.
async fn ask<T>(
    inputs: &mpsc::Sender<Input>,
    command: impl FnOnce(oneshot::Sender<T>) -> Command,
) -> Option<T> {
    let (reply, answer) = oneshot::channel();
    inputs.send(Input::Command(command(reply))).await.ok()?;
    answer.await.ok()
}

#[derive(Clone, Copy)]
enum Ask {
    Submit,
    List,
    Cells,
    Reset,
}

/// What a query's handler needs: the way to the dispatcher's task, and the store to read
/// listings from outside it.
#[derive(Clone)]
struct Asks {
    inputs: mpsc::Sender<Input>,
    store: Store,
    keys: FleetKeys,
}

impl Asks {
    async fn answer(self, kind: Ask, query: Query) {
        let bytes = match kind {
            Ask::Submit => msg::encode(&self.submit(&query).await),
            Ask::List => msg::encode(&self.list(&query).await),
            Ask::Cells => {
                msg::encode(&ask(&self.inputs, Command::Cells).await.unwrap_or_else(|| {
                    msg::CellHealthListing {
                        cells: Vec::new(),
                        error: "the orchestrator is stopping".to_string(),
                    }
                }))
            }
            Ask::Reset => msg::encode(&self.reset(&query).await),
        };
        if let Err(e) = query.reply(query.key_expr().clone(), bytes).await {
            tracing::warn!(key = %query.key_expr(), "replying: {e}");
        }
    }

    async fn submit(&self, query: &Query) -> msg::OrderSubmitReply {
        let submit = match query.payload() {
            None => {
                return submit_error("the query carries no OrderSubmit payload".to_string());
            }
            Some(p) => match msg::decode_payload::<msg::OrderSubmit>(p) {
                Err(e) => return submit_error(e.to_string()),
                Ok(submit) => submit,
            },
        };
        ask(&self.inputs, |reply| Command::Submit(submit, reply))
            .await
            .unwrap_or_else(|| submit_error("the orchestrator is stopping".to_string()))
    }

    async fn reset(&self, query: &Query) -> msg::CellResetReply {
        match self.keys.parse(query.key_expr().as_str()) {
            Ok(FleetKey::OrchestratorCellReset(name)) => {
                ask(&self.inputs, |reply| Command::Reset(CellId(name), reply))
                    .await
                    .unwrap_or_else(|| msg::CellResetReply {
                        reset: false,
                        error: "the orchestrator is stopping".to_string(),
                    })
            }
            _ => msg::CellResetReply {
                reset: false,
                error: format!("{} is not a cell's reset key", query.key_expr()),
            },
        }
    }

    async fn list(&self, query: &Query) -> msg::OrderListing {
        let wanted = match query.payload() {
            None => Ok(msg::OrderQuery::default()),
            Some(p) => msg::decode_payload::<msg::OrderQuery>(p),
        };
        match wanted {
            Err(e) => listing_error(e.to_string()),
            Ok(q) => self.listing(&q.order_id).await,
        }
    }

    /// The orders are read from the store here, their kits from the schedule in the
    /// dispatcher's task, and kits the schedule does not hold from the store again.
    async fn listing(&self, order_id: &str) -> msg::OrderListing {
        let orders = if order_id.is_empty() {
            match self.store.orders().await {
                Ok(o) => o,
                Err(e) => return listing_error(format!("reading orders: {e}")),
            }
        } else {
            let Ok(id) = order_id.parse::<i64>() else {
                return listing_error(format!("{order_id:?} is not an order id (a number)"));
            };
            match self.store.order(OrderId(id)).await {
                Ok(Some(o)) => vec![o],
                Ok(None) => return listing_error(format!("unknown order {order_id}")),
                Err(e) => return listing_error(format!("reading order {order_id}: {e}")),
            }
        };
        let ids: Vec<OrderId> = orders.iter().map(|o| o.id).collect();
        let Some((mut summaries, missing)) =
            ask(&self.inputs, |reply| Command::Listing(orders, reply)).await
        else {
            return listing_error("the orchestrator is stopping".to_string());
        };
        // Kits the schedule does not hold (a design no longer served): as stored.
        for i in missing {
            match self.store.kits_of(ids[i]).await {
                Ok(kits) => summaries[i].kits = kits.iter().map(|k| kit_message(k, &[])).collect(),
                Err(e) => return listing_error(format!("reading kits of order {}: {e}", ids[i])),
            }
        }
        msg::OrderListing {
            orders: summaries,
            error: String::new(),
        }
    }
}

fn listing_error(error: String) -> msg::OrderListing {
    msg::OrderListing {
        error,
        ..Default::default()
    }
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

/// The dispatcher's task: owns the dispatcher, reads the merged inputs one at a time and
/// carries out each one's effects before the next.
struct Shell {
    dispatcher: Dispatcher,
    keys: FleetKeys,
    store: Store,
    outbox: mpsc::Sender<(CellId, msg::KitAssignment)>,
    /// Unique per run: request ids of orders submitted through this run.
    run: String,
    seq: u64,
}

impl Shell {
    async fn run(mut self, mut inputs: mpsc::Receiver<Input>) {
        while let Some(input) = inputs.recv().await {
            match input {
                Input::Liveliness(sample) => {
                    if let Some(event) = self.liveliness(&sample) {
                        self.feed(event).await;
                    }
                }
                Input::Status(sample) => {
                    if let Some(event) = self.status(&sample) {
                        self.feed(event).await;
                    }
                }
                Input::Kits(sample) => {
                    if let Some(event) = self.kit_report(&sample) {
                        self.feed(event).await;
                    }
                }
                Input::Tick => self.feed(Event::Tick).await,
                Input::Command(command) => self.command(command).await,
            }
        }
    }

    // --- reading the wire --------------------------------------------------------------------

    fn liveliness(&self, sample: &Sample) -> Option<Event> {
        let Ok(FleetKey::AliveCell(name)) = self.keys.parse(sample.key_expr().as_str()) else {
            tracing::debug!(key = %sample.key_expr(), "ignoring a liveliness token");
            return None;
        };
        Some(match sample.kind() {
            SampleKind::Put => Event::CellAlive(CellId(name)),
            SampleKind::Delete => Event::CellLost(CellId(name)),
        })
    }

    fn status(&self, sample: &Sample) -> Option<Event> {
        let Ok(FleetKey::CellStatus(name)) = self.keys.parse(sample.key_expr().as_str()) else {
            tracing::debug!(key = %sample.key_expr(), "ignoring a status key");
            return None;
        };
        let status: msg::CellStatus = match msg::decode_payload(sample.payload()) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(cell = %name, "ignoring a status: {e}");
                return None;
            }
        };
        if !status.cell.is_empty() && status.cell != name {
            tracing::warn!(key = %sample.key_expr(), named = %status.cell, "ignoring a status published under another cell's key");
            return None;
        }
        Some(Event::Status(CellId(name), Box::new(status)))
    }

    fn kit_report(&self, sample: &Sample) -> Option<Event> {
        let Ok(FleetKey::CellKits(name)) = self.keys.parse(sample.key_expr().as_str()) else {
            tracing::debug!(key = %sample.key_expr(), "ignoring a kits key");
            return None;
        };
        let report: msg::KitState = match msg::decode_payload(sample.payload()) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(cell = %name, "ignoring a kit report: {e}");
                return None;
            }
        };
        match KitReport::read(&name, &report) {
            Ok(read) => Some(Event::Kit(CellId(name), read)),
            Err(unread) => {
                tracing::warn!(key = %sample.key_expr(), "ignoring a kit report: {unread}");
                None
            }
        }
    }

    // --- carrying out ------------------------------------------------------------------------

    /// Hand `event` to the dispatcher and carry out its effects, and those of the events the
    /// effects answer with, before anything else is read.
    async fn feed(&mut self, event: Event) {
        let effects = self.dispatcher.handle(event, sql_store::now_ms());
        self.carry_all(effects).await;
    }

    async fn carry_out(&mut self, effects: Vec<Effect>, answers: &mut VecDeque<Event>) {
        for effect in effects {
            match effect {
                Effect::Apply(changes) => {
                    if let Err(e) = self.store.apply(&changes).await {
                        // Each dispatch writes its kit's row again before putting it, so an
                        // assignment never goes out unpersisted; a lost queued/blocked write is
                        // rewritten by the next.
                        tracing::error!("persisting {} schedule change(s): {e}", changes.len());
                    }
                }
                Effect::SaveKit(kit) => {
                    if let Err(e) = self.store.save_kit(&kit).await {
                        tracing::error!(kit = %kit.id, "persisting its state: {e}");
                    }
                }
                Effect::Dispatch {
                    cell,
                    kit,
                    assignment,
                } => match self.store.save_kit(&kit).await {
                    Ok(_) => self.put(cell, assignment).await,
                    Err(e) => {
                        tracing::error!(kit = %kit.id, %cell, "persisting a dispatch: {e}");
                        answers.push_back(Event::Unpersisted {
                            cell,
                            kit: kit.id,
                            epoch: kit.epoch,
                        });
                    }
                },
                Effect::Put { cell, assignment } => self.put(cell, assignment).await,
                Effect::Complete {
                    cell,
                    kit,
                    epoch,
                    verified,
                } => {
                    if let Some(event) = self.complete(cell, kit, epoch, verified).await {
                        answers.push_back(event);
                    }
                }
                Effect::AddAttempt {
                    kit,
                    number,
                    attempt,
                } => {
                    if let Err(e) = self.store.add_attempt(kit, number, &attempt).await {
                        tracing::error!(%kit, "recording attempt {number}: {e}");
                    }
                }
            }
        }
    }

    /// Record a built report; the event that answers it, or `None` if it is not taken.
    async fn complete(
        &self,
        cell: CellId,
        kit: KitId,
        epoch: u32,
        verified: bool,
    ) -> Option<Event> {
        match self.store.complete(kit, &cell, epoch, verified).await {
            Ok(recorded) => Some(Event::Completed {
                cell,
                kit,
                epoch,
                verified,
                recorded,
            }),
            Err(StoreError::UnknownKit(_)) => {
                tracing::warn!(%kit, %cell, "ignoring a completion of an unknown kit");
                None
            }
            Err(e) => {
                // Not taken: the cell re-publishes it when this orchestrator restarts.
                tracing::error!(%kit, %cell, "recording a completion: {e}");
                None
            }
        }
    }

    /// Hand `assignment` to the sender task, which puts it on the cell's orders key.
    async fn put(&self, cell: CellId, assignment: msg::KitAssignment) {
        if self.outbox.send((cell, assignment)).await.is_err() {
            tracing::warn!("the assignment sender has stopped; not sent");
        }
    }

    // --- requests ----------------------------------------------------------------------------

    async fn command(&mut self, command: Command) {
        // A requester that has gone is no reason to stop: its answer is dropped.
        match command {
            Command::Submit(submit, reply) => {
                let answer = self.submit(submit).await;
                let _ = reply.send(answer);
            }
            Command::Listing(orders, reply) => {
                let _ = reply.send(self.listed(&orders));
            }
            Command::Cells(reply) => {
                let cells = self
                    .dispatcher
                    .schedule()
                    .health()
                    .into_iter()
                    .map(|(cell, alive, health)| health_message(&cell, alive, health))
                    .collect();
                let _ = reply.send(msg::CellHealthListing {
                    cells,
                    error: String::new(),
                });
            }
            Command::Reset(cell, reply) => {
                let answer = match self.dispatcher.reset(&cell, sql_store::now_ms()) {
                    Some(effects) => {
                        self.carry_all(effects).await;
                        msg::CellResetReply {
                            reset: true,
                            error: String::new(),
                        }
                    }
                    None => msg::CellResetReply {
                        reset: false,
                        error: format!("unknown cell {cell}"),
                    },
                };
                let _ = reply.send(answer);
            }
            Command::Snapshot(reply) => {
                let mut kits: Vec<Kit> = self.dispatcher.schedule().kits().cloned().collect();
                kits.sort_by_key(|k| k.id);
                let _ = reply.send(kits);
            }
            Command::Stats(reply) => {
                let _ = reply.send(self.dispatcher.stats().clone());
            }
            Command::AddDesigns(designs, reply) => {
                let _ = reply.send(self.dispatcher.add_designs(designs));
            }
            Command::Designs(reply) => {
                let _ = reply.send(self.dispatcher.designs());
            }
        }
    }

    /// Carry out `effects` and every event they answer with.
    async fn carry_all(&mut self, effects: Vec<Effect>) {
        let mut pending = VecDeque::new();
        self.carry_out(effects, &mut pending).await;
        while let Some(event) = pending.pop_front() {
            let effects = self.dispatcher.handle(event, sql_store::now_ms());
            self.carry_out(effects, &mut pending).await;
        }
    }

    async fn submit(&mut self, submit: msg::OrderSubmit) -> msg::OrderSubmitReply {
        let Some(order) = submit.order else {
            return submit_error("the submission has no order".to_string());
        };
        let priority = match self.dispatcher.admit(
            &order.kit_design,
            order.quantity,
            order.priority,
        ) {
            Ok(a) => a,
            Err(reason) => {
                tracing::info!(design = %order.kit_design, quantity = order.quantity, submitter = %submit.submitter, "order refused: {reason}");
                return submit_error(reason);
            }
        };
        let request_id = if submit.request_id.is_empty() {
            self.seq += 1;
            format!("{}-{}", self.run, self.seq - 1)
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
            Err(e @ StoreError::RequestConflict { .. }) => return submit_error(e.to_string()),
            Err(e) => {
                return submit_error(format!("the orchestrator could not store the order: {e}"));
            }
        };
        let id = submitted.order.id;
        let accepted = msg::OrderSubmitReply {
            outcome: Some(msg::order_submit_reply::Outcome::OrderId(id.to_string())),
        };
        if !submitted.fresh {
            // A retry of an order already stored, and scheduled since.
            tracing::info!(order = %id, request = %request.request_id, "order submitted again; nothing added");
            return accepted;
        }
        match self.dispatcher.accept(submitted.kits, sql_store::now_ms()) {
            Ok(effects) => {
                tracing::info!(order = %id, design = %request.design, quantity = request.quantity, priority = priority.as_str(), "order accepted");
                self.carry_all(effects).await;
                accepted
            }
            Err(refusal) => submit_error(refusal.to_string()),
        }
    }

    fn listed(&self, orders: &[Order]) -> Listed {
        let schedule = self.dispatcher.schedule();
        let mut summaries = Vec::with_capacity(orders.len());
        let mut missing = Vec::new();
        for (i, order) in orders.iter().enumerate() {
            let mut kits = Vec::with_capacity(order.quantity as usize);
            for index in 0..order.quantity {
                let Some(kit) = schedule.kit(KitId {
                    order: order.id,
                    index,
                }) else {
                    missing.push(i);
                    break;
                };
                let mut k = kit_message(kit, schedule.attempts(kit.id));
                k.slots = self.dispatcher.quality(kit.id).to_vec();
                kits.push(k);
            }
            summaries.push(msg::OrderSummary {
                order: Some(order_message(order)),
                kits,
            });
        }
        (summaries, missing)
    }
}
