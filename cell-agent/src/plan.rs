//! Plans for BuildKit: the kit's PDDL problem (from the init and goal workstations, or from
//! the sensed state when replanning) solved by kitfleet's planner in process.

use std::collections::BTreeSet;
use std::time::Duration;

use ontology::pddl::ast::{Atom, Problem};
use ontology::skill::{Definition, SkillSet};
use ontology::workstation::Workstation;

/// One action of a plan, ground.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanStep {
    /// The action's name.
    pub action: String,
    /// Its object arguments.
    pub args: Vec<String>,
}

impl std::fmt::Display for PlanStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({} {})", self.action, self.args.join(" "))
    }
}

/// Why no plan came.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The problem could not be generated.
    #[error("generating the problem: {0}")]
    Problem(String),
    /// The planner could not read what was generated.
    #[error("planner input: {0}")]
    Input(String),
    /// Proven unsolvable.
    #[error("unsolvable: {0}")]
    Unsolvable(String),
    /// The planner ran out of time.
    #[error("planner timed out: {0}")]
    Timeout(String),
}

/// The kit's problem from its workstations, with the skill-state fluents added.
pub fn problem(
    skills: &SkillSet,
    init: &Workstation,
    goal: &Workstation,
) -> Result<Problem, PlanError> {
    let domain = skills.pddl_domain();
    let mut p = ontology::pddl::problem_from_workstations(init, goal, &domain)
        .map_err(|e| PlanError::Problem(e.to_string()))?;
    p.numeric_init.extend(skills.initial_fluents());
    Ok(p)
}

/// Solve a problem with the skill set's domain.
pub fn solve(
    skills: &SkillSet,
    problem: &Problem,
    timeout: Duration,
) -> Result<Vec<PlanStep>, PlanError> {
    let domain_text = skills.pddl_domain().to_string();
    let problem_text = problem.to_string();
    let d = planner::parse_domain("domain.pddl", &domain_text)
        .map_err(|e| PlanError::Input(e.to_string()))?;
    let p = planner::parse_problem("problem.pddl", &problem_text, &d)
        .map_err(|e| PlanError::Input(e.to_string()))?;
    let opts = planner::SearchOptions {
        timeout: Some(timeout),
        ..planner::SearchOptions::default()
    };
    match planner::solve(&d, &p, &opts).map_err(|e| PlanError::Input(e.to_string()))? {
        planner::Outcome::Plan(plan) => Ok(plan
            .steps
            .into_iter()
            .map(|s| PlanStep {
                action: canonical_action(skills, &s.name),
                args: s.args,
            })
            .collect()),
        planner::Outcome::Unsolvable(why) => Err(PlanError::Unsolvable(why)),
        planner::Outcome::Timeout(why) => Err(PlanError::Timeout(why)),
    }
}

/// The skill set's spelling of an action a planner wrote (PDDL names are case-insensitive,
/// and PDDL planners, ours and kb-store's included, write them in lower case).
pub fn canonical_action(skills: &SkillSet, name: &str) -> String {
    let robot = skills.robot_actions().map(|a| &a.action.name);
    let vision = skills.vision_actions().map(|a| &a.action.name);
    robot
        .chain(vision)
        .find(|n| n.eq_ignore_ascii_case(name))
        .cloned()
        .unwrap_or_else(|| name.to_string())
}

/// Whether the execution world model records a predicate's facts (as bookkeeping, or beside
/// what is sensed): its definition uses `WorldModel`.
pub fn is_bookkeeping(skills: &SkillSet, predicate: &str) -> bool {
    skills
        .predicate(predicate)
        .is_some_and(|p| records(&p.definition))
}

/// Whether a definition reads the world model's facts.
fn records(d: &Definition) -> bool {
    match d {
        Definition::WorldModel(_) => true,
        Definition::And(all) | Definition::Or(all) => all.iter().any(records),
        Definition::Not(inner) => records(inner),
        Definition::Relation(_) | Definition::Bound { .. } => false,
    }
}

/// Goal atoms naming `old` rewritten to name `new` (a part of the same SKU taking the place
/// of one set aside).
pub fn substitute(goal: &mut Problem, old: &str, new: &str) {
    for c in &mut goal.goal {
        rename_condition(c, old, new);
    }
}

fn rename_condition(c: &mut ontology::pddl::ast::Condition, old: &str, new: &str) {
    use ontology::pddl::ast::Condition as C;
    match c {
        C::Atom(a) | C::Not(a) => rename(a, old, new),
        _ => {}
    }
}

fn rename(a: &mut Atom, old: &str, new: &str) {
    for x in &mut a.args {
        if x == old {
            *x = new.to_string();
        }
    }
}

/// The goal's conditions as PDDL text, for failures that name it.
pub fn goal_text(problem: &Problem) -> String {
    let parts: Vec<String> = problem.goal.iter().map(ToString::to_string).collect();
    parts.join(" ")
}

/// The objects the goal names.
pub fn goal_objects(problem: &Problem) -> BTreeSet<String> {
    use ontology::pddl::ast::Condition as C;
    let mut out = BTreeSet::new();
    for c in &problem.goal {
        if let C::Atom(a) | C::Not(a) = c {
            out.extend(a.args.iter().cloned());
        }
    }
    out
}
