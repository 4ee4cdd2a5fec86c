//! Grounding: from lifted schemas to the ground [`Task`], instantiating only what a relaxed
//! reachability fixpoint can reach.
//!
//! Bindings are found by joining each schema's positive precondition atoms against the facts
//! reached so far (static facts come from the initial state), so the cross product of parameter
//! domains is never built; only parameters that occur in no positive atom are enumerated.
//!
//! The stages, as in Fast Downward's translator:
//! - `normalise`: conditions to disjunctive normal form, effects to literals;
//! - `reach`: the relaxed reachability fixpoint;
//! - `instantiate`: the reached actions, the goal and the initial state as a [`Task`].
//!
//! `lifted` holds the numbered lifted task they share.

mod instantiate;
mod lifted;
mod normalise;
mod reach;

use crate::ast::{Domain, Problem};
use crate::error::PlanError;
use crate::task::Task;

use lifted::{Grounder, LTerm, VarDom};

/// A binding's slot for a variable not bound yet.
const UNBOUND: u32 = u32::MAX;
/// A reachable ground action: schema index, variant index and the objects bound to the
/// schema's parameters.
type Reached = (u32, u32, Box<[u32]>);

/// Ground a domain and problem into a task.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<Task, PlanError> {
    let mut g = Grounder::new(domain, problem);
    let mut schemas = Vec::new();
    for a in &domain.actions {
        schemas.push(g.compile(a)?);
    }
    let found = g.reach(&schemas)?;
    g.build(problem, &schemas, &found)
}

/// The objects `args` name under binding `b`; `None` while one is unbound.
fn subst_args(args: &[LTerm], b: &[u32]) -> Option<Vec<u32>> {
    args.iter()
        .map(|t| match t {
            LTerm::Obj(o) => Some(*o),
            LTerm::Var(v) => b.get(*v as usize).copied().filter(|&x| x != UNBOUND),
        })
        .collect()
}

/// Call `f` for every assignment of `vars` (indices into `binding`) to their domains.
fn for_each_assignment(
    vars: &[u32],
    doms: &[VarDom],
    binding: &mut Vec<u32>,
    f: &mut dyn FnMut(&[u32]),
) {
    match vars.split_first() {
        None => f(binding),
        Some((&v, rest)) => {
            for &o in &doms[v as usize].list {
                binding[v as usize] = o;
                for_each_assignment(rest, doms, binding, f);
            }
            binding[v as usize] = UNBOUND;
        }
    }
}
