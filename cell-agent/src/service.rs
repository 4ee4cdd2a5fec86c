//! A cell agent serving the fleet: kit assignments in, BuildKit, kit reports and status out.
//!
//! [`CellService::run`] takes `KitAssignment`s from the orchestrator on `cells/<cell>/orders`
//! and builds them one at a time with [`CellAgent::build_kit`], against the goal workstation
//! of each kit design the cell was given. It reports on `cells/<cell>/kits`:
//!
//! - `BUILDING` when a kit starts and at each action (with the action's name);
//! - `BUILT` (with `verified`: the kit checked against its design), `BLOCKED` (the SKUs short)
//!   or `FAILED` (recovery ran out, or the cell has no goal for the design) when it ends.
//!
//! An arm fault ends no kit: the cell reports itself `FAULTED` with the controller's
//! StateDescription and takes no more kits, and the orchestrator places the kit elsewhere.
//!
//! Between kits the cell's material flow (`cells/<cell>/supply`: a conveyor and stock room,
//! the sim's or a real cell's) ships the finished kit and restocks the cell, so that every kit
//! starts from the cell's workstation layout; its reply is the stock the cell reports. A cell
//! without one reports the stock of its workstation file.
//!
//! The goals can change while the cell serves ([`CellService::follow_goals`]: a kit design
//! pushed to kb-store's ontology), between kits; the status's capabilities list the designs.
//!
//! `CellStatus` (state, current kit and action, last verification, stock, capabilities) goes
//! out on every change and every [`ServiceConfig::status_period`]. Assignments are
//! deduplicated by (order, kit, epoch): the orchestrator re-puts an assignment until it hears
//! of it, and a kit taken back (`revoked`) before it starts is dropped. The final states of
//! recent kits are put again whenever the orchestrator's liveliness token appears, so that a
//! restarted orchestrator hears of kits finished while it was down.
//!
//! A kit begun is recorded in the world model's database until the cell is clear again
//! (restocked, or the kit given up untouched): an agent that starts after one killed mid-kit
//! scraps the half-built kit and restocks before it takes a kit, since it starts from its
//! workstation file.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::Arc;
use std::time::Duration;

use ontology::skill::SkillSet;
use ontology::workstation::{ObjectClass, Workstation};
use tokio::sync::{mpsc, watch};
use wire::msg::{
    self, BuildKitEvent, CellState, CellStatus, EventPhase, KitAssignment, KitPhase, PlanSource,
};
use wire::{FleetKeys, KeyError, WireError};
use zenoh::Session;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::SampleKind;

use crate::buildkit::{
    CellAgent, KitFailure, KitJob, KitOutcome, KitReport, SkillHandle, skills_of,
};
use crate::events::EventSink;
use crate::fleet::{FleetError, FleetLink};
use crate::plan::PlanStep;
use crate::world_model::WorldModel;
use kb_client::PlanClient;

/// How a serving cell behaves.
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// How often the status is put even when nothing changed (the orchestrator and watchers
    /// take a silent cell's last status as current).
    pub status_period: Duration,
    /// How long a material-flow request may take.
    pub supply_timeout: Duration,
    /// How many finished kits' final states are kept to put again for a new orchestrator.
    pub recent_kits: usize,
    /// The speed factor the cell reports (2.0: it runs plans twice as fast as nominal).
    pub speed: f64,
    /// The cell's workstation file as text: with it, each kit's plan is pulled from kb-store's
    /// plan library first (planned locally when kb-store is down or has none).
    pub workstation_xml: Option<String>,
    /// How long kb-store may take to answer a plan request.
    pub plan_timeout: Duration,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        ServiceConfig {
            status_period: Duration::from_secs(1),
            supply_timeout: Duration::from_secs(5),
            recent_kits: 64,
            speed: 1.0,
            workstation_xml: None,
            plan_timeout: Duration::from_secs(10),
        }
    }
}

/// Why a cell could not serve.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// The cell name is not a valid key chunk.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A Zenoh declaration failed.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// Publishing the status failed.
    #[error(transparent)]
    Fleet(#[from] FleetError),
}

/// What a cell did while it served.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ServiceSummary {
    /// Kits built and verified.
    pub kits_built: u64,
    /// Kits that ended blocked or failed.
    pub kits_not_built: u64,
    /// Actions whose preconditions and effects all verified.
    pub actions_verified: u64,
    /// Recoveries made.
    pub recoveries: u64,
    /// Kits whose plan came from kb-store (the rest were planned by the cell).
    pub plans_pulled: u64,
    /// The StateDescription of the arm fault that stopped the cell, if one did.
    pub fault: Option<String>,
}

/// The kit being built: its assignment and what the events say of it so far.
struct Current {
    assignment: KitAssignment,
    action: String,
    started_ms: i64,
    plan_source: PlanSource,
}

/// A cell agent joined to the fleet, serving kit assignments; see the module doc.
pub struct CellService {
    /// The agent, home between kits; a kit's build task holds it while it runs.
    agent: Option<CellAgent>,
    /// The agent's initial workstation and skill set, for statuses while a kit runs.
    init: Workstation,
    skills: SkillHandle,
    world: WorldModel,
    link: FleetLink,
    session: Session,
    keys: FleetKeys,
    goals: BTreeMap<String, Workstation>,
    /// New goal sets while serving (kb-store's ontology, say); taken between kits.
    goal_updates: Option<watch::Receiver<BTreeMap<String, Workstation>>>,
    config: ServiceConfig,
    supply_key: String,
    kits: Publisher<'static>,
    orders: Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    orchestrator: Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    progress: mpsc::UnboundedReceiver<BuildKitEvent>,
    inbox: Inbox,
    stock: BTreeMap<String, u32>,
    status: CellStatus,
    summary: ServiceSummary,
    /// The last kit's leftovers are still in the cell: its restock went unanswered.
    uncleared: bool,
    /// The cell's material flow has answered at least once (a cell without one never
    /// ships kits out, and is never taken for uncleared).
    supplied: bool,
}

/// Everything the serving loop reads, merged from its streams.
enum Input {
    /// The build task ended, with the agent and the kit's outcome.
    Ended(Box<Result<(CellAgent, KitOutcome), tokio::task::JoinError>>),
    /// A put on the cell's orders key.
    Assignment(zenoh::sample::Sample),
    /// The orchestrator's liveliness token came or went.
    OrchestratorToken(zenoh::sample::Sample),
    /// A new goal set.
    Goals(BTreeMap<String, Workstation>),
    /// An event of the kit being built.
    Progress(BuildKitEvent),
    /// The status period passed.
    Tick,
    /// A stream ended (or `stop` turned true): read no more of it.
    Closed(Stream),
}

/// The streams that can end.
#[derive(Clone, Copy)]
enum Stream {
    Orders,
    Orchestrator,
    Stop,
}

/// Which streams are still read.
struct Open {
    orders: bool,
    orchestrator: bool,
    stop: bool,
}

/// A kit being built: what the events say of it, and the task holding the agent.
struct Building {
    current: Current,
    task: BuildTask,
}

/// The build task; aborted if the service is dropped mid-kit, as the kit's future was
/// before it had a task of its own.
struct BuildTask(tokio::task::JoinHandle<(CellAgent, KitOutcome)>);

impl Drop for BuildTask {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// Every event to the sink the agent had and to the service, which follows the actions.
struct Tap(Arc<dyn EventSink>, mpsc::UnboundedSender<BuildKitEvent>);

impl EventSink for Tap {
    fn emit(&self, event: BuildKitEvent) {
        // A closed receiver means the service is gone; the inner sink still gets the event.
        let _ = self.1.send(event.clone());
        self.0.emit(event);
    }
}

impl CellService {
    /// Serve kits on `session` as `link`'s cell; `goals` maps each kit design the cell can
    /// build to its goal workstation. The agent's events keep going to its sink too.
    pub async fn start(
        mut agent: CellAgent,
        link: FleetLink,
        session: Session,
        keys: &FleetKeys,
        goals: BTreeMap<String, Workstation>,
        config: ServiceConfig,
    ) -> Result<CellService, ServiceError> {
        let cell = link.cell().to_string();
        let (tx, progress) = mpsc::unbounded_channel();
        agent.set_event_sink(Arc::new(Tap(agent.event_sink(), tx)));
        let kits_key = keys.cell_kits(&cell)?;
        let kits = session
            .declare_publisher(kits_key.clone())
            .await
            .map_err(|e| WireError::zenoh(format!("publisher on {kits_key}"), e))?;
        let orders_key = keys.cell_orders(&cell)?;
        let orders = session
            .declare_subscriber(orders_key.clone())
            .await
            .map_err(|e| WireError::zenoh(format!("subscriber on {orders_key}"), e))?;
        let alive_key = keys.alive_orchestrator();
        let orchestrator = session
            .liveliness()
            .declare_subscriber(alive_key.clone())
            .history(true)
            .await
            .map_err(|e| WireError::zenoh(format!("liveliness subscriber on {alive_key}"), e))?;
        let stock = workstation_stock(agent.initial_workstation());
        let mut service = CellService {
            init: agent.initial_workstation().clone(),
            skills: agent.skill_handle(),
            world: agent.world_model().clone(),
            supply_key: keys.cell_supply(&cell)?,
            status: CellStatus {
                state: CellState::Idle as i32,
                ..CellStatus::default()
            },
            agent: Some(agent),
            link,
            session,
            keys: keys.clone(),
            goals,
            goal_updates: None,
            config,
            kits,
            orders,
            orchestrator,
            progress,
            inbox: Inbox::default(),
            stock,
            summary: ServiceSummary::default(),
            uncleared: false,
            supplied: false,
        };
        service.stock_at_start().await;
        service.publish_status().await;
        Ok(service)
    }

    /// Take every goal set `updates` gives from now on (design → goal workstation), replacing
    /// the goals the cell started with, between kits; the status reports the new designs.
    pub fn follow_goals(&mut self, updates: watch::Receiver<BTreeMap<String, Workstation>>) {
        self.goal_updates = Some(updates);
    }

    /// Wait for the next goal set; never, when the cell follows none.
    async fn next_goals(
        updates: &mut Option<watch::Receiver<BTreeMap<String, Workstation>>>,
    ) -> Option<BTreeMap<String, Workstation>> {
        let Some(rx) = updates else {
            return std::future::pending().await;
        };
        if rx.changed().await.is_err() {
            // The sender is gone: keep the goals held, stop following.
            *updates = None;
            return None;
        }
        Some(rx.borrow_and_update().clone())
    }

    /// The fleet link (for its applied skill set and events).
    pub fn link(&self) -> &FleetLink {
        &self.link
    }

    /// Serve until `stop` turns true (or its sender is dropped) or the arm faults; the kit in
    /// progress is finished first. Then leave the fleet.
    ///
    /// One loop reads every stream (assignments, the orchestrator's token, goal updates, the
    /// kit's events, the status tick, `stop`, the build task's end) as one [`Input`]; a kit is
    /// built by a task of its own, which holds the agent until it hands it back.
    pub async fn run(mut self, mut stop: watch::Receiver<bool>) -> ServiceSummary {
        let mut tick = tokio::time::interval(self.config.status_period);
        let mut open = Open {
            orders: true,
            orchestrator: true,
            stop: !*stop.borrow(),
        };
        let mut building: Option<Building> = None;
        // Goals that arrive while a kit runs wait for it to end.
        let mut next_goals = None;
        loop {
            if building.is_none() {
                if let Some(goals) = next_goals.take() {
                    self.take_goals(goals).await;
                }
                if !open.stop || !open.orders || self.summary.fault.is_some() {
                    break;
                }
                if let Some(next) = self.inbox.pending.pop_front() {
                    building = self.begin(next).await;
                    continue;
                }
            }
            let input = tokio::select! {
                ended = async {
                    match building.as_mut() {
                        Some(b) => (&mut b.task.0).await,
                        None => std::future::pending().await,
                    }
                } => Input::Ended(Box::new(ended)),
                sample = self.orders.recv_async(), if open.orders => match sample {
                    Ok(s) => Input::Assignment(s),
                    Err(_) => Input::Closed(Stream::Orders),
                },
                sample = self.orchestrator.recv_async(), if open.orchestrator => match sample {
                    Ok(s) => Input::OrchestratorToken(s),
                    Err(_) => Input::Closed(Stream::Orchestrator),
                },
                goals = Self::next_goals(&mut self.goal_updates) => match goals {
                    Some(g) => Input::Goals(g),
                    None => continue,
                },
                Some(event) = self.progress.recv() => Input::Progress(event),
                _ = tick.tick() => Input::Tick,
                changed = stop.changed(), if open.stop => {
                    if changed.is_err() || *stop.borrow() {
                        Input::Closed(Stream::Stop)
                    } else {
                        continue;
                    }
                }
            };
            match input {
                Input::Ended(ended) => {
                    if let Some(b) = building.take() {
                        self.ended_task(b.current, *ended).await;
                    }
                }
                Input::Assignment(sample) => {
                    self.take_assignment(&sample, building.as_ref().map(|b| &b.current))
                        .await
                }
                Input::OrchestratorToken(sample) => self.orchestrator_seen(&sample).await,
                Input::Goals(goals) if building.is_some() => next_goals = Some(goals),
                Input::Goals(goals) => self.take_goals(goals).await,
                Input::Progress(event) => {
                    if let Some(b) = building.as_mut() {
                        let before = b.current.action.clone();
                        follow(&mut b.current, &mut self.status, &event);
                        if b.current.action != before {
                            self.put_kit(&self.kit_state(&b.current, KitPhase::Building))
                                .await;
                        }
                    }
                }
                Input::Tick => self.publish_status().await,
                Input::Closed(stream) => match stream {
                    Stream::Orders => open.orders = false,
                    Stream::Orchestrator => open.orchestrator = false,
                    Stream::Stop => open.stop = false,
                },
            }
        }
        let summary = self.summary.clone();
        if let Err(e) = self.link.close().await {
            tracing::warn!("leaving the fleet: {e}");
        }
        summary
    }

    /// A new goal set: the status reports its designs.
    async fn take_goals(&mut self, goals: BTreeMap<String, Workstation>) {
        tracing::info!(designs = ?goals.keys().collect::<Vec<_>>(), "goals updated");
        self.goals = goals;
        self.publish_status().await;
    }

    /// Take one assignment sample: queue it, drop it, or report a kit again (the one being
    /// built, whose re-put means the orchestrator has not heard yet, or a finished one).
    async fn take_assignment(
        &mut self,
        sample: &zenoh::sample::Sample,
        building: Option<&Current>,
    ) {
        let Some(a) = decode_assignment(sample, self.link.cell()) else {
            return;
        };
        let kit = building.map(|c| (c.assignment.order_id.as_str(), c.assignment.kit_index));
        match self.inbox.hear(a, kit) {
            Heard::Building => {
                if let Some(current) = building {
                    self.put_kit(&self.kit_state(current, KitPhase::Building))
                        .await;
                }
            }
            Heard::Finished(done) => self.put_kit(&done).await,
            Heard::Queued | Heard::Dropped => {}
        }
    }

    /// The orchestrator's token appeared: put the recent final states again.
    async fn orchestrator_seen(&mut self, sample: &zenoh::sample::Sample) {
        if sample.kind() != SampleKind::Put {
            return;
        }
        for k in self.inbox.recent.clone() {
            self.put_kit(&k).await;
        }
        self.publish_status().await;
    }

    /// Start one assigned kit: report it building, pull its plan, and hand the agent to a
    /// task that builds it. `None` when it ended at once (the cell has no goal for it).
    async fn begin(&mut self, assignment: KitAssignment) -> Option<Building> {
        let mut current = Current {
            assignment,
            action: String::new(),
            started_ms: sql_store::now_ms(),
            plan_source: PlanSource::Unspecified,
        };
        let design = current.assignment.kit_design.clone();
        let Some(goal) = self.goals.get(&design).cloned() else {
            let known: Vec<&str> = self.goals.keys().map(String::as_str).collect();
            let reason = format!(
                "cell {} has no goal workstation for kit design {design} (it has: {})",
                self.link.cell(),
                known.join(", ")
            );
            self.finish(&current, KitPhase::Failed, reason, |_| {})
                .await;
            return None;
        };
        // A cell whose last kit was never shipped out (its material flow did not answer, a
        // partition, say) still holds that kit's tray and parts: a new kit would fail on
        // them. It tries again; if the cell stays uncleared, the kit goes elsewhere.
        if self.uncleared {
            self.restock().await;
            if self.uncleared {
                let reason = format!(
                    "cell {} is not clear: the last kit was not shipped out (its material flow \
                     on {} does not answer)",
                    self.link.cell(),
                    self.supply_key
                );
                self.finish(&current, KitPhase::Blocked, reason, |_| {})
                    .await;
                return None;
            }
        }
        if let Err(e) = self
            .world
            .mark_unfinished(&current.assignment.assignment_id)
            .await
        {
            tracing::warn!("recording the kit begun: {e}");
        }
        self.put_kit(&self.kit_state(&current, KitPhase::Building))
            .await;
        self.status_building(&current).await;
        let (plan, source) = self.pull_plan(&design).await;
        current.plan_source = source;
        self.summary.plans_pulled += u64::from(plan.is_some());
        let job = KitJob {
            order_id: current.assignment.order_id.clone(),
            kit_index: current.assignment.kit_index,
            goal,
            plan,
        };
        let mut agent = self
            .agent
            .take()
            .expect("the agent is home between kits: run starts a kit only with no build task");
        // A kit once started is finished (no action is interrupted); the task ends with it.
        let task = tokio::spawn(async move {
            let outcome = agent.build_kit(&job).await;
            (agent, outcome)
        });
        Some(Building {
            current,
            task: BuildTask(task),
        })
    }

    /// The build task ended: take the agent back and report the kit.
    async fn ended_task(
        &mut self,
        mut current: Current,
        ended: Result<(CellAgent, KitOutcome), tokio::task::JoinError>,
    ) {
        let (agent, outcome) = match ended {
            Ok(done) => done,
            Err(e) => {
                // The agent went with the task: this cell can build nothing more.
                let why = format!("BuildKit stopped: {e}");
                tracing::error!("{why}");
                self.faulted(why).await;
                return;
            }
        };
        self.agent = Some(agent);
        while let Ok(event) = self.progress.try_recv() {
            follow(&mut current, &mut self.status, &event);
        }
        self.ended(&current, outcome).await;
    }

    /// Report how a kit ended and get the cell ready for the next.
    async fn ended(&mut self, current: &Current, outcome: KitOutcome) {
        match outcome {
            Ok(built) => {
                let actions = built.steps().len() as u32;
                let recoveries = built.recoveries();
                self.summary.kits_built += 1;
                self.summary.actions_verified += u64::from(actions);
                self.summary.recoveries += u64::from(recoveries);
                self.status.kits_built += 1;
                self.finish(current, KitPhase::Built, String::new(), |k| {
                    k.verified = true;
                    k.actions_verified = actions;
                    k.recoveries = recoveries;
                })
                .await;
                self.restock().await;
            }
            Err(KitFailure::Blocked {
                missing,
                reason,
                scrapped,
            }) => {
                self.summary.kits_not_built += 1;
                self.finish(current, KitPhase::Blocked, reason, |k| {
                    k.missing = missing
                        .iter()
                        .map(|(s, n)| (s.clone(), *n as u32))
                        .collect();
                })
                .await;
                // A kit given up half way leaves its tray and parts in the cell: they go out
                // (scrapped) and the cell is restocked, or its next kit finds no free table.
                if scrapped {
                    self.restock().await;
                } else {
                    // Given up before it touched the cell.
                    self.cleared().await;
                    if let Some(stock) = self.supply(false).await {
                        self.stock = stock;
                    }
                }
            }
            Err(KitFailure::Failed {
                stage,
                predicate,
                reason,
            }) => {
                self.summary.kits_not_built += 1;
                let why = format!("{stage}: {predicate}: {reason}");
                self.finish(current, KitPhase::Failed, why, |_| {}).await;
                self.restock().await;
            }
            Err(KitFailure::Faulted { state_description }) => {
                self.faulted(state_description).await;
                return;
            }
        }
        self.status.state = CellState::Idle as i32;
        self.status.order_id.clear();
        self.status.kit_design.clear();
        self.status.current_action.clear();
        self.publish_status().await;
    }

    /// Stop taking kits: report the cell faulted, with why.
    async fn faulted(&mut self, why: String) {
        self.summary.fault = Some(why.clone());
        self.status.state = CellState::Faulted as i32;
        self.status.last_verification = Some(msg::VerificationSummary {
            passed: false,
            reason: why,
            ..Default::default()
        });
        self.publish_status().await;
    }

    /// Put a kit's final state and keep it for a new orchestrator.
    async fn finish(
        &mut self,
        current: &Current,
        phase: KitPhase,
        reason: String,
        fill: impl FnOnce(&mut msg::KitState),
    ) {
        let mut state = self.kit_state(current, phase);
        state.current_action.clear();
        state.reason = reason;
        state.slots = self
            .agent
            .as_ref()
            .and_then(CellAgent::last_report)
            .map(KitReport::to_wire)
            .unwrap_or_default();
        fill(&mut state);
        self.put_kit(&state).await;
        self.inbox.recent.push_back(state);
        while self.inbox.recent.len() > self.config.recent_kits {
            self.inbox.recent.pop_front();
        }
    }

    /// The plan kb-store has for `design` from this cell's workstation under the cell's skill
    /// set, or `None` (the agent plans itself) when kb-store is down, has no goal for the
    /// design, or answers for another skill set.
    async fn pull_plan(&self, design: &str) -> (Option<Vec<PlanStep>>, PlanSource) {
        let Some(xml) = self.config.workstation_xml.as_deref() else {
            return (None, PlanSource::Cell);
        };
        // The set the plan is asked for, and whose spelling of action names it gets.
        let skills = skills_of(&self.skills);
        let hash = skills.hash();
        let client = PlanClient::new(self.session.clone(), self.keys.clone())
            .with_timeout(self.config.plan_timeout);
        match client
            .plan_for_workstation(self.link.cell(), design, xml, &hash)
            .await
        {
            Ok(reply) if reply.skill_set_hash == hash => {
                tracing::info!(
                    design,
                    from_library = reply.from_library,
                    steps = reply.steps.len(),
                    "plan pulled from kb-store"
                );
                let source = if reply.from_library {
                    PlanSource::KbLibrary
                } else {
                    PlanSource::KbPlanned
                };
                let steps = reply
                    .steps
                    .into_iter()
                    .map(|s| PlanStep {
                        action: crate::plan::canonical_action(&skills, &s.action),
                        args: s.args,
                    })
                    .collect();
                (Some(steps), source)
            }
            Ok(reply) => {
                tracing::info!(
                    design,
                    theirs = %reply.skill_set_hash,
                    ours = %hash,
                    "kb-store planned under another skill set; planning here"
                );
                (None, PlanSource::Cell)
            }
            Err(e) => {
                tracing::info!(design, "no plan from kb-store ({e}); planning here");
                (None, PlanSource::Cell)
            }
        }
    }

    /// Ship the finished kit and restock; the reply's stock is the cell's from now on.
    async fn restock(&mut self) {
        match self.supply(true).await {
            Some(stock) => {
                self.stock = stock;
                self.uncleared = false;
                self.cleared().await;
            }
            None => self.uncleared = self.supplied,
        }
    }

    /// The cell's stock at start. A kit the last run began and never cleared away (the agent
    /// was killed mid-kit while its controller kept the half-built kit) is scrapped and the
    /// cell restocked first: the agent starts from its workstation file, so the cell must too,
    /// or every kit it is given fails on the tray left on the table.
    async fn stock_at_start(&mut self) {
        let left = self.world.unfinished().await.unwrap_or_else(|e| {
            tracing::warn!("reading the kit the last run left: {e}");
            None
        });
        match left {
            Some(assignment) => {
                tracing::warn!(%assignment, "the last run left a kit unfinished: clearing the cell");
                // Shipping "the finished kit" takes whatever is on the work table away and
                // restocks, as after a scrapped kit.
                self.restock().await;
            }
            None => {
                if let Some(stock) = self.supply(false).await {
                    self.stock = stock;
                }
            }
        }
    }

    /// Note that the cell holds no kit of ours any more.
    async fn cleared(&self) {
        if let Err(e) = self.world.clear_unfinished().await {
            tracing::warn!("clearing the unfinished kit: {e}");
        }
    }

    /// Ask the material flow; `None` (logged) when it does not answer.
    async fn supply(&mut self, ship: bool) -> Option<BTreeMap<String, u32>> {
        let request = msg::SupplyRequest {
            ship_finished_kit: ship,
        };
        let replies = match self
            .session
            .get(&self.supply_key)
            .payload(msg::encode(&request))
            .timeout(self.config.supply_timeout)
            .await
        {
            Ok(r) => r,
            Err(e) => {
                tracing::warn!("asking {}: {e}", self.supply_key);
                return None;
            }
        };
        let Ok(reply) = replies.recv_async().await else {
            tracing::warn!(
                "no material flow answers on {}; {}",
                self.supply_key,
                crate::vision::no_sim_hint(&self.supply_key)
            );
            return None;
        };
        let bytes = match reply.result() {
            Ok(s) => s.payload().to_bytes().into_owned(),
            Err(e) => {
                tracing::warn!("{} replied an error: {e:?}", self.supply_key);
                return None;
            }
        };
        match msg::decode::<msg::SupplyReply>(&bytes) {
            Ok(r) if r.error.is_empty() => {
                self.supplied = true;
                Some(r.stock.into_iter().collect())
            }
            Ok(r) => {
                tracing::warn!("{}: {}", self.supply_key, r.error);
                None
            }
            Err(e) => {
                tracing::warn!("{} answered something else: {e}", self.supply_key);
                None
            }
        }
    }

    fn kit_state(&self, current: &Current, phase: KitPhase) -> msg::KitState {
        kit_state(self.link.cell(), current, phase)
    }

    async fn put_kit(&self, state: &msg::KitState) {
        if let Err(e) = self.kits.put(msg::encode(state)).await {
            tracing::warn!(
                "putting the state of kit {}#{}: {e}",
                state.order_id,
                state.kit_index
            );
        }
    }

    async fn status_building(&mut self, current: &Current) {
        let a = &current.assignment;
        self.status.state = CellState::Building as i32;
        self.status.order_id = a.order_id.clone();
        self.status.kit_index = a.kit_index;
        self.status.kit_design = a.kit_design.clone();
        self.status.current_action.clear();
        self.publish_status().await;
    }

    /// Put the status with the stock (less the kit in progress) and capabilities.
    async fn publish_status(&mut self) {
        let caps = capabilities(&self.init, &skills_of(&self.skills), self.config.speed);
        put_status(&self.link, &self.status, &self.stock, &self.goals, caps).await;
    }
}

/// Put `status` with the stock (less the kit in progress) and `caps`.
async fn put_status(
    link: &FleetLink,
    status: &CellStatus,
    stock: &BTreeMap<String, u32>,
    goals: &BTreeMap<String, Workstation>,
    caps: msg::Capabilities,
) {
    let mut status = status.clone();
    status.stock = stock_now(stock, goals, &status).into_iter().collect();
    status.capabilities = Some(msg::Capabilities {
        designs: goals.keys().cloned().collect(),
        ..caps
    });
    if let Err(e) = link.publish_status(status).await {
        tracing::warn!("publishing the cell's status: {e}");
    }
}

/// The stock, less what the kit being built takes: the orchestrator counts a started kit's
/// parts as used.
fn stock_now(
    stock: &BTreeMap<String, u32>,
    goals: &BTreeMap<String, Workstation>,
    status: &CellStatus,
) -> BTreeMap<String, u32> {
    let mut stock = stock.clone();
    if status.state == CellState::Building as i32
        && let Some(design) = goals
            .get(&status.kit_design)
            .and_then(|g| g.kit_designs.get(&status.kit_design))
    {
        let parts = design.parts.iter().map(|p| &p.sku);
        for sku in std::iter::once(&design.kit_tray_sku).chain(parts) {
            if let Some(n) = stock.get_mut(sku) {
                *n = n.saturating_sub(1);
            }
        }
    }
    stock
}

/// A kit's state as `cell` reports it.
fn kit_state(cell: &str, current: &Current, phase: KitPhase) -> msg::KitState {
    let a = &current.assignment;
    msg::KitState {
        order_id: a.order_id.clone(),
        kit_index: a.kit_index,
        cell: cell.to_string(),
        assignment_id: a.assignment_id.clone(),
        epoch: a.epoch,
        phase: phase as i32,
        current_action: current.action.clone(),
        kit_design: a.kit_design.clone(),
        updated_at_ms: sql_store::now_ms().max(current.started_ms),
        plan_source: current.plan_source as i32,
        ..msg::KitState::default()
    }
}

/// Follow an event: the action in progress and the last verification.
fn follow(current: &mut Current, status: &mut CellStatus, event: &BuildKitEvent) {
    let phase = EventPhase::try_from(event.phase).unwrap_or(EventPhase::Unspecified);
    match phase {
        EventPhase::Precondition | EventPhase::Execute => {
            current.action = event.action.clone();
            status.current_action = event.action.clone();
        }
        EventPhase::Done | EventPhase::Failed => {
            status.last_verification = Some(msg::VerificationSummary {
                step_index: event.step_index,
                action: event.action.clone(),
                passed: phase == EventPhase::Done,
                reason: event.failure_reason.clone(),
            });
        }
        _ => {}
    }
}

/// A `KitAssignment` for `cell` from a sample; a malformed one, or one addressed to another
/// cell (a put on this cell's key by anyone but the orchestrator, or a mistake), is logged
/// and dropped.
fn decode_assignment(sample: &zenoh::sample::Sample, cell: &str) -> Option<KitAssignment> {
    match msg::decode::<KitAssignment>(&sample.payload().to_bytes()) {
        Ok(a) if a.cell == cell => Some(a),
        Ok(a) => {
            tracing::warn!(
                "ignoring an assignment addressed to {:?} on {}: this is {cell}",
                a.cell,
                sample.key_expr()
            );
            None
        }
        Err(e) => {
            tracing::warn!(
                "ignoring a malformed assignment on {}: {e}",
                sample.key_expr()
            );
            None
        }
    }
}

/// What an assignment heard comes to.
#[expect(
    clippy::large_enum_variant,
    reason = "a return value matched at once, never stored"
)]
enum Heard {
    /// Queued to be built.
    Queued,
    /// A repeat, an old epoch or a kit taken back: nothing to do.
    Dropped,
    /// The kit being built, put again: the orchestrator has not heard of it yet.
    Building,
    /// A kit this cell finished: its final state, to report again.
    Finished(msg::KitState),
}

/// The kits heard of: those waiting, the highest epoch of each, and recent final states.
#[derive(Default)]
struct Inbox {
    pending: VecDeque<KitAssignment>,
    /// (order, kit) → the highest epoch heard, so re-puts and old epochs are dropped.
    seen: BTreeMap<(String, u32), u64>,
    recent: VecDeque<msg::KitState>,
}

impl Inbox {
    /// Take an assignment, deduplicated by (order, kit, epoch), while `building` is built. A
    /// kit taken back before it starts is dropped; one taken back while it is built is
    /// finished anyway (the orchestrator reconciles it). A built kit is never built again; a
    /// blocked or failed one is tried again under a new epoch (the cell's stock changed, say).
    fn hear(&mut self, a: KitAssignment, building: Option<(&str, u32)>) -> Heard {
        let same = |order: &str, index: u32| (order, index) == (a.order_id.as_str(), a.kit_index);
        if building.is_some_and(|(o, i)| same(o, i)) {
            return if a.revoked {
                Heard::Dropped
            } else {
                Heard::Building
            };
        }
        if a.revoked {
            self.pending.retain(|p| !same(&p.order_id, p.kit_index));
            return Heard::Dropped;
        }
        if let Some(done) = self.recent.iter().find(|k| same(&k.order_id, k.kit_index)) {
            if done.phase == KitPhase::Built as i32 || done.epoch >= a.epoch {
                return Heard::Finished(done.clone());
            }
            self.recent.retain(|k| !same(&k.order_id, k.kit_index));
        }
        let key = (a.order_id.clone(), a.kit_index);
        if self.seen.get(&key).is_some_and(|&e| e >= a.epoch) {
            return Heard::Dropped;
        }
        self.seen.insert(key, a.epoch);
        self.pending.retain(|p| !same(&p.order_id, p.kit_index));
        self.pending.push_back(a);
        Heard::Queued
    }
}

/// SKU → parts and bare kit trays a workstation file lays out (the stock of a cell without a
/// material flow).
pub fn workstation_stock(ws: &Workstation) -> BTreeMap<String, u32> {
    let mut stock = BTreeMap::new();
    for o in ws.objects.values() {
        if let (Some(sku), ObjectClass::Part | ObjectClass::KitTray) = (&o.sku, &o.class) {
            *stock.entry(sku.clone()).or_insert(0) += 1;
        }
    }
    stock
}

/// What the cell can do: its end effectors with the SKUs each handles, the actions of its
/// skill set, its speed.
pub fn capabilities(ws: &Workstation, skills: &SkillSet, speed: f64) -> msg::Capabilities {
    let effectors: Vec<msg::EndEffectorCapability> = ws
        .objects
        .values()
        .filter(|o| matches!(o.class, ObjectClass::EndEffector(_)))
        .map(|e| msg::EndEffectorCapability {
            name: e.name.clone(),
            skus: ws
                .skus
                .values()
                .filter(|s| s.end_effectors.contains(&e.name))
                .map(|s| s.name.clone())
                .collect(),
        })
        .collect();
    let actions: BTreeSet<String> = skills
        .robot_actions()
        .map(|a| a.action.name.clone())
        .chain(skills.vision_actions().map(|a| a.action.name.clone()))
        .collect();
    msg::Capabilities {
        end_effectors: effectors.iter().map(|e| e.name.clone()).collect(),
        skills: actions.into_iter().collect(),
        effectors,
        speed,
        tool_change_secs: 0.0,
        // The goals are the service's, filled in where the status is put.
        designs: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assignment(order: &str, kit: u32, epoch: u64) -> KitAssignment {
        KitAssignment {
            order_id: order.into(),
            kit_index: kit,
            epoch,
            ..KitAssignment::default()
        }
    }

    fn finished(order: &str, kit: u32, epoch: u64, phase: KitPhase) -> msg::KitState {
        msg::KitState {
            order_id: order.into(),
            kit_index: kit,
            epoch,
            phase: phase as i32,
            ..msg::KitState::default()
        }
    }

    #[test]
    fn re_puts_and_old_epochs_are_dropped_and_revocations_unqueue() {
        let mut inbox = Inbox::default();
        assert!(matches!(
            inbox.hear(assignment("1", 0, 1), None),
            Heard::Queued
        ));
        assert!(matches!(
            inbox.hear(assignment("1", 0, 1), None),
            Heard::Dropped
        ));
        assert!(matches!(
            inbox.hear(assignment("1", 0, 0), None),
            Heard::Dropped
        ));
        assert_eq!(inbox.pending.len(), 1);
        let mut revoked = assignment("1", 0, 1);
        revoked.revoked = true;
        assert!(matches!(inbox.hear(revoked, None), Heard::Dropped));
        assert!(inbox.pending.is_empty());
    }

    #[test]
    fn the_kit_being_built_is_reported_not_queued() {
        let mut inbox = Inbox::default();
        let heard = inbox.hear(assignment("1", 0, 1), Some(("1", 0)));
        assert!(matches!(heard, Heard::Building));
        assert!(inbox.pending.is_empty());
        assert!(matches!(
            inbox.hear(assignment("2", 0, 1), Some(("1", 0))),
            Heard::Queued
        ));
    }

    #[test]
    fn a_built_kit_is_reported_again_and_a_blocked_one_retried_under_a_new_epoch() {
        let mut inbox = Inbox::default();
        inbox.recent.push_back(finished("1", 0, 1, KitPhase::Built));
        inbox
            .recent
            .push_back(finished("1", 1, 1, KitPhase::Blocked));
        assert!(matches!(
            inbox.hear(assignment("1", 0, 2), None),
            Heard::Finished(_)
        ));
        assert!(matches!(
            inbox.hear(assignment("1", 1, 1), None),
            Heard::Finished(_)
        ));
        assert!(matches!(
            inbox.hear(assignment("1", 1, 2), None),
            Heard::Queued
        ));
        assert_eq!(
            inbox.recent.len(),
            1,
            "the blocked report is forgotten once retried"
        );
    }
}
