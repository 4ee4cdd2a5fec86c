//! The PDDL problem of an init and a goal workstation, derived as NIST's owl2pddl did.
//!
//! - Objects: every object of both files whose class is a type of the domain, and every SKU
//!   that a fact or fluent names.
//! - Init: the facts and fluents of the init file. Objects that exist only in the goal file
//!   (the kit to build) enter the init unplaced, with their kit tray: a kit is its tray plus the
//!   parts the plan puts in it, so the facts that tie the goal's tray to the kit are init facts.
//! - Goal: where each goal-only object is in the goal file — the facts that relate it and the
//!   object its primary location refers to (`kit-has-physicalLocation-refObject-lbwk`,
//!   `lbwk-has-kit`).
//! - Only predicates and functions the domain declares are emitted, so the same generator
//!   serves every domain that reuses NIST's names (see `facts` and `fluents` for the rules).

use std::collections::BTreeSet;

use super::ast::{Atom, Condition, Domain, Problem};
use super::facts::facts;
use super::fluents::fluents;
use super::world::{PlanObject, World};
use crate::workstation::{ObjectClass, Workstation};
use crate::xml::SourceLoc;

/// Why no problem can be generated.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ProblemError {
    /// The goal names a workstation other than the init's.
    #[error("{goal}: the goal is workstation `{goal_name}`, the init ({init}) is `{init_name}`")]
    DifferentWorkstations {
        /// The init file.
        init: String,
        /// Its workstation.
        init_name: String,
        /// The goal file.
        goal: String,
        /// Its workstation.
        goal_name: String,
    },
    /// An object of the goal has a class the init file gives another object of that name.
    #[error("{loc}: `{object}` is a {goal_class} in the goal but a {init_class} in the init")]
    ClassChanged {
        /// Where the goal defines it.
        loc: SourceLoc,
        /// The object.
        object: String,
        /// Its class in the init.
        init_class: String,
        /// Its class in the goal.
        goal_class: String,
    },
}

/// The problem of reaching `goal` from `init` in `domain`.
pub fn problem_from_workstations(
    init: &Workstation,
    goal: &Workstation,
    domain: &Domain,
) -> Result<Problem, ProblemError> {
    check_same_station(init, goal)?;
    let goal_world = World::of(goal);
    let fresh: BTreeSet<String> = goal_world
        .objects
        .keys()
        .filter(|n| !init.objects.contains_key(*n))
        .cloned()
        .collect();
    let init_world = init_world(init, &goal_world, &fresh);
    let goal_facts = facts(domain, &goal_world);
    let mut init_facts = facts(domain, &init_world);
    for f in goal_facts
        .iter()
        .filter(|f| ties_tray_to_fresh(f, &goal_world, &fresh))
    {
        if !init_facts.contains(f) {
            init_facts.push(f.clone());
        }
    }
    let goals: Vec<Condition> = goal_facts
        .iter()
        .filter(|f| places_fresh(f, &goal_world, &fresh) && !init_facts.contains(f))
        .map(|f| Condition::Atom(f.clone()))
        .collect();
    let numeric_init = fluents(domain, &init_world);
    Ok(Problem {
        name: format!("{}-problem", domain.name.trim_end_matches("-domain")),
        domain: domain.name.clone(),
        objects: objects(domain, &init_world, &init_facts, &numeric_init, &goals),
        init: init_facts,
        numeric_init,
        goal: goals,
    })
}

fn check_same_station(init: &Workstation, goal: &Workstation) -> Result<(), ProblemError> {
    if init.name != goal.name {
        return Err(ProblemError::DifferentWorkstations {
            init: init.source.clone(),
            init_name: init.name.clone(),
            goal: goal.source.clone(),
            goal_name: goal.name.clone(),
        });
    }
    for g in goal.objects.values() {
        if let Some(i) = init.objects.get(&g.name)
            && i.class != g.class
        {
            return Err(ProblemError::ClassChanged {
                loc: g.loc.clone(),
                object: g.name.clone(),
                init_class: i.class.type_name().to_string(),
                goal_class: g.class.type_name().to_string(),
            });
        }
    }
    Ok(())
}

/// The init file's world plus the goal-only objects, not placed anywhere yet.
fn init_world(init: &Workstation, goal: &World, fresh: &BTreeSet<String>) -> World {
    let mut world = World::of(init);
    for name in fresh {
        let mut obj: PlanObject = goal.objects[name].clone();
        obj.located_in = None;
        world.objects.insert(name.clone(), obj);
    }
    for (n, d) in &goal.designs {
        world.designs.entry(n.clone()).or_insert_with(|| d.clone());
    }
    world
}

/// A fact relating a goal-only object and a kit tray located in it.
fn ties_tray_to_fresh(f: &Atom, goal: &World, fresh: &BTreeSet<String>) -> bool {
    f.args.len() == 2
        && f.args.iter().any(|a| {
            let Some(o) = goal.objects.get(a) else {
                return false;
            };
            o.class == ObjectClass::KitTray
                && o.located_in
                    .as_ref()
                    .is_some_and(|r| fresh.contains(r) && f.args.contains(r))
        })
}

/// A fact relating a goal-only object and the object it is located in.
fn places_fresh(f: &Atom, goal: &World, fresh: &BTreeSet<String>) -> bool {
    f.args.len() == 2
        && f.args.iter().any(|a| {
            fresh.contains(a)
                && goal.objects[a]
                    .located_in
                    .as_ref()
                    .is_some_and(|r| f.args.contains(r))
        })
}

fn objects(
    domain: &Domain,
    world: &World,
    init: &[Atom],
    numeric: &[(Atom, f64)],
    goals: &[Condition],
) -> Vec<(String, String)> {
    let declared = |t: &str| domain.types.iter().any(|(n, _)| n == t);
    let mut out: Vec<(String, String)> = world
        .objects
        .values()
        .filter(|o| declared(o.class.type_name()))
        .map(|o| (o.name.clone(), o.class.type_name().to_string()))
        .collect();
    let goal_atoms = goals.iter().filter_map(|g| match g {
        Condition::Atom(a) => Some(a),
        _ => None,
    });
    let named: BTreeSet<&String> = init
        .iter()
        .chain(numeric.iter().map(|(a, _)| a))
        .chain(goal_atoms)
        .flat_map(|a| &a.args)
        .collect();
    if declared("StockKeepingUnit") {
        for sku in world.skus.keys().filter(|s| named.contains(s)) {
            out.push((sku.clone(), "StockKeepingUnit".to_string()));
        }
    }
    out
}
