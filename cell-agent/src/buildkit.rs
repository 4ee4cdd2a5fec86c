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
    RecoveryInfo, SlotIssue, VisionQuery, locate::Target, vision_query::Query,
};

use crate::evaluate::PredicateEvaluation;
use crate::events::EventSink;
use crate::execute::{self, Binding, CellIo, ExecError};
use crate::plan::{self, PlanError, PlanStep};
use crate::recovery::{self, Before, Cause, Diagnosis};
use crate::robot::Robot;
use crate::state::{ConstantValue, Ground, Observation, Sighting, WorldState};
use crate::vision::{VisionError, VisionSource, checked, isometry_of};
use crate::world_model::WorldModel;

/// How BuildKit verifies and recovers. The band RCC-8 relations are decided within is not
/// here: it is the skill set's sensing tolerance (`SkillSet::sensing_tolerance`), so that a
/// pushed constants document changes it.
#[derive(Debug, Clone)]
pub struct BuildKitConfig {
    /// How many times one kit may recover (re-sense and replan) before it is reported failed.
    pub max_recoveries: u32,
    /// How long a blacked-out camera is waited for, in all, before the cell reports a fault,
    /// seconds on the controller's clock (the waits are CRCL Dwells).
    pub blackout_bound: f64,
    /// The first wait for a blacked-out camera, seconds; each next wait doubles.
    pub blackout_first_wait: f64,
    /// The longest single wait for a blacked-out camera, seconds.
    pub blackout_longest_wait: f64,
    /// How long the planner may search.
    pub planner_timeout: Duration,
    /// Whether preconditions and effects are checked against the sensed world. Off is the
    /// blind baseline of `kitfleet bench faults` (a cell program that never checks): every
    /// check but late binding's passes, so nothing is recovered, and only the final kit
    /// check sees.
    pub verify: bool,
    /// How close a built part must lie to its slot, metres, for a skill set that declares no
    /// `SLOT_TOLERANCE` (the shipped one does).
    pub slot_tolerance: f64,
}

impl Default for BuildKitConfig {
    fn default() -> Self {
        BuildKitConfig {
            max_recoveries: 3,
            blackout_bound: 60.0,
            blackout_first_wait: 0.5,
            blackout_longest_wait: 8.0,
            planner_timeout: Duration::from_secs(60),
            verify: true,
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
        /// Whether the cell had started the kit: what it did so far is scrapped, and the cell
        /// must be cleared (shipped out and restocked) before its next kit.
        scrapped: bool,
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

impl KitOutcome {
    /// The outcome of a kit that ended after `run`: a block once the cell has moved
    /// anything scraps what it built.
    fn after(self, run: &Run) -> KitOutcome {
        match self {
            KitOutcome::Blocked {
                missing, reason, ..
            } => KitOutcome::Blocked {
                missing,
                reason,
                scrapped: !run.done.is_empty(),
            },
            other => other,
        }
    }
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
    /// The part found there, if any (of another SKU when `issue` is a wrong type).
    pub part: Option<String>,
    /// Its distance from the slot pose (or the nearest part of the SKU's), metres.
    pub offset: f64,
    /// What ARIAC's quality check finds wrong with it; `None` for a good slot.
    pub issue: SlotIssue,
}

/// Whether a slot's part must come out before the slot can be filled right.
pub fn takes_out(issue: SlotIssue) -> bool {
    matches!(
        issue,
        SlotIssue::FlippedPart | SlotIssue::FaultyPart | SlotIssue::WrongType
    )
}

/// ARIAC's name of a slot issue, as reports print it.
pub fn issue_name(issue: SlotIssue) -> &'static str {
    match issue {
        SlotIssue::None => "ok",
        SlotIssue::MissingPart => "missing part",
        SlotIssue::FlippedPart => "flipped part",
        SlotIssue::FaultyPart => "faulty part",
        SlotIssue::WrongType => "wrong part type",
    }
}

impl KitReport {
    /// Whether every slot holds a good part of the right SKU, each a different one; a report
    /// with no slots (no kit tray was found) is not a complete kit.
    pub fn complete(&self) -> bool {
        let parts: BTreeSet<&String> = self.slots.iter().filter_map(|s| s.part.as_ref()).collect();
        !self.tray.is_empty()
            && !self.design.is_empty()
            && !self.slots.is_empty()
            && self.slots.iter().all(|s| s.issue == SlotIssue::None)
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
            let part = s.part.as_deref().unwrap_or("");
            match s.issue {
                SlotIssue::MissingPart if s.offset.is_finite() => why.push(format!(
                    "slot {} ({}) is empty: the nearest part of its SKU is {:.4} m away",
                    s.slot, s.sku, s.offset
                )),
                SlotIssue::MissingPart => why.push(format!(
                    "slot {} ({}) is empty: no part of its SKU is seen",
                    s.slot, s.sku
                )),
                SlotIssue::None if !part.is_empty() && !seen.insert(part) => why.push(format!(
                    "slot {} counts {part}, which fills another slot",
                    s.slot
                )),
                SlotIssue::None => {}
                issue => why.push(format!(
                    "slot {} ({}): {} {part}",
                    s.slot,
                    s.sku,
                    issue_name(issue)
                )),
            }
        }
        why.join("; ")
    }
}

impl KitReport {
    /// The report slot by slot, as `KitState.slots` carries it.
    pub fn to_wire(&self) -> Vec<msg::SlotQuality> {
        self.slots
            .iter()
            .map(|s| msg::SlotQuality {
                slot: s.slot.clone(),
                sku: s.sku.clone(),
                part: s.part.clone().unwrap_or_default(),
                issue: s.issue as i32,
                offset_m: if s.offset.is_finite() { s.offset } else { -1.0 },
            })
            .collect()
    }
}

/// Why one step did not verify.
enum StepFailure {
    /// A precondition or effect did not hold (or execution could not bind or find).
    Predicate {
        predicate: String,
        reason: String,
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

/// Why the cell could not be sensed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SenseError {
    /// Vision stayed blacked out through every wait.
    #[error("vision blacked out for {waited:.1} s, past the cell's bound: {why}")]
    Blackout {
        /// Seconds waited in all.
        waited: f64,
        /// The camera's own word.
        why: String,
    },
    /// The robot, vision or the world model failed otherwise.
    #[error("{0}")]
    Other(String),
}

impl From<SenseError> for String {
    fn from(e: SenseError) -> String {
        e.to_string()
    }
}

impl SenseError {
    /// How a kit ends on it: a camera that stays dark is a cell fault (its kits go
    /// elsewhere); anything else fails the kit.
    fn outcome(self, what: &str) -> KitOutcome {
        match self {
            SenseError::Blackout { .. } => KitOutcome::Faulted {
                state_description: self.to_string(),
            },
            SenseError::Other(reason) => KitOutcome::Failed {
                action: what.to_string(),
                predicate: String::new(),
                reason,
            },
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
    /// The kit being built (order id, kit index), for events outside a step.
    kit: Option<(String, u32)>,
    /// The last kit's final check, whatever its outcome.
    last_report: Option<KitReport>,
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
            kit: None,
            last_report: None,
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

    /// The last kit's final check against its design (ARIAC's quality check), if it got
    /// that far; a reworked kit's is its last.
    pub fn last_report(&self) -> Option<&KitReport> {
        self.last_report.as_ref()
    }

    /// The world model.
    pub fn world_model(&self) -> &WorldModel {
        &self.model
    }

    /// Build one kit (Figure 6).
    pub async fn build_kit(&mut self, job: &KitJob) -> KitOutcome {
        self.kit = Some((job.order_id.clone(), job.kit_index));
        self.last_report = None;
        let outcome = self.build(job).await;
        self.kit = None;
        outcome
    }

    async fn build(&mut self, job: &KitJob) -> KitOutcome {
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
                    self.state = Some(state);
                    return e.outcome("sensing");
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
        if let Some(failed) = self.empty_plan(&problem, &steps) {
            self.state = Some(state);
            return failed;
        }
        let mut run = Run::default();
        loop {
            if let Err(outcome) = self
                .run_steps(&mut state, &mut problem, job, &mut steps, &mut run)
                .await
            {
                self.state = Some(state);
                return outcome.after(&run);
            }
            // The final check against the kit design (ARIAC's quality check, slot by slot).
            if let Err(e) = self.sense(&mut state).await {
                self.state = Some(state);
                return e.outcome("final check");
            }
            let report = self.inspect_kit(&state, &job.goal).await;
            self.last_report = Some(report.clone());
            if report.complete() {
                self.state = Some(state);
                return KitOutcome::Built {
                    steps: run.done,
                    report,
                    recoveries: run.recoveries,
                };
            }
            if !self.config.verify {
                // A blind cell ships what it built: the kit check only counts it bad.
                self.state = Some(state);
                return KitOutcome::Failed {
                    action: "kit check".into(),
                    predicate: String::new(),
                    reason: report.shortfall(),
                };
            }
            match self
                .rework(&mut state, &mut problem, job, &mut run, &report)
                .await
            {
                Ok(new) => steps = new,
                Err(outcome) => {
                    self.state = Some(state);
                    return outcome.after(&run);
                }
            }
        }
    }

    /// An empty plan says the sensed state already satisfies the goal; that cannot be so
    /// while the goal names objects the cell does not start with (the kit to build).
    fn empty_plan(&self, problem: &Problem, steps: &[PlanStep]) -> Option<KitOutcome> {
        if !steps.is_empty() {
            return None;
        }
        let absent: Vec<String> = plan::goal_objects(problem)
            .into_iter()
            .filter(|o| !self.init.objects.contains_key(o))
            .collect();
        (!absent.is_empty()).then(|| KitOutcome::Failed {
            action: "plan".into(),
            predicate: plan::goal_text(problem),
            reason: format!(
                "the plan is empty, as if the goal already held, but it names {} that the \
                 initial workstation does not have",
                absent.join(", ")
            ),
        })
    }

    /// Lines 2-15 of Figure 6 over `steps`, recovering within the kit's bound; `Err` is how
    /// the kit ends when a step cannot be recovered from.
    async fn run_steps(
        &mut self,
        state: &mut WorldState,
        problem: &mut Problem,
        job: &KitJob,
        steps: &mut Vec<PlanStep>,
        run: &mut Run,
    ) -> Result<(), KitOutcome> {
        let mut i = 0usize;
        let mut rebound_at: Option<usize> = None;
        while i < steps.len() {
            let skills = self.skills();
            let step = steps[i].clone();
            let index = run.done.len() as u32;
            let before = Before::of(state);
            let (predicate, reason, unbound) =
                match self.step(&skills, state, job, index, &step).await {
                    Ok(()) => {
                        run.done.push(step);
                        i += 1;
                        continue;
                    }
                    Err(StepFailure::Fault(why)) => {
                        return Err(KitOutcome::Faulted {
                            state_description: why,
                        });
                    }
                    Err(StepFailure::Predicate {
                        predicate,
                        reason,
                        unbound,
                        ..
                    }) => (predicate, reason, unbound),
                };
            // Late binding: the vision action that bound the constant ran earlier in the kit,
            // and the single buffer it fills was bound again since (the planner treats
            // found-ness per object, the cell has one FOUND_* buffer per kind). Binding it
            // again just before the action that needs it is no failure of the world, so it
            // costs no recovery; once per step.
            let (fact, held_back) = match unbound {
                Some(u) => (Some(u.fact), Some(u.event)),
                None => (None, None),
            };
            let mut reason = reason;
            if let Some(fact) = fact.filter(|_| rebound_at != Some(i))
                && let Some(again) = binder_of(&skills, &run.done, &fact)
            {
                rebound_at = Some(i);
                let rebound = Rebind {
                    job,
                    index,
                    step: &step,
                    predicate: &predicate,
                    again: &again,
                };
                match self.rebind(&skills, state, rebound, run.done.len()).await {
                    Ok(()) => {
                        run.done.push(again);
                        continue;
                    }
                    // The binder's own failure is what went wrong in the world; the stale
                    // buffer is only how it showed.
                    Err(cause) => {
                        reason = format!("{reason}; running {again} again failed: {cause}")
                    }
                }
            }
            // No rebind repaired it: the precondition failed after all.
            if let Some(ev) = held_back {
                self.sink.emit(*ev);
            }
            let failure = (step.to_string(), predicate.clone(), reason.clone());
            let first = run.first_failure.get_or_insert(failure).clone();
            if run.recoveries >= self.config.max_recoveries {
                return Err(ran_out(first, run.recoveries, &step, &predicate, &reason));
            }
            run.recoveries += 1;
            let diagnosis = recovery::diagnose(self.vision.as_ref(), state, &step, &before).await;
            let attempt = Attempt {
                job,
                index,
                number: run.recoveries,
            };
            match self
                .recover(&skills, state, problem, attempt, diagnosis, &mut run.done)
                .await
            {
                Ok(new) => {
                    *steps = new;
                    i = 0;
                    rebound_at = None;
                }
                Err(outcome) => {
                    return Err(after_failed_recovery(&step, predicate, reason, outcome));
                }
            }
        }
        Ok(())
    }

    /// A kit that failed its final check: the bad parts in its slots set aside, and a plan
    /// from the sensed state that fills what is missing; `Err` scraps the kit.
    async fn rework(
        &mut self,
        state: &mut WorldState,
        problem: &mut Problem,
        job: &KitJob,
        run: &mut Run,
        report: &KitReport,
    ) -> Result<Vec<PlanStep>, KitOutcome> {
        let scrapped = |why: String| KitOutcome::Failed {
            action: "kit check".into(),
            predicate: format!(
                "kit tray {:?} against design {:?}",
                report.tray, report.design
            ),
            reason: format!("scrapped: {why}"),
        };
        if run.recoveries >= self.config.max_recoveries {
            return Err(scrapped(report.shortfall()));
        }
        run.recoveries += 1;
        let skills = self.skills();
        let index = run.done.len() as u32;
        let bad: Vec<&SlotCheck> = report.slots.iter().filter(|s| takes_out(s.issue)).collect();
        let mut detail = format!("the kit failed its check: {}; ", report.shortfall());
        for s in bad {
            if let Some(part) = &s.part {
                let said = self
                    .set_aside(&skills, state, job, part, &mut run.done)
                    .await?;
                detail.push_str(&format!("{part} from slot {}: {said}; ", s.slot));
            }
        }
        let diagnosis = Diagnosis {
            cause: Cause::KitCheck,
            part: None,
            detail,
        };
        let attempt = Attempt {
            job,
            index,
            number: run.recoveries,
        };
        let steps = self
            .recover(&skills, state, problem, attempt, diagnosis, &mut run.done)
            .await
            .map_err(|o| match o {
                KitOutcome::Blocked {
                    missing, reason, ..
                } if missing.is_empty() => scrapped(reason),
                other => other,
            })?;
        if steps.is_empty() {
            // The goal holds as sensed, yet the kit does not check: no plan can fix it.
            return Err(scrapped(report.shortfall()));
        }
        Ok(steps)
    }

    /// The final check: the kit design's slots over the mean of the skill set's
    /// `KIT_CHECK_SIGHTINGS` sightings within its `SLOT_TOLERANCE` (else one sighting within
    /// the configured band), then vision's orientation and quality checks of every part in a
    /// slot.
    async fn inspect_kit(&self, state: &WorldState, goal: &Workstation) -> KitReport {
        let (tolerance, sightings) = match self.skills().kit_check() {
            Ok(Some(c)) => (c.slot_tolerance, c.sightings),
            _ => (self.config.slot_tolerance, 1),
        };
        let seen = self.averaged(state, sightings).await;
        let mut report = kit_report(&seen, goal, tolerance);
        for s in report
            .slots
            .iter_mut()
            .filter(|s| s.issue == SlotIssue::None)
        {
            let Some(part) = s.part.clone() else { continue };
            let step = PlanStep {
                action: "kit check".into(),
                args: vec![part],
            };
            let d =
                recovery::diagnose(self.vision.as_ref(), state, &step, &Before::default()).await;
            s.issue = match d.cause {
                Cause::FlippedPart => SlotIssue::FlippedPart,
                Cause::FaultyPart => SlotIssue::FaultyPart,
                _ => SlotIssue::None,
            };
        }
        report
    }

    /// `state` with every detected object's position the mean of `n` sightings (the first is
    /// `state`'s own); a sighting vision does not give is left out.
    async fn averaged(&self, state: &WorldState, n: u32) -> WorldState {
        let mut sums: BTreeMap<String, (nalgebra::Vector3<f64>, f64)> = state
            .detected
            .iter()
            .filter_map(|o| Some((o.clone(), (state.poses.get(o)?.translation.vector, 1.0))))
            .collect();
        for _ in 1..n {
            let query = VisionQuery {
                query: Some(Query::Locate(msg::Locate {
                    target: None,
                    region: None,
                })),
            };
            let Ok(reply) = self.vision.query(query).await.and_then(checked) else {
                break;
            };
            for o in &reply.objects {
                if let (Some(sum), Some(p)) = (sums.get_mut(&o.name), &o.pose) {
                    sum.0 += isometry_of(p).translation.vector;
                    sum.1 += 1.0;
                }
            }
        }
        let mut out = state.clone();
        for (name, (sum, k)) in sums {
            if let Some(p) = out.poses.get_mut(&name) {
                p.translation.vector = sum / k;
            }
        }
        out
    }

    fn failed_outright(&self, what: &str, e: impl std::fmt::Display) -> KitOutcome {
        KitOutcome::Failed {
            action: what.to_string(),
            predicate: String::new(),
            reason: e.to_string(),
        }
    }

    /// Sense the whole cell: the robot from CRCL, every object from vision.
    async fn sense(&mut self, state: &mut WorldState) -> Result<(), SenseError> {
        let robot = self
            .robot
            .report()
            .await
            .map_err(|e| SenseError::Other(e.to_string()))?;
        let reply = self.locate_everything().await?;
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
                    .map_err(|e| SenseError::Other(e.to_string()))?;
            }
        }
        state.observe(&Observation {
            sightings,
            robot: Some(robot),
            at,
        });
        Ok(())
    }

    /// Every object from vision, waiting out a blackout with doubling CRCL Dwells up to
    /// `blackout_bound`; each wait is reported as a recovery.
    async fn locate_everything(&mut self) -> Result<msg::VisionReply, SenseError> {
        let c = &self.config;
        let mut waits = recovery::blackout_waits(
            c.blackout_first_wait,
            c.blackout_longest_wait,
            c.blackout_bound,
        )
        .into_iter();
        let mut waited = 0.0;
        for attempt in 1u32.. {
            let reply = self
                .vision
                .query(VisionQuery {
                    query: Some(Query::Locate(msg::Locate {
                        target: None,
                        region: None,
                    })),
                })
                .await
                .and_then(checked);
            let why = match reply {
                Ok(r) => return Ok(r),
                Err(VisionError::Blackout(why)) => why,
                Err(e) => return Err(SenseError::Other(e.to_string())),
            };
            let Some(wait) = waits.next() else {
                self.report_blackout(attempt, waited, false, &why);
                return Err(SenseError::Blackout { waited, why });
            };
            self.report_blackout(attempt, waited + wait, true, &why);
            self.dwell(wait).await?;
            waited += wait;
        }
        Err(SenseError::Other("vision attempts overflowed".into()))
    }

    /// Wait `seconds` on the controller's clock (a CRCL Dwell), which is also the sim's. A
    /// controller that takes nothing before InitCanon (a kit's start) is initialised first;
    /// that changes no fact (robot-is-initialized is the world model's record of init-robot).
    async fn dwell(&mut self, seconds: f64) -> Result<(), SenseError> {
        let dwell = || crcl::CrclCommand::Dwell {
            dwell_time: seconds,
        };
        if self.robot.run(dwell()).await.1.is_ok() {
            return Ok(());
        }
        let _ = self.robot.run(crcl::CrclCommand::InitCanon).await;
        let (_, r) = self.robot.run(dwell()).await;
        r.map_err(|e| SenseError::Other(format!("waiting out a blackout: {}", e.description)))
    }

    /// A recovery event for a vision blackout: waiting `waited` s in all, or giving up.
    fn report_blackout(&self, attempt: u32, waited: f64, waiting: bool, why: &str) {
        let Some((order_id, kit_index)) = self.kit.clone() else {
            return;
        };
        let detail = if waiting {
            format!("vision blacked out ({why}): waiting, {waited:.1} s so far")
        } else {
            format!("vision still blacked out after {waited:.1} s ({why}): giving up")
        };
        self.sink.emit(BuildKitEvent {
            cell: self.cell.clone(),
            order_id,
            kit_index,
            action: "vision".into(),
            phase: EventPhase::Failed as i32,
            skill_set_hash: skill_hash(&self.skills()),
            at_ms: now_ms(),
            failure_reason: detail.clone(),
            recovery: Some(RecoveryInfo {
                attempted: true,
                strategy: "wait".into(),
                attempt,
                succeeded: waiting,
                detail,
                cause: Cause::VisionBlackout as i32,
                part: String::new(),
            }),
            ..BuildKitEvent::default()
        });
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
        // A blind cell still knows where things are (a cell program's dead reckoning): it
        // senses, and checks nothing.
        self.sense(state).await?;
        if !self.config.verify {
            return Ok(self.unverified(skills, state, statements, binding).await);
        }
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref())
            .map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        for st in statements {
            out.push(eval.statement(st, binding).await);
        }
        Ok(out)
    }

    /// Statements as a blind cell takes them: every one holds unchecked, except the Bound
    /// ones, which read only the cell's own SystemConstants (so late binding still renews
    /// a buffer that a later vision action overwrote, as any cell program must).
    async fn unverified(
        &self,
        skills: &SkillSet,
        state: &WorldState,
        statements: &[Statement],
        binding: &Binding,
    ) -> Vec<PredicateResult> {
        let eval = PredicateEvaluation::new(skills, state, self.vision.as_ref()).ok();
        let mut out = Vec::new();
        for st in statements {
            let bound = matches!(st, Statement::Predicate { name, .. }
                if matches!(skills.predicate(name).map(|p| &p.definition), Some(Definition::Bound { .. })));
            match &eval {
                Some(eval) if bound => out.push(eval.statement(st, binding).await),
                _ => out.push(PredicateResult {
                    holds: true,
                    reason: "not verified: verification is off".into(),
                    ..PredicateResult::default()
                }),
            }
        }
        out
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
            cause: Cause::LateBinding as i32,
            part: String::new(),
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
            Err(e) => return Err(self.fail(ev, "sensing", &e)),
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
                other => self.fail(ev, "execution", &other.to_string()),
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
                return Err(self.fail(ev, "sensing", &e));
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

    /// Report a failed step.
    fn fail(&self, ev: BuildKitEvent, predicate: &str, reason: &str) -> StepFailure {
        let (failure, ev) = self.failure(ev, predicate, reason);
        self.sink.emit(ev);
        failure
    }

    /// A failed step and its FAILED event, which the caller emits.
    fn failure(
        &self,
        mut ev: BuildKitEvent,
        predicate: &str,
        reason: &str,
    ) -> (StepFailure, BuildKitEvent) {
        ev.phase = EventPhase::Failed as i32;
        ev.failure_reason = format!("{predicate}: {reason}");
        let failure = StepFailure::Predicate {
            predicate: predicate.to_string(),
            reason: reason.to_string(),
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

    /// Recovery (Figure 6's failure branch): what the diagnosis says the world needs first (a
    /// flipped or faulty part set aside), then re-sense and replan from the sensed state, with
    /// another part of the same SKU where one was set aside or is gone; a kit that cannot be
    /// planned is blocked. The recovery is reported as an event with its cause.
    async fn recover(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
        attempt: Attempt<'_>,
        diagnosis: Diagnosis,
        done: &mut Vec<PlanStep>,
    ) -> Result<Vec<PlanStep>, KitOutcome> {
        let mut detail = diagnosis.detail.clone();
        if diagnosis.rejects_part()
            && let Some(part) = &diagnosis.part
        {
            let said = self
                .set_aside(skills, state, attempt.job, part, done)
                .await?;
            detail = format!("{detail}; {said}");
        }
        // Nothing vision found before the failure is trusted: the SystemConstants (the FOUND_*
        // buffers and the flags that guard them, such as NIST's part-found-flag) return to
        // their initial values, so the new plan looks again. Left as they were, a flag that a
        // dropped or rejected part consumed would make the goal unreachable.
        reset_constants(skills, state);
        if let Err(e) = self.sense(state).await {
            return Err(e.outcome("recovery"));
        }
        let outcome = self.replan(skills, state, problem).await;
        let mut ev = self.event(
            attempt.job,
            attempt.index,
            &PlanStep {
                action: "recovery".into(),
                args: vec![],
            },
            EventPhase::Failed,
            skills,
        );
        if !detail.is_empty() {
            detail.push_str("; ");
        }
        ev.failure_reason = detail.clone();
        ev.recovery = Some(RecoveryInfo {
            attempted: true,
            strategy: "replan".into(),
            attempt: attempt.number,
            succeeded: outcome.is_ok(),
            detail: match &outcome {
                Ok(p) => format!(
                    "{detail}replanned {} actions from the sensed state",
                    p.len()
                ),
                Err(e) => format!("{detail}{e:?}"),
            },
            cause: diagnosis.cause as i32,
            part: diagnosis.part.clone().unwrap_or_default(),
        });
        self.sink.emit(ev);
        outcome
    }

    /// Put `part` at the reject location with the skill set's set-aside action, verified like
    /// any action, and never plan with it again; says what happened. Only an arm fault is an
    /// `Err`: a part that cannot be moved stays where it is, still never planned with.
    async fn set_aside(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        job: &KitJob,
        part: &str,
        done: &mut Vec<PlanStep>,
    ) -> Result<String, KitOutcome> {
        let step = match set_aside_step(skills, state, part) {
            Ok(step) => step,
            Err(why) => {
                state.rejected.insert(part.to_string());
                return Ok(format!("{part} left where it lies ({why})"));
            }
        };
        let outcome = self
            .step(skills, state, job, done.len() as u32, &step)
            .await;
        state.rejected.insert(part.to_string());
        match outcome {
            Ok(()) => {
                let said = format!("{part} set aside at REJECT_LOCATION by {step}");
                done.push(step);
                Ok(said)
            }
            Err(StepFailure::Fault(why)) => Err(KitOutcome::Faulted {
                state_description: why,
            }),
            Err(f) => Ok(format!(
                "setting {part} aside failed ({}); left there",
                f.cause()
            )),
        }
    }

    /// A new plan from the sensed state; `Blocked` with the missing SKUs if there is none.
    async fn replan(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
    ) -> Result<Vec<PlanStep>, KitOutcome> {
        self.reject_unfit_parts(state).await;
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
                scrapped: false,
            });
        }
        match plan::solve(skills, &sensed, self.config.planner_timeout) {
            Ok(p) => Ok(p),
            Err(PlanError::Unsolvable(why)) => Err(KitOutcome::Blocked {
                missing: missing_skus(state, problem),
                reason: why,
                scrapped: false,
            }),
            Err(e) => Err(KitOutcome::Failed {
                action: "replan".into(),
                predicate: String::new(),
                reason: e.to_string(),
            }),
        }
    }

    /// Parts vision finds flipped or faulty are never planned with: a goal that names one
    /// gives way to another part of its SKU, and a kit short of good parts is blocked rather
    /// than planned in vain. They stay where they lie unless a step that needs them fails
    /// (then recovery sets them aside).
    async fn reject_unfit_parts(&self, state: &mut WorldState) {
        let candidates: Vec<String> = state
            .detected
            .iter()
            .filter(|o| state.class_of(o) == Some(&ObjectClass::Part))
            .filter(|o| !state.rejected.contains(*o) && !execute::in_a_slot(state, o))
            .cloned()
            .collect();
        for part in candidates {
            let one = PlanStep {
                action: "replan".into(),
                args: vec![part.clone()],
            };
            let d = recovery::diagnose(self.vision.as_ref(), state, &one, &Before::default()).await;
            if d.rejects_part() {
                tracing::info!(cell = %self.cell, %part, "not planning with it: {}", d.detail);
                state.rejected.insert(part);
            }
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

/// What one kit's run has done so far.
#[derive(Debug, Default)]
struct Run {
    /// The actions executed and verified, recoveries included.
    done: Vec<PlanStep>,
    /// Recoveries made.
    recoveries: u32,
    /// The first failure (action, predicate, reason): usually the root cause.
    first_failure: Option<(String, String, String)>,
}

/// How a kit ends when its recoveries run out: on its first failure, with the last one.
fn ran_out(
    first: (String, String, String),
    recoveries: u32,
    step: &PlanStep,
    predicate: &str,
    reason: &str,
) -> KitOutcome {
    let (action, first_predicate, first_reason) = first;
    let last = step.to_string();
    let reason = if recoveries == 0 || (action == last && first_predicate == predicate) {
        first_reason
    } else {
        format!(
            "{first_reason}; {recoveries} recoveries did not repair it, the last failing at \
             {last}: {predicate}: {reason}"
        )
    };
    KitOutcome::Failed {
        action,
        predicate: first_predicate,
        reason,
    }
}

/// One recovery of a kit: the kit, the step index it happens at, and its number.
#[derive(Clone, Copy)]
struct Attempt<'a> {
    job: &'a KitJob,
    index: u32,
    number: u32,
}

/// The set-aside action ground for `part`: the robot, the effector on it and the part's SKU;
/// `Err` says why it cannot be.
fn set_aside_step(skills: &SkillSet, state: &WorldState, part: &str) -> Result<PlanStep, String> {
    let sig = skills
        .action(recovery::SET_ASIDE_ACTION)
        .ok_or_else(|| format!("the skill set has no {}", recovery::SET_ASIDE_ACTION))?;
    let is_a = |t: &str, ty: &str| skills.types().is_a(t, ty);
    let of_type = |ty: &str| -> Option<String> {
        if is_a("Part", ty) {
            return Some(part.to_string());
        }
        if is_a("EndEffector", ty) {
            return state.robot.as_ref()?.effector.clone();
        }
        if is_a("StockKeepingUnit", ty) {
            return state.seen_skus.get(part).cloned();
        }
        state.objects_of(ty, &is_a).next().map(str::to_string)
    };
    let args = sig
        .params
        .iter()
        .map(|p| of_type(&p.ty).ok_or_else(|| format!("nothing to bind ?{} ({}) to", p.name, p.ty)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PlanStep {
        action: recovery::SET_ASIDE_ACTION.to_string(),
        args,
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
        KitOutcome::Blocked {
            missing, reason, ..
        } if missing.is_empty() => reason,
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
/// detected part of its SKU within `tol` of the slot pose. A slot holding a part of another
/// SKU instead is a wrong type; orientation and quality are vision's to say
/// ([`CellAgent`]'s final check adds them).
pub fn kit_report(state: &WorldState, goal: &Workstation, tol: f64) -> KitReport {
    let tray = goal
        .objects
        .values()
        .find(|o| o.class == ObjectClass::KitTray && state.detected.contains(&o.name))
        .map(|o| o.name.clone())
        .unwrap_or_default();
    let nearest = |at: &Isometry3<f64>, of_sku: &dyn Fn(&str) -> bool| {
        state
            .detected
            .iter()
            .filter(|n| state.class_of(n) == Some(&ObjectClass::Part))
            .filter(|n| state.seen_skus.get(*n).is_some_and(|s| of_sku(s)))
            .filter_map(|n| {
                let d = (state.poses.get(n)?.translation.vector - at.translation.vector).norm();
                Some((d, n.clone()))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    let slots = execute::slots(state)
        .into_iter()
        .filter(|(t, ..)| *t == tray)
        .map(|(_, slot, sku, at)| {
            let check = |part, offset, issue| SlotCheck {
                slot: slot.clone(),
                sku: sku.clone(),
                part,
                offset,
                issue,
            };
            match nearest(&at, &|s| s == sku) {
                Some((d, n)) if d <= tol => check(Some(n), d, SlotIssue::None),
                found => {
                    let offset = found.map_or(f64::INFINITY, |(d, _)| d);
                    match nearest(&at, &|s| s != sku) {
                        Some((d, n)) if d <= tol => check(Some(n), d, SlotIssue::WrongType),
                        _ => check(None, offset, SlotIssue::MissingPart),
                    }
                }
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
