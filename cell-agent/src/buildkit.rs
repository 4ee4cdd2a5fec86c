//! BuildKit (Figure 6): for each action of the plan, check every precondition, execute, check
//! every effect; report each step as a structured event; recover from failures by re-sensing
//! and replanning, within a bounded number of attempts.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use nalgebra::Isometry3;
use ontology::pddl::ast::{Atom, Problem};
use ontology::skill::basis::FunctionalPredicate;
use ontology::skill::{ActionSignature, Definition, Operand, SkillSet, Statement};
use ontology::workstation::{ObjectClass, Workstation};
use wire::msg::{
    self, ActionTimings, BuildKitEvent, CrclCommandRecord, EventPhase, PredicateResult,
    RecoveryInfo, VisionQuery, locate::Target, vision_query::Query,
};

use crate::evaluate::PredicateEvaluation;
use crate::events::EventSink;
use crate::execute::{self, Binding, CellIo, ExecError};
use crate::plan::{self, PlanError, PlanStep};
use crate::robot::Robot;
use crate::state::{ConstantValue, Ground, Observation, Sighting, WorldState};
use crate::vision::{VisionSource, checked, isometry_of};
use crate::world_model::WorldModel;

/// How BuildKit verifies and recovers. The band RCC-8 relations are decided within is not
/// here: it is the skill set's sensing tolerance (`SkillSet::sensing_tolerance`), so that a
/// pushed constants document changes it.
#[derive(Debug, Clone)]
pub struct BuildKitConfig {
    /// How many times one kit may recover (re-sense and replan) before it is reported failed.
    pub max_recoveries: u32,
    /// Where a held part that fails an observable is put down; `None` leaves it held.
    pub reject_pose: Option<Isometry3<f64>>,
    /// How long the planner may search.
    pub planner_timeout: Duration,
    /// How close a built part must lie to its slot, metres.
    pub slot_tolerance: f64,
}

impl Default for BuildKitConfig {
    fn default() -> Self {
        BuildKitConfig {
            max_recoveries: 3,
            reject_pose: None,
            planner_timeout: Duration::from_secs(60),
            slot_tolerance: 0.01,
        }
    }
}

/// One kit to build.
#[derive(Debug, Clone)]
pub struct KitJob {
    /// The order it belongs to (for events).
    pub order_id: String,
    /// Which kit of the order.
    pub kit_index: u32,
    /// The goal workstation: the kit built.
    pub goal: Workstation,
    /// The precomputed plan, if one came with the job (Figure 6, line 1); else it is planned.
    pub plan: Option<Vec<PlanStep>>,
}

/// How a kit ended.
#[derive(Debug, Clone, PartialEq)]
pub enum KitOutcome {
    /// Every action verified; the kit checked against its design.
    Built {
        /// The actions executed, recoveries included.
        steps: Vec<PlanStep>,
        /// The check against the KitDesign.
        report: KitReport,
        /// How many recoveries it took.
        recoveries: u32,
    },
    /// The kit cannot be built with what the cell has.
    Blocked {
        /// SKUs short, with how many more parts each needs.
        missing: BTreeMap<String, usize>,
        /// Why.
        reason: String,
    },
    /// The arm failed; the CRCL StateDescription says how.
    Faulted {
        /// The controller's StateDescription.
        state_description: String,
    },
    /// A predicate failed and recovery ran out.
    Failed {
        /// The action.
        action: String,
        /// The predicate that failed, with its arguments.
        predicate: String,
        /// Why.
        reason: String,
    },
}

/// A finished kit checked against its KitDesign.
#[derive(Debug, Clone, PartialEq)]
pub struct KitReport {
    /// The kit tray checked.
    pub tray: String,
    /// The design.
    pub design: String,
    /// Each slot: its name, SKU, the part found there and how far off it lies.
    pub slots: Vec<SlotCheck>,
}

/// One slot of a kit checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SlotCheck {
    /// The design's PartRefAndPose.
    pub slot: String,
    /// The SKU it wants.
    pub sku: String,
    /// The part found there, if any.
    pub part: Option<String>,
    /// Its distance from the slot pose, metres.
    pub offset: f64,
}

impl KitReport {
    /// Whether every slot holds a part of the right SKU; a report with no slots (no kit tray
    /// was found) is not a complete kit.
    pub fn complete(&self) -> bool {
        let parts: BTreeSet<&String> = self.slots.iter().filter_map(|s| s.part.as_ref()).collect();
        !self.tray.is_empty()
            && !self.design.is_empty()
            && !self.slots.is_empty()
            && parts.len() == self.slots.len()
    }

    /// Why the kit is not complete, slot by slot; empty when it is.
    pub fn shortfall(&self) -> String {
        if self.tray.is_empty() {
            return "no kit tray of the goal was seen".into();
        }
        if self.design.is_empty() || self.slots.is_empty() {
            return format!("kit tray {} has no kit design with slots", self.tray);
        }
        let mut why = Vec::new();
        let mut seen = BTreeSet::new();
        for s in &self.slots {
            match &s.part {
                None if s.offset.is_finite() => why.push(format!(
                    "slot {} ({}) is empty: the nearest part of its SKU is {:.4} m away",
                    s.slot, s.sku, s.offset
                )),
                None => why.push(format!(
                    "slot {} ({}) is empty: no part of its SKU is seen",
                    s.slot, s.sku
                )),
                Some(p) if !seen.insert(p) => why.push(format!(
                    "slot {} counts {p}, which fills another slot",
                    s.slot
                )),
                Some(_) => {}
            }
        }
        why.join("; ")
    }
}

/// Why one step did not verify.
enum StepFailure {
    /// A precondition or effect did not hold (or execution could not bind or find).
    Predicate {
        predicate: String,
        reason: String,
        held: Option<String>,
        /// A precondition defined as Bound that failed: the SystemConstant it reads was
        /// bound again since (for another object) or consumed, which a re-run of the vision
        /// action that bound it may repair.
        unbound: Option<Unbound>,
    },
    /// The controller reported an error.
    Fault(String),
}

impl StepFailure {
    /// What failed, in a line.
    fn cause(&self) -> String {
        match self {
            StepFailure::Predicate {
                predicate, reason, ..
            } => format!("{predicate}: {reason}"),
            StepFailure::Fault(why) => why.clone(),
        }
    }
}

/// A late-binding rebind: the step whose Bound precondition failed, and its binder.
struct Rebind<'a> {
    /// The kit.
    job: &'a KitJob,
    /// The failed step's index in the kit.
    index: u32,
    /// The failed step.
    step: &'a PlanStep,
    /// The precondition that failed.
    predicate: &'a str,
    /// The vision action to run again.
    again: &'a PlanStep,
}

/// A Bound precondition that failed, and its failure event, held back: a rebind is late
/// binding at work, not a failure, so the event is emitted only if no rebind repairs it.
struct Unbound {
    /// The ground predicate.
    fact: Ground,
    /// The FAILED event for it, not yet emitted.
    event: Box<BuildKitEvent>,
}

/// The skill set a running agent uses, swapped between actions (never during one).
pub type SkillHandle = Arc<RwLock<Arc<SkillSet>>>;

/// The cell agent: a robot, a vision system, a world model and a skill set.
pub struct CellAgent {
    /// The cell's name (events carry it).
    pub cell: String,
    skills: SkillHandle,
    robot: Robot,
    vision: Box<dyn VisionSource>,
    model: WorldModel,
    sink: Arc<dyn EventSink>,
    config: BuildKitConfig,
    state: Option<WorldState>,
    init: Workstation,
}

/// Milliseconds since the Unix epoch.
fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

/// The cell an agent runs: its robot, its vision, and the execution world model the caller
/// loaded from the workstation `init`.
pub struct Workcell {
    /// The robot, over CRCL.
    pub robot: Robot,
    /// Where vision primitives are answered.
    pub vision: Box<dyn VisionSource>,
    /// The execution world model, holding `init`.
    pub model: WorldModel,
    /// The workstation the world model was loaded from.
    pub init: Workstation,
}

impl CellAgent {
    /// An agent named `cell` running `workcell` with `skills`; events go to `sink`.
    pub fn new(
        cell: impl Into<String>,
        skills: Arc<SkillSet>,
        workcell: Workcell,
        sink: Arc<dyn EventSink>,
        config: BuildKitConfig,
    ) -> CellAgent {
        let Workcell {
            robot,
            vision,
            model,
            init,
        } = workcell;
        CellAgent {
            cell: cell.into(),
            skills: Arc::new(RwLock::new(skills)),
            robot,
            vision,
            model,
            sink,
            config,
            state: None,
            init,
        }
    }

    /// The handle through which a new skill set reaches the running agent.
    pub fn skill_handle(&self) -> SkillHandle {
        Arc::clone(&self.skills)
    }

    /// The skill set for the next action.
    pub fn skills(&self) -> Arc<SkillSet> {
        self.skills
            .read()
            .map(|s| Arc::clone(&s))
            .unwrap_or_else(|e| Arc::clone(&e.into_inner()))
    }

    /// Replace the skill set; the next action uses it.
    pub fn set_skills(&self, skills: Arc<SkillSet>) {
        match self.skills.write() {
            Ok(mut s) => *s = skills,
            Err(e) => *e.into_inner() = skills,
        }
    }

    /// Send every later event to `sink` instead (a service wraps the sink it was built with).
    pub fn set_event_sink(&mut self, sink: Arc<dyn EventSink>) {
        self.sink = sink;
    }

    /// The sink events go to now.
    pub fn event_sink(&self) -> Arc<dyn EventSink> {
        Arc::clone(&self.sink)
    }

    /// The workstation each kit starts from.
    pub fn initial_workstation(&self) -> &Workstation {
        &self.init
    }

    /// The execution state after the last kit, if any.
    pub fn state(&self) -> Option<&WorldState> {
        self.state.as_ref()
    }

    /// The world model.
    pub fn world_model(&self) -> &WorldModel {
        &self.model
    }

    /// Build one kit (Figure 6).
    pub async fn build_kit(&mut self, job: &KitJob) -> KitOutcome {
        let skills = self.skills();
        let mut problem = match plan::problem(&skills, &self.init, &job.goal) {
            Ok(p) => p,
            Err(e) => return self.failed_outright("plan", e),
        };
        let bookkeeping = |p: &str| plan::is_bookkeeping(&skills, p);
        let mut state = WorldState::new(self.init.clone(), Some(&job.goal), &problem, &bookkeeping);
        reset_constants(&skills, &mut state);
        // Line 1: the precomputed plan, else one from the sensed state, so that predicates
        // no workstation file states (a pushed skill's) have their initial truth.
        let mut steps = match &job.plan {
            Some(p) => p.clone(),
            None => {
                if let Err(e) = self.sense(&mut state).await {
                    return self.failed_outright("sensing", e);
                }
                match self.replan(&skills, &mut state, &mut problem).await {
                    Ok(p) => p,
                    Err(outcome) => {
                        self.state = Some(state);
                        return outcome;
                    }
                }
            }
        };
        // An empty plan says the sensed state already satisfies the goal; that cannot be so
        // while the goal names objects the cell does not start with (the kit to build).
        if steps.is_empty() {
            let absent: Vec<String> = plan::goal_objects(&problem)
                .into_iter()
                .filter(|o| !self.init.objects.contains_key(o))
                .collect();
            if !absent.is_empty() {
                self.state = Some(state);
                return KitOutcome::Failed {
                    action: "plan".into(),
                    predicate: plan::goal_text(&problem),
                    reason: format!(
                        "the plan is empty, as if the goal already held, but it names {} that \
                         the initial workstation does not have",
                        absent.join(", ")
                    ),
                };
            }
        }
        let mut done = Vec::new();
        let mut recoveries = 0u32;
        let mut i = 0usize;
        let mut rebound_at: Option<usize> = None;
        while i < steps.len() {
            let skills = self.skills();
            let step = steps[i].clone();
            let index = done.len() as u32;
            match self.step(&skills, &mut state, job, index, &step).await {
                Ok(()) => {
                    done.push(step);
                    i += 1;
                }
                Err(StepFailure::Fault(why)) => {
                    self.state = Some(state);
                    return KitOutcome::Faulted {
                        state_description: why,
                    };
                }
                Err(StepFailure::Predicate {
                    predicate,
                    reason,
                    held,
                    unbound,
                }) => {
                    // Late binding: the vision action that bound the constant ran earlier in
                    // the kit, and the single buffer it fills was bound again since (the
                    // planner treats found-ness per object, the cell has one FOUND_* buffer
                    // per kind). Binding it again just before the action that needs it is
                    // no failure of the world, so it costs no recovery; once per step.
                    let (fact, held_back) = match unbound {
                        Some(u) => (Some(u.fact), Some(u.event)),
                        None => (None, None),
                    };
                    let mut reason = reason;
                    if let Some(fact) = fact.filter(|_| rebound_at != Some(i))
                        && let Some(again) = binder_of(&skills, &done, &fact)
                    {
                        rebound_at = Some(i);
                        let rebound = Rebind {
                            job,
                            index,
                            step: &step,
                            predicate: &predicate,
                            again: &again,
                        };
                        match self.rebind(&skills, &mut state, rebound, done.len()).await {
                            Ok(()) => {
                                done.push(again);
                                continue;
                            }
                            // The binder's own failure is what went wrong in the world; the
                            // stale buffer is only how it showed.
                            Err(cause) => {
                                reason = format!("{reason}; running {again} again failed: {cause}")
                            }
                        }
                    }
                    // No rebind repaired it: the precondition failed after all.
                    if let Some(ev) = held_back {
                        self.sink.emit(*ev);
                    }
                    if recoveries >= self.config.max_recoveries {
                        self.state = Some(state);
                        return KitOutcome::Failed {
                            action: step.to_string(),
                            predicate,
                            reason,
                        };
                    }
                    recoveries += 1;
                    let r = self
                        .recover(
                            &skills,
                            &mut state,
                            &mut problem,
                            job,
                            index,
                            recoveries,
                            held,
                        )
                        .await;
                    match r {
                        Ok(new) => {
                            steps = new;
                            i = 0;
                            rebound_at = None;
                        }
                        Err(outcome) => {
                            self.state = Some(state);
                            return after_failed_recovery(&step, predicate, reason, outcome);
                        }
                    }
                }
            }
        }
        let report = match self.sense(&mut state).await {
            Ok(()) => kit_report(&state, &job.goal, self.config.slot_tolerance),
            Err(e) => {
                self.state = Some(state);
                return self.failed_outright("final check", e);
            }
        };
        self.state = Some(state);
        // Every action verified is not yet a kit: Built means the kit checks against its
        // design, so a run that verified nothing useful cannot pass.
        if !report.complete() {
            return KitOutcome::Failed {
                action: "kit check".into(),
                predicate: format!(
                    "kit tray {:?} against design {:?}",
                    report.tray, report.design
                ),
                reason: report.shortfall(),
            };
        }
        KitOutcome::Built {
            steps: done,
            report,
            recoveries,
        }
    }

    fn failed_outright(&self, what: &str, e: impl std::fmt::Display) -> KitOutcome {
        KitOutcome::Failed {
            action: what.to_string(),
            predicate: String::new(),
            reason: e.to_string(),
        }
    }

    /// Sense the whole cell: the robot from CRCL, every object from vision.
    async fn sense(&mut self, state: &mut WorldState) -> Result<(), String> {
        let robot = self.robot.report().await.map_err(|e| e.to_string())?;
        let reply = self
            .vision
            .query(VisionQuery {
                query: Some(Query::Locate(msg::Locate {
                    target: None,
                    region: None,
                })),
            })
            .await
            .and_then(checked)
            .map_err(|e| e.to_string())?;
        let at = reply.timestamp_ms as f64 / 1000.0;
        let sightings: BTreeMap<String, Sighting> = reply
            .objects
            .iter()
            .map(|o| {
                let pose = isometry_of(&o.pose.unwrap_or_default());
                (
                    o.name.clone(),
                    Sighting {
                        class: o.class_name.clone(),
                        sku: o.sku.clone(),
                        pose,
                    },
                )
            })
            .collect();
        // Late binding: what moved is written into the world model with its sensing time.
        let root = state.workstation.name.clone();
        for (name, s) in &sightings {
            let moved = state
                .poses
                .get(name)
                .is_none_or(|p| (p.translation.vector - s.pose.translation.vector).norm() > 1e-4);
            if moved {
                self.model
                    .late_bind(name, &root, &s.pose, at)
                    .await
                    .map_err(|e| e.to_string())?;
            }
        }
        state.observe(&Observation {
            sightings,
            robot: Some(robot),
            at,
        });
        Ok(())
    }

    fn event(
        &self,
        job: &KitJob,
        index: u32,
        step: &PlanStep,
        phase: EventPhase,
        skills: &SkillSet,
    ) -> BuildKitEvent {
        BuildKitEvent {
            cell: self.cell.clone(),
            order_id: job.order_id.clone(),
            kit_index: job.kit_index,
            step_index: index,
            action: step.action.clone(),
            args: step.args.clone(),
            phase: phase as i32,
            skill_set_hash: skill_hash(skills),
            at_ms: now_ms(),
            ..BuildKitEvent::default()
        }
    }

    /// Evaluate statements against a freshly sensed state.
    async fn check(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        statements: &[Statement],
        binding: &Binding,
    ) -> Result<Vec<PredicateResult>, String> {
        self.sense(state).await?;
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref())
            .map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        for st in statements {
            out.push(eval.statement(st, binding).await);
        }
        Ok(out)
    }

    /// One action: preconditions, execution, effects.
    /// Runs the vision action that binds a failed Bound precondition's constant again (late
    /// binding) and reports it as a REBIND event; `Err` says why the binder failed.
    async fn rebind(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        r: Rebind<'_>,
        at: usize,
    ) -> Result<(), String> {
        let outcome = self
            .step(skills, state, r.job, at as u32, r.again)
            .await
            .map_err(|f| f.cause());
        let mut ev = self.event(r.job, r.index, r.step, EventPhase::Rebind, skills);
        let mut detail = format!(
            "{}: ran {} again to bind its SystemConstant for this action",
            r.predicate, r.again
        );
        if let Err(cause) = &outcome {
            detail = format!("{detail}, which failed: {cause}");
        }
        ev.recovery = Some(RecoveryInfo {
            attempted: true,
            strategy: "rebind".into(),
            attempt: 0,
            succeeded: outcome.is_ok(),
            detail,
        });
        self.sink.emit(ev);
        outcome
    }

    async fn step(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        job: &KitJob,
        index: u32,
        step: &PlanStep,
    ) -> Result<(), StepFailure> {
        let t0 = Instant::now();
        let started_at_ms = now_ms();
        let Some(sig) = skills.action(&step.action).cloned() else {
            let why = format!("no skill document defines action {}", step.action);
            let mut ev = self.event(job, index, step, EventPhase::Failed, skills);
            ev.failure_reason = why.clone();
            self.sink.emit(ev);
            return Err(StepFailure::Predicate {
                predicate: step.action.clone(),
                reason: why,
                held: None,
                unbound: None,
            });
        };
        let binding: Binding = sig
            .params
            .iter()
            .map(|p| p.name.clone())
            .zip(step.args.iter().cloned())
            .collect();
        // Line 3-6: every precondition.
        let pre = self
            .check(skills, state, &sig.preconditions, &binding)
            .await;
        let pre_us = t0.elapsed().as_micros() as u64;
        let mut ev = self.event(job, index, step, EventPhase::Precondition, skills);
        let pre = match pre {
            Ok(p) => p,
            Err(e) => return Err(self.fail(ev, "sensing", &e, state)),
        };
        ev.predicates = pre.clone();
        self.sink.emit(ev);
        if let Some(k) = pre.iter().position(|r| !r.holds) {
            let bad = &pre[k];
            let ev = self.event(job, index, step, EventPhase::Failed, skills);
            let (mut failure, ev) = self.failure(
                ev,
                &format!("precondition {} {}", bad.predicate, bad.args.join(" ")),
                &bad.reason,
                state,
            );
            // `check` evaluates the preconditions in order, so result k is statement k.
            if let (
                StepFailure::Predicate { unbound, .. },
                Some(Statement::Predicate {
                    name, assert: true, ..
                }),
            ) = (&mut failure, sig.preconditions.get(k))
                && matches!(
                    skills.predicate(name).map(|p| &p.definition),
                    Some(Definition::Bound { .. })
                )
            {
                *unbound = Some(Unbound {
                    fact: (name.clone(), bad.args.clone()),
                    event: Box::new(ev),
                });
            } else {
                self.sink.emit(ev);
            }
            return Err(failure);
        }
        // Line 8: execute.
        let t1 = Instant::now();
        let mut records = Vec::new();
        let exec = self
            .execute(skills, state, &step.action, &binding, &mut records)
            .await;
        let exec_us = t1.elapsed().as_micros() as u64;
        let mut ev = self.event(job, index, step, EventPhase::Execute, skills);
        ev.crcl_commands = records;
        self.sink.emit(ev);
        if let Err(e) = exec {
            let ev = self.event(job, index, step, EventPhase::Failed, skills);
            return Err(match e {
                ExecError::Command(c) if c.controller_error => {
                    let mut ev = ev;
                    ev.failure_reason = format!("arm fault: {}", c.description);
                    self.sink.emit(ev);
                    StepFailure::Fault(c.description)
                }
                ExecError::Command(c) => {
                    let mut ev = ev;
                    ev.failure_reason = format!("controller unreachable: {c}");
                    self.sink.emit(ev);
                    StepFailure::Fault(c.description)
                }
                other => self.fail(ev, "execution", &other.to_string(), state),
            });
        }
        // Line 9-12: every effect, after the world model records the bookkeeping ones.
        let t2 = Instant::now();
        let before = Bookkeeping::of(state);
        apply_effects(skills, state, &sig, &binding);
        let post = self.check(skills, state, &sig.effects, &binding).await;
        let effect_us = t2.elapsed().as_micros() as u64;
        let mut ev = self.event(job, index, step, EventPhase::Effect, skills);
        let post = match post {
            Ok(p) => p,
            Err(e) => {
                before.restore(state);
                return Err(self.fail(ev, "sensing", &e, state));
            }
        };
        ev.predicates = post.clone();
        self.sink.emit(ev);
        if let Some(bad) = post.iter().find(|r| !r.holds) {
            // The action did not do what it says, so its bookkeeping is not kept: a part
            // dropped on the way to the kit must not count in the kit's quantities, or the
            // replan from the sensed state would never take it (or another) again.
            before.restore(state);
            let ev = self.event(job, index, step, EventPhase::Failed, skills);
            return Err(self.fail(
                ev,
                &format!("effect {} {}", bad.predicate, bad.args.join(" ")),
                &bad.reason,
                state,
            ));
        }
        // Line 14: action success.
        let mut ev = self.event(job, index, step, EventPhase::Done, skills);
        ev.timings = Some(ActionTimings {
            started_at_ms,
            precondition_us: pre_us,
            execute_us: exec_us,
            effect_us,
            total_us: t0.elapsed().as_micros() as u64,
        });
        self.sink.emit(ev);
        Ok(())
    }

    /// Report a failed step; remember what the gripper held, for recovery.
    fn fail(
        &self,
        ev: BuildKitEvent,
        predicate: &str,
        reason: &str,
        state: &WorldState,
    ) -> StepFailure {
        let (failure, ev) = self.failure(ev, predicate, reason, state);
        self.sink.emit(ev);
        failure
    }

    /// A failed step and its FAILED event, which the caller emits.
    fn failure(
        &self,
        mut ev: BuildKitEvent,
        predicate: &str,
        reason: &str,
        state: &WorldState,
    ) -> (StepFailure, BuildKitEvent) {
        ev.phase = EventPhase::Failed as i32;
        ev.failure_reason = format!("{predicate}: {reason}");
        let failure = StepFailure::Predicate {
            predicate: predicate.to_string(),
            reason: reason.to_string(),
            held: execute::held_object(state),
            unbound: None,
        };
        (failure, ev)
    }

    async fn execute(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        action: &str,
        binding: &Binding,
        records: &mut Vec<CrclCommandRecord>,
    ) -> Result<(), ExecError> {
        let mut io = CellIo {
            robot: &mut self.robot,
            vision: self.vision.as_ref(),
            model: &self.model,
        };
        if let Some(r) = skills.robot_action(action) {
            execute::run_robot_action(&mut io, state, skills, &r.commands, binding, records).await
        } else if let Some(v) = skills.vision_action(action) {
            execute::run_vision_action(&mut io, state, &v.steps, binding).await
        } else {
            Err(ExecError::Unsupported(action.to_string()))
        }
    }

    /// Recovery: set aside a held part that failed (put it at the reject pose), re-sense,
    /// replan from the sensed state with another part of the same SKU where one was set
    /// aside or is gone, and continue; a kit that cannot be planned is blocked.
    #[allow(clippy::too_many_arguments)]
    async fn recover(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
        job: &KitJob,
        index: u32,
        attempt: u32,
        held: Option<String>,
    ) -> Result<Vec<PlanStep>, KitOutcome> {
        let mut detail = String::new();
        if let (Some(part), Some(reject)) = (held, self.config.reject_pose)
            && state.class_of(&part) == Some(&ObjectClass::Part)
        {
            detail = format!("set {part} aside at the reject location; ");
            self.reject(state, &part, reject).await?;
        }
        // Nothing vision found before the failure is trusted: the SystemConstants (the FOUND_*
        // buffers and the flags that guard them, such as NIST's part-found-flag) return to
        // their initial values, so the new plan looks again. Left as they were, a flag that a
        // dropped or rejected part consumed would make the goal unreachable.
        reset_constants(skills, state);
        if let Err(e) = self.sense(state).await {
            return Err(KitOutcome::Failed {
                action: "recovery".into(),
                predicate: String::new(),
                reason: e,
            });
        }
        let outcome = self.replan(skills, state, problem).await;
        let mut ev = self.event(
            job,
            index,
            &PlanStep {
                action: "recovery".into(),
                args: vec![],
            },
            EventPhase::Failed,
            skills,
        );
        ev.recovery = Some(RecoveryInfo {
            attempted: true,
            strategy: "replan".into(),
            attempt,
            succeeded: outcome.is_ok(),
            detail: match &outcome {
                Ok(p) => format!(
                    "{detail}replanned {} actions from the sensed state",
                    p.len()
                ),
                Err(e) => format!("{detail}{e:?}"),
            },
        });
        self.sink.emit(ev);
        outcome
    }

    /// Put a held part down at the reject pose and never plan with it again.
    async fn reject(
        &mut self,
        state: &mut WorldState,
        part: &str,
        at: Isometry3<f64>,
    ) -> Result<(), KitOutcome> {
        let release = if state.robot.as_ref().is_some_and(|r| r.vacuum) {
            0.0
        } else {
            1.0
        };
        let commands = [
            crcl::CrclCommand::MoveTo {
                move_straight: false,
                end_position: crate::vision::crcl_pose(&at),
            },
            crcl::CrclCommand::SetEndEffector { setting: release },
        ];
        for c in commands {
            let (_, r) = self.robot.run(c).await;
            if let Err(e) = r {
                return Err(KitOutcome::Faulted {
                    state_description: e.description,
                });
            }
        }
        state.rejected.insert(part.to_string());
        Ok(())
    }

    /// A new plan from the sensed state; `Blocked` with the missing SKUs if there is none.
    async fn replan(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
    ) -> Result<Vec<PlanStep>, KitOutcome> {
        substitute_missing_parts(state, problem);
        let sensed = match self.sensed_problem(skills, state, problem).await {
            Ok(p) => p,
            Err(e) => {
                return Err(KitOutcome::Failed {
                    action: "replan".into(),
                    predicate: String::new(),
                    reason: e,
                });
            }
        };
        let short = missing_skus(state, problem);
        if !short.is_empty() {
            return Err(KitOutcome::Blocked {
                reason: format!("not enough parts: {short:?}"),
                missing: short,
            });
        }
        match plan::solve(skills, &sensed, self.config.planner_timeout) {
            Ok(p) => Ok(p),
            Err(PlanError::Unsolvable(why)) => Err(KitOutcome::Blocked {
                missing: missing_skus(state, problem),
                reason: why,
            }),
            Err(e) => Err(KitOutcome::Failed {
                action: "replan".into(),
                predicate: String::new(),
                reason: e.to_string(),
            }),
        }
    }

    /// The problem whose initial state is what PredicateEvaluation finds true now: every
    /// predicate over typed objects present in the cell, and the current fluents.
    async fn sensed_problem(
        &mut self,
        skills: &SkillSet,
        state: &WorldState,
        problem: &Problem,
    ) -> Result<Problem, String> {
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref())
            .map_err(|e| e.to_string())?;
        let present = |o: &str| {
            !state.rejected.contains(o)
                && (state.detected.contains(o) || state.class_of(o) != Some(&ObjectClass::Part))
        };
        let objects: Vec<(String, String)> = problem
            .objects
            .iter()
            .filter(|(o, _)| present(o))
            .cloned()
            .collect();
        let mut init = Vec::new();
        for p in skills.predicates() {
            let choices: Vec<Vec<&str>> = p
                .params
                .iter()
                .map(|q| {
                    objects
                        .iter()
                        .filter(|(_, t)| skills.types().is_a(t, &q.ty))
                        .map(|(o, _)| o.as_str())
                        .collect()
                })
                .collect();
            for args in product(&choices) {
                if eval.predicate(&p.name, &args).await.holds {
                    init.push(Atom {
                        name: p.name.clone(),
                        args,
                    });
                }
            }
        }
        // A fluent held in a SystemConstant is stated once, from the constant: the fluent map
        // still has the problem's initial value, and a second, stale value would contradict it.
        let in_constant = |n: &str| skills.function(n).is_some_and(|f| f.constant.is_some());
        let mut numeric_init: Vec<(Atom, f64)> = state
            .fluents
            .iter()
            .filter(|((n, _), _)| !in_constant(n))
            .map(|((n, a), v)| {
                (
                    Atom {
                        name: n.clone(),
                        args: a.clone(),
                    },
                    *v,
                )
            })
            .collect();
        for f in skills.functions() {
            if let Some(c) = &f.constant
                && let Some(v) = state.fluent(&(f.name.clone(), vec![]), Some(c))
            {
                numeric_init.push((
                    Atom {
                        name: f.name.clone(),
                        args: vec![],
                    },
                    v,
                ));
            }
        }
        Ok(Problem {
            objects,
            init,
            numeric_init,
            ..problem.clone()
        })
    }
}

/// The latest step done that is a vision action asserting `fact` as an effect: the one whose
/// binding a re-run renews.
fn binder_of(skills: &SkillSet, done: &[PlanStep], fact: &Ground) -> Option<PlanStep> {
    done.iter().rev().find_map(|s| {
        let v = skills.vision_action(&s.action)?;
        let binding: Binding = v
            .action
            .params
            .iter()
            .map(|p| p.name.clone())
            .zip(s.args.iter().cloned())
            .collect();
        v.action
            .effects
            .iter()
            .any(|e| match e {
                Statement::Predicate {
                    name,
                    args,
                    assert: true,
                    ..
                } => *name == fact.0 && crate::evaluate::resolve_all(args, &binding) == fact.1,
                _ => false,
            })
            .then(|| s.clone())
    })
}

/// How a kit ends when recovery from a failed predicate finds no way on. A real shortage
/// (SKUs missing) stays Blocked; otherwise the predicate that failed is what the kit failed
/// on, with why the replan found nothing, rather than a Blocked that names no SKU.
fn after_failed_recovery(
    step: &PlanStep,
    predicate: String,
    reason: String,
    outcome: KitOutcome,
) -> KitOutcome {
    let why = match outcome {
        KitOutcome::Blocked { missing, reason } if missing.is_empty() => reason,
        KitOutcome::Failed {
            action, reason: r, ..
        } if action == "replan" => r,
        other => return other,
    };
    KitOutcome::Failed {
        action: step.to_string(),
        predicate,
        reason: format!("{reason}; recovery found no plan from the sensed state: {why}"),
    }
}

/// Every combination of one choice per position.
fn product(choices: &[Vec<&str>]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![vec![]];
    for c in choices {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                c.iter().map(move |x| {
                    let mut p = prefix.clone();
                    p.push((*x).to_string());
                    p
                })
            })
            .collect();
    }
    out
}

/// Goal parts that are set aside or not seen give way to unused seen parts of their SKU.
fn substitute_missing_parts(state: &WorldState, problem: &mut Problem) {
    let goal = plan::goal_objects(problem);
    let gone: Vec<String> = goal
        .iter()
        .filter(|o| state.class_of(o) == Some(&ObjectClass::Part))
        .filter(|o| state.rejected.contains(*o) || !state.detected.contains(*o))
        .cloned()
        .collect();
    let mut used: BTreeSet<String> = goal.clone();
    for old in gone {
        let Some(sku) = state
            .workstation
            .objects
            .get(&old)
            .and_then(|o| o.sku.clone())
        else {
            continue;
        };
        let spare = state
            .detected
            .iter()
            .find(|n| {
                state.seen_skus.get(*n) == Some(&sku)
                    && !used.contains(*n)
                    && !state.rejected.contains(*n)
                    && state.class_of(n) == Some(&ObjectClass::Part)
            })
            .cloned();
        if let Some(new) = spare {
            plan::substitute(problem, &old, &new);
            used.insert(new);
        }
    }
}

/// SKUs the goal needs more parts of than the cell has: goal parts neither seen nor replaced.
fn missing_skus(state: &WorldState, problem: &Problem) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    // What the goal's kits hold, against the usable parts of each SKU sensing sees.
    for (sku, need) in &state.needed {
        let have = state
            .detected
            .iter()
            .filter(|n| state.class_of(n) == Some(&ObjectClass::Part))
            .filter(|n| !state.rejected.contains(*n))
            .filter(|n| state.seen_skus.get(*n) == Some(sku))
            .count();
        if have < *need {
            out.insert(sku.clone(), need - have);
        }
    }
    // Parts the PDDL goal names itself that are gone.
    let mut named: BTreeMap<String, usize> = BTreeMap::new();
    for o in plan::goal_objects(problem) {
        if state.class_of(&o) != Some(&ObjectClass::Part) {
            continue;
        }
        if state.rejected.contains(&o) || !state.detected.contains(&o) {
            let sku = state
                .workstation
                .objects
                .get(&o)
                .and_then(|x| x.sku.clone())
                .unwrap_or_default();
            *named.entry(sku).or_insert(0) += 1;
        }
    }
    for (sku, n) in named {
        let e = out.entry(sku).or_insert(0);
        *e = (*e).max(n);
    }
    out
}

/// What an action's bookkeeping effects change, kept to be undone when its effects fail.
struct Bookkeeping {
    facts: BTreeSet<Ground>,
    fluents: BTreeMap<Ground, f64>,
    constants: BTreeMap<String, ConstantValue>,
}

impl Bookkeeping {
    fn of(state: &WorldState) -> Bookkeeping {
        Bookkeeping {
            facts: state.facts.clone(),
            fluents: state.fluents.clone(),
            constants: state.constants.clone(),
        }
    }

    fn restore(self, state: &mut WorldState) {
        state.facts = self.facts;
        state.fluents = self.fluents;
        state.constants = self.constants;
    }
}

/// The bookkeeping effects, recorded before effects are verified: WorldModel facts added or
/// removed, Bound SystemConstants consumed, fluents updated.
fn apply_effects(
    skills: &SkillSet,
    state: &mut WorldState,
    sig: &ActionSignature,
    binding: &Binding,
) {
    for e in &sig.effects {
        match e {
            Statement::Predicate {
                name, args, assert, ..
            } => {
                let args = crate::evaluate::resolve_all(args, binding);
                match skills.predicate(name).map(|p| &p.definition) {
                    _ if plan::is_bookkeeping(skills, name) => {
                        let fact = (name.clone(), args);
                        if *assert {
                            state.facts.insert(fact);
                        } else {
                            state.facts.remove(&fact);
                        }
                    }
                    Some(Definition::Bound { constant, .. }) if !assert => {
                        if let Some(ConstantValue::Pose { located_for, .. }) =
                            state.constants.get_mut(constant)
                        {
                            *located_for = None;
                        }
                    }
                    _ => {}
                }
            }
            Statement::Functional { op, lhs, rhs, .. } if !op.is_test() => {
                let Operand::Function { name, args, .. } = lhs else {
                    continue;
                };
                let atom = (name.clone(), crate::evaluate::resolve_all(args, binding));
                let constant = skills.function(name).and_then(|f| f.constant.clone());
                let old = state.fluent(&atom, constant.as_deref()).unwrap_or(0.0);
                let by = match rhs {
                    Operand::Number(n) => *n,
                    Operand::Function { name, args, .. } => {
                        let a = (name.clone(), crate::evaluate::resolve_all(args, binding));
                        let c = skills.function(name).and_then(|f| f.constant.clone());
                        state.fluent(&a, c.as_deref()).unwrap_or(0.0)
                    }
                };
                let new = match op {
                    FunctionalPredicate::SetValue => by,
                    FunctionalPredicate::Increase => old + by,
                    _ => old - by,
                };
                state.set_fluent(atom, constant.as_deref(), new);
            }
            Statement::Functional { .. } => {}
        }
    }
}

/// Every SystemConstant at its initial value, and every fluent held in one at the function's
/// initial value.
fn reset_constants(skills: &SkillSet, state: &mut WorldState) {
    for c in skills.constants() {
        state.constants.insert(c.name.clone(), initial_value(c));
    }
    for f in skills.functions() {
        if let (Some(c), Some(v)) = (&f.constant, f.initial) {
            state.constants.insert(c.clone(), ConstantValue::Number(v));
        }
    }
}

/// A SystemConstant's value before anything sets it.
fn initial_value(c: &ontology::skill::SystemConstant) -> ConstantValue {
    use ontology::skill::basis::ValueType as V;
    match (&c.value_type, c.value.as_deref()) {
        (V::Integer | V::Real, Some(v)) => v
            .trim()
            .parse()
            .map_or(ConstantValue::Unset, ConstantValue::Number),
        (V::Boolean, Some(v)) => ConstantValue::Boolean(v.trim() == "true"),
        (V::String, Some(v)) => ConstantValue::Text(v.to_string()),
        _ => ConstantValue::Unset,
    }
}

/// The skill set's identity, computed as kb-store names sets, so that a cell's events, its
/// status and kb-store's plan library agree on which set is meant.
pub fn skill_hash(skills: &SkillSet) -> String {
    kb_store::skillset::set_hash(skills.hashes())
}

/// Check the sensed kit trays against the goal's kit design: every slot should hold a
/// detected part of its SKU within `tol` of the slot pose.
pub fn kit_report(state: &WorldState, goal: &Workstation, tol: f64) -> KitReport {
    let tray = goal
        .objects
        .values()
        .find(|o| o.class == ObjectClass::KitTray && state.detected.contains(&o.name))
        .map(|o| o.name.clone())
        .unwrap_or_default();
    let slots = execute::slots(state)
        .into_iter()
        .filter(|(t, ..)| *t == tray)
        .map(|(_, slot, sku, at)| {
            let best = state
                .detected
                .iter()
                .filter(|n| state.seen_skus.get(*n) == Some(&sku))
                .filter_map(|n| {
                    let d = (state.poses.get(n)?.translation.vector - at.translation.vector).norm();
                    Some((d, n.clone()))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match best {
                Some((d, n)) if d <= tol => SlotCheck {
                    slot,
                    sku,
                    part: Some(n),
                    offset: d,
                },
                Some((d, _)) => SlotCheck {
                    slot,
                    sku,
                    part: None,
                    offset: d,
                },
                None => SlotCheck {
                    slot,
                    sku,
                    part: None,
                    offset: f64::INFINITY,
                },
            }
        })
        .collect();
    let design = state
        .workstation
        .objects
        .get(&tray)
        .and_then(|o| o.sku.as_ref())
        .and_then(|s| {
            state
                .workstation
                .kit_designs
                .values()
                .find(|d| &d.kit_tray_sku == s)
        })
        .map(|d| d.name.clone())
        .unwrap_or_default();
    KitReport {
        tray,
        design,
        slots,
    }
}

/// Unused: keeps the Target import for future region queries honest.
#[allow(dead_code)]
fn by_name(n: &str) -> Target {
    Target::Name(n.to_string())
}
