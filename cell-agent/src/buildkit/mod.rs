//! BuildKit (Figure 6): for each action of the plan, check every precondition, execute, check
//! every effect; report each step as a structured event; recover from failures by re-sensing
//! and replanning, within a bounded number of attempts.
//!
//! This module holds the agent and the kit's loop; the steps of the figure are its children:
//! `step` (one action, lines 2-15), `sensing` (the world as sensed), `recover` (the
//! failure branch), `report` (the final check against the kit design) and `effects` (the
//! bookkeeping effects record).

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use ontology::pddl::ast::{Atom, Problem};
use ontology::skill::basis::FunctionalPredicate;
use ontology::skill::{ActionSignature, Definition, Operand, SkillSet, Statement};
use ontology::workstation::{ObjectClass, Workstation};
use wire::msg::{
    self, ActionTimings, BuildKitEvent, CrclCommandRecord, EventPhase, PredicateResult,
    RecoveryInfo, RecoveryStrategy, SlotIssue, VisionQuery, vision_query::Query,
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

mod effects;
mod outcome;
mod recover;
mod report;
mod sensing;
mod step;

use effects::{Bookkeeping, apply_effects, reset_constants};
pub use outcome::{Built, KitFailure, KitOutcome, Stage};
use outcome::{after_failed_recovery, ran_out};
pub use report::{KitReport, SlotCheck, issue_name, kit_report, takes_out};
pub use sensing::SenseError;
use step::StepFailure;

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

/// The skill set a running agent uses, swapped between actions (never during one).
pub type SkillHandle = Arc<RwLock<Arc<SkillSet>>>;

/// The skill set `handle` holds now.
pub fn skills_of(handle: &SkillHandle) -> Arc<SkillSet> {
    // A writer that panicked left a whole set behind (it only swaps the Arc).
    handle
        .read()
        .map(|s| Arc::clone(&s))
        .unwrap_or_else(|e| Arc::clone(&e.into_inner()))
}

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
        skills_of(&self.skills)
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
        let mut problem = plan::problem(&skills, &self.init, &job.goal)
            .map_err(|e| failed_outright(Stage::Plan, e))?;
        let bookkeeping = |p: &str| plan::is_bookkeeping(&skills, p);
        let mut state = WorldState::new(self.init.clone(), Some(&job.goal), &problem, &bookkeeping);
        reset_constants(&skills, &mut state);
        let outcome = self
            .build_from(&skills, &mut state, &mut problem, job)
            .await;
        // Whatever the outcome, the state the kit ended in is the agent's (`state()`).
        self.state = Some(state);
        outcome
    }

    /// Figure 6 from the initial state: plan, run the steps, check the kit, rework it.
    async fn build_from(
        &mut self,
        skills: &SkillSet,
        state: &mut WorldState,
        problem: &mut Problem,
        job: &KitJob,
    ) -> KitOutcome {
        // Line 1: the precomputed plan, else one from the sensed state, so that predicates
        // no workstation file states (a pushed skill's) have their initial truth.
        let mut steps = match &job.plan {
            Some(p) => p.clone(),
            None => {
                self.sense(state)
                    .await
                    .map_err(|e| e.outcome(Stage::Sensing))?;
                self.replan(skills, state, problem).await?
            }
        };
        if let Some(failed) = self.empty_plan(problem, &steps) {
            return Err(failed);
        }
        let mut run = Run {
            planned_with: skills.hash(),
            ..Run::default()
        };
        loop {
            self.run_steps(state, problem, job, &mut steps, &mut run)
                .await
                .map_err(|f| f.after(&run))?;
            // The final check against the kit design (ARIAC's quality check, slot by slot).
            self.sense(state)
                .await
                .map_err(|e| e.outcome(Stage::FinalCheck))?;
            let report = self.inspect_kit(state, &job.goal).await;
            self.last_report = Some(report.clone());
            let report = match Built::checked(run.done, report, run.recoveries) {
                Ok(built) => return Ok(built),
                Err((done, report)) => {
                    run.done = done;
                    report
                }
            };
            if !self.config.verify {
                // A blind cell ships what it built: the kit check only counts it bad.
                return Err(KitFailure::Failed {
                    stage: Stage::KitCheck,
                    predicate: String::new(),
                    reason: report.shortfall(),
                });
            }
            steps = self
                .rework(state, problem, job, &mut run, &report)
                .await
                .map_err(|f| f.after(&run))?;
            run.planned_with = self.skills().hash();
        }
    }

    /// An empty plan says the sensed state already satisfies the goal; that cannot be so
    /// while the goal names objects the cell does not start with (the kit to build).
    fn empty_plan(&self, problem: &Problem, steps: &[PlanStep]) -> Option<KitFailure> {
        if !steps.is_empty() {
            return None;
        }
        let absent: Vec<String> = plan::goal_objects(problem)
            .into_iter()
            .filter(|o| !self.init.objects.contains_key(o))
            .collect();
        (!absent.is_empty()).then(|| KitFailure::Failed {
            stage: Stage::Plan,
            predicate: plan::goal_text(problem),
            reason: format!(
                "the plan is empty, as if the goal already held, but it names {} that the \
                 initial workstation does not have",
                absent.join(", ")
            ),
        })
    }

    fn event(
        &self,
        job: &KitJob,
        index: u32,
        step: &PlanStep,
        phase: EventPhase,
        skills: &SkillSet,
    ) -> BuildKitEvent {
        self.event_of(&job.order_id, job.kit_index, index, step, phase, skills)
    }

    /// An event of kit `kit_index` of order `order_id`, for callers that hold no `KitJob`.
    fn event_of(
        &self,
        order_id: &str,
        kit_index: u32,
        index: u32,
        step: &PlanStep,
        phase: EventPhase,
        skills: &SkillSet,
    ) -> BuildKitEvent {
        BuildKitEvent {
            cell: self.cell.clone(),
            order_id: order_id.to_string(),
            kit_index,
            step_index: index,
            action: step.action.clone(),
            args: step.args.clone(),
            phase: phase as i32,
            skill_set_hash: skills.hash(),
            at_ms: sql_store::now_ms(),
            ..BuildKitEvent::default()
        }
    }
}

/// Vision's query for every object it sees.
fn locate_all() -> VisionQuery {
    VisionQuery {
        query: Some(Query::Locate(msg::Locate {
            target: None,
            region: None,
        })),
    }
}

/// What one kit's run has done so far.
#[derive(Debug, Default)]
struct Run {
    /// The actions executed and verified, recoveries included.
    done: Vec<PlanStep>,
    /// Recoveries made.
    recoveries: u32,
    /// The first failure (action, predicate, reason): usually the root cause.
    first_failure: Option<(Stage, String, String)>,
    /// The hash of the skill set the current plan was made with.
    planned_with: String,
}

/// One recovery of a kit: the kit, the step index it happens at, and its number.
#[derive(Clone, Copy)]
struct Attempt<'a> {
    job: &'a KitJob,
    index: u32,
    number: u32,
}

/// A kit failed at `stage` on `e`, with no predicate to name.
fn failed_outright(stage: Stage, e: impl std::fmt::Display) -> KitFailure {
    KitFailure::Failed {
        stage,
        predicate: String::new(),
        reason: e.to_string(),
    }
}
