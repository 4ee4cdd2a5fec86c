//! Answering plan requests: a plan from the library when one fits, else one found by the
//! planner and stored.
//!
//! - **Goal.** The request names a kit design; the goal is the registered workstation (from
//!   `--ontology DIR`) of the same station that holds a finished `Kit` of that design
//!   (`DesignName`), e.g. NIST's `kittingInstancesGoal1.xml` for `kit_design_a2b1c1`.
//! - **Problem.** From the cell's workstation: `problem_from_workstations(init, goal, domain)`
//!   plus the skill set's `initial_fluents()`. From facts: the same problem built from the
//!   station's registered start workstation, with its init replaced by the cell's facts.
//! - **Library key.** (design, state hash, skill-set hash), where the state hash is SHA-256 of
//!   the problem's PDDL text. A skill change changes the skill-set hash, so a plan made with
//!   an older skill is never served for the new set: that is the invalidation. Rows of older
//!   sets are kept, for cells still on them and for rollbacks.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use ontology::pddl::ast::{Atom, Problem};
use ontology::workstation::Workstation;
use ontology::{pddl, workstation};
use sha2::{Digest, Sha256};
use wire::msg;

use crate::plan_jobs::PlanJobs;
use crate::store::{Store, StoredPlan};
use kb_client::Catalog;
use kb_client::VersionedSet;
use kb_client::catalog::has_kit_of;

/// A registered workstation file, parsed.
#[derive(Debug, Clone)]
pub struct Registered {
    /// The name it is stored under (the file stem).
    pub name: String,
    /// The parsed workstation.
    pub workstation: Workstation,
}

/// Why no plan can be given; the text goes into `PlanReply.error`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlanFailure {
    /// The request carries neither a workstation nor facts.
    #[error("the request gives no state: send workstation_xml or facts")]
    NoState,
    /// The cell's workstation does not load.
    #[error("the cell's workstation does not load: {0}")]
    BadWorkstation(String),
    /// No registered workstation holds a finished kit of the design.
    #[error("no registered workstation of station `{station}` holds a kit of design `{design}`")]
    NoGoal {
        /// The design.
        design: String,
        /// The station ("any" for a facts request).
        station: String,
    },
    /// No registered start workstation to take the objects of a facts request from.
    #[error("no registered start workstation of station `{0}` to take the objects from")]
    NoBase(String),
    /// The problem could not be generated.
    #[error("cannot generate the problem: {0}")]
    Problem(String),
    /// The skill set named by the request is unknown to kb-store.
    #[error("unknown skill set {0}: the cell's skills are not ones kb-store has served")]
    UnknownSkillSet(String),
    /// The planner failed, found the problem unsolvable, or ran out of time.
    #[error("planner: {0}")]
    Planner(String),
    /// The store failed.
    #[error("store: {0}")]
    Store(String),
    /// Every planner slot is taken and the queue before them is full.
    #[error("busy: {running} plan jobs running, {waiting} waiting; try again")]
    Busy {
        /// Plan jobs running.
        running: usize,
        /// Plan requests waiting for a slot.
        waiting: usize,
    },
    /// The asker stopped waiting (its deadline passed) before a plan was found.
    #[error("gave up {0}: the asker has stopped waiting")]
    Gone(&'static str),
}

/// Every workstation of `catalog` as the plan library takes them.
pub fn registered(catalog: &Catalog) -> Vec<Registered> {
    catalog
        .workstations
        .iter()
        .map(|(name, ws)| Registered {
            name: name.clone(),
            workstation: (**ws).clone(),
        })
        .collect()
}

/// The goal workstation for `design` at `station` (any station when `None`).
fn goal_for<'a>(
    registered: &'a [Registered],
    design: &str,
    station: Option<&str>,
) -> Result<&'a Workstation, PlanFailure> {
    registered
        .iter()
        .map(|r| &r.workstation)
        .find(|w| station.is_none_or(|s| w.name == s) && has_kit_of(w, design))
        .ok_or_else(|| PlanFailure::NoGoal {
            design: design.to_string(),
            station: station.unwrap_or("any").to_string(),
        })
}

fn fact_atoms(facts: &msg::StateFacts) -> (Vec<Atom>, Vec<(Atom, f64)>) {
    let init = facts
        .facts
        .iter()
        .map(|f| Atom {
            name: f.predicate.clone(),
            args: f.args.clone(),
        })
        .collect();
    let numeric = facts
        .functions
        .iter()
        .map(|f| {
            let atom = Atom {
                name: f.function.clone(),
                args: f.args.clone(),
            };
            (atom, f.value)
        })
        .collect();
    (init, numeric)
}

/// Add the skill set's initial fluents that the state does not already give.
fn add_skill_fluents(problem: &mut Problem, skills: &VersionedSet) {
    for (atom, value) in skills.set.initial_fluents() {
        if !problem.numeric_init.iter().any(|(a, _)| a == &atom) {
            problem.numeric_init.push((atom, value));
        }
    }
}

/// The PDDL problem a request asks to solve under `skills`.
pub fn problem_for(
    request: &msg::PlanRequest,
    registered: &[Registered],
    skills: &VersionedSet,
) -> Result<Problem, PlanFailure> {
    let domain = skills.set.pddl_domain();
    let design = request.kit_design.as_str();
    let problem_err = |e: pddl::ProblemError| PlanFailure::Problem(e.to_string());
    let mut problem = match &request.state {
        None => return Err(PlanFailure::NoState),
        Some(msg::plan_request::State::WorkstationXml(xml)) => {
            let label = format!("cell {} workstation", request.cell);
            let init = workstation::load_str(&label, xml)
                .map_err(|e| PlanFailure::BadWorkstation(e.to_string()))?;
            let goal = goal_for(registered, design, Some(&init.name))?;
            pddl::problem_from_workstations(&init, goal, &domain).map_err(problem_err)?
        }
        Some(msg::plan_request::State::Facts(facts)) => {
            let goal = goal_for(registered, design, None)?;
            let base = registered
                .iter()
                .map(|r| &r.workstation)
                .find(|w| w.name == goal.name && !has_kit_of(w, design))
                .ok_or_else(|| PlanFailure::NoBase(goal.name.clone()))?;
            let mut p =
                pddl::problem_from_workstations(base, goal, &domain).map_err(problem_err)?;
            (p.init, p.numeric_init) = fact_atoms(facts);
            p
        }
    };
    add_skill_fluents(&mut problem, skills);
    // The name would otherwise carry the cell's file label into the state hash.
    problem.name = format!("plan-{design}");
    Ok(problem)
}

/// SHA-256 of the problem's PDDL text: the library's state key.
pub fn state_hash(problem: &Problem) -> String {
    hex::encode(Sha256::digest(problem.to_string().as_bytes()))
}

/// Solve with the built-in planner (blocking: call from `spawn_blocking`); the search stops
/// early once `cancel` is set.
pub fn solve(
    skills: &VersionedSet,
    problem: &Problem,
    timeout: Duration,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<StoredPlan, PlanFailure> {
    let domain_text = skills.set.pddl_domain().to_string();
    let problem_text = problem.to_string();
    let planner_err = |e: planner::PlanError| PlanFailure::Planner(e.to_string());
    let domain = planner::parse_domain("kb-store domain", &domain_text).map_err(planner_err)?;
    let parsed =
        planner::parse_problem("kb-store problem", &problem_text, &domain).map_err(planner_err)?;
    let options = planner::SearchOptions {
        timeout: Some(timeout),
        cancel,
        ..Default::default()
    };
    let started = Instant::now();
    match planner::solve(&domain, &parsed, &options).map_err(planner_err)? {
        planner::Outcome::Plan(plan) => Ok(StoredPlan {
            steps: plan
                .steps
                .into_iter()
                .map(|s| std::iter::once(s.name).chain(s.args).collect())
                .collect(),
            planner_us: u64::try_from(started.elapsed().as_micros()).unwrap_or(u64::MAX),
        }),
        planner::Outcome::Unsolvable(why) => {
            Err(PlanFailure::Planner(format!("unsolvable: {why}")))
        }
        planner::Outcome::Timeout(why) => Err(PlanFailure::Planner(format!("gave up: {why}"))),
    }
}

/// The reply carrying a plan.
pub fn reply_with(
    design: &str,
    set_hash: &str,
    plan: &StoredPlan,
    from_library: bool,
) -> msg::PlanReply {
    msg::PlanReply {
        kit_design: design.to_string(),
        steps: plan
            .steps
            .iter()
            .enumerate()
            .map(|(i, s)| msg::PlanStep {
                index: u32::try_from(i).unwrap_or(u32::MAX),
                action: s.first().cloned().unwrap_or_default(),
                args: s.iter().skip(1).cloned().collect(),
            })
            .collect(),
        from_library,
        planner_time_us: plan.planner_us,
        skill_set_hash: set_hash.to_string(),
        error: String::new(),
    }
}

/// The reply carrying why there is no plan.
pub fn reply_error(design: &str, set_hash: &str, failure: &PlanFailure) -> msg::PlanReply {
    msg::PlanReply {
        kit_design: design.to_string(),
        skill_set_hash: set_hash.to_string(),
        error: failure.to_string(),
        ..Default::default()
    }
}

/// How a plan the library lacks is searched for: in a slot of `jobs`, for at most `timeout`,
/// and no longer than `deadline`, when the asker stops waiting.
pub struct Search<'a> {
    /// The planner's slots.
    pub jobs: &'a PlanJobs,
    /// kb-store's plan timeout.
    pub timeout: Duration,
    /// When the asker stops waiting.
    pub deadline: tokio::time::Instant,
}

/// Find or make the plan for a request under `skills`, storing a new one in the library.
pub async fn plan(
    store: &Store,
    registered: Arc<Vec<Registered>>,
    skills: Arc<VersionedSet>,
    request: msg::PlanRequest,
    search: Search<'_>,
) -> Result<(StoredPlan, bool), PlanFailure> {
    let problem = problem_for(&request, &registered, &skills)?;
    let state = state_hash(&problem);
    let design = request.kit_design.as_str();
    let store_err = |e: crate::error::StoreError| PlanFailure::Store(e.to_string());
    if let Some(found) = store
        .plan(design, &state, &skills.hash)
        .await
        .map_err(store_err)?
    {
        return Ok((found, true));
    }
    let for_planner = Arc::clone(&skills);
    let timeout = search.timeout;
    let made = search
        .jobs
        .run(search.deadline, move |cancel| {
            solve(&for_planner, &problem, timeout, Some(cancel))
        })
        .await??;
    store
        .put_plan(design, &state, &skills.hash, &made)
        .await
        .map_err(store_err)?;
    Ok((made, false))
}
