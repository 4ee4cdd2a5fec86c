//! PDDL parser, grounding, heuristic search, plan validation and external-planner adapters.
//!
//! ```no_run
//! let d = planner::parse_domain("d.pddl", &std::fs::read_to_string("d.pddl").unwrap()).unwrap();
//! let p = planner::parse_problem("p.pddl", &std::fs::read_to_string("p.pddl").unwrap(), &d).unwrap();
//! match planner::solve(&d, &p, &planner::SearchOptions::default()).unwrap() {
//!     planner::Outcome::Plan(plan) => print!("{}", plan.to_ipc()),
//!     other => eprintln!("{other:?}"),
//! }
//! ```

pub mod ast;
pub mod error;
pub mod external;
pub mod ground;
pub mod heuristic;
pub mod landmarks;
mod lazy;
pub mod lexer;
pub mod parser;
pub mod plan_format;
pub mod search;
pub mod state;
pub mod symmetry;
pub mod task;
pub mod validate;

pub use ast::{Domain, Problem};
pub use error::PlanError;
pub use parser::{parse_domain, parse_problem};
pub use plan_format::{Plan, Step};
pub use search::{SearchOptions, SearchStats};
pub use validate::{Failure, ValidationReport, validate};

/// How solving ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A plan reaching the goal.
    Plan(Plan),
    /// Proven unsolvable, with the reason.
    Unsolvable(String),
    /// A limit ran out before a plan was found or unsolvability proven.
    Timeout(String),
}

/// Figures of one [`solve_with_stats`] call.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolveStats {
    /// Ground facts.
    pub facts: usize,
    /// Ground actions.
    pub actions: usize,
    /// Search counters.
    pub search: SearchStats,
    /// Time spent grounding.
    pub ground_time: std::time::Duration,
    /// Time spent searching.
    pub search_time: std::time::Duration,
}

/// Ground and solve a problem with the built-in planner.
pub fn solve(
    domain: &Domain,
    problem: &Problem,
    opts: &SearchOptions,
) -> Result<Outcome, PlanError> {
    Ok(solve_with_stats(domain, problem, opts)?.0)
}

/// [`solve`], also returning grounding and search figures.
pub fn solve_with_stats(
    domain: &Domain,
    problem: &Problem,
    opts: &SearchOptions,
) -> Result<(Outcome, SolveStats), PlanError> {
    let t0 = std::time::Instant::now();
    let task = ground::ground(domain, problem)?;
    let ground_time = t0.elapsed();
    let mut rest = opts.clone();
    rest.timeout = opts.timeout.map(|t| t.saturating_sub(ground_time));
    let t1 = std::time::Instant::now();
    let (raw, search) = search::search(&task, &rest);
    let stats = SolveStats {
        facts: task.facts.len(),
        actions: task.actions.len(),
        search,
        ground_time,
        search_time: t1.elapsed(),
    };
    let outcome = match raw {
        search::RawOutcome::Plan(ids) => {
            let mut cost = 0.0;
            let mut steps = Vec::new();
            for id in ids {
                let a = &task.actions[id as usize];
                if a.synthetic {
                    continue;
                }
                cost += a.cost;
                steps.push(Step {
                    name: a.schema.clone(),
                    args: a.args.clone(),
                    line: 0,
                });
            }
            Outcome::Plan(Plan {
                steps,
                cost: Some(cost),
            })
        }
        search::RawOutcome::Unsolvable(why) => Outcome::Unsolvable(why),
        search::RawOutcome::Timeout(why) => Outcome::Timeout(why),
    };
    Ok((outcome, stats))
}
