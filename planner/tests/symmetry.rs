//! Pruning of interchangeable objects keeps completeness: when one part differs from the others
//! (in the state or in the goal) the search still finds the plan that needs exactly that part,
//! and pruning keeps plan lengths.

mod common;

use common::*;
use planner::symmetry::Symmetry;
use planner::{Outcome, SearchOptions};

/// Parts taken from a tray and put into a slot; `put` needs a part that passed inspection.
/// `inspect` is left out when a test wants `good` static.
const DOMAIN: &str = "(define (domain pick)
  (:requirements :strips :typing)
  (:types part slot)
  (:predicates (in-tray ?p - part) (held ?p - part) (hand-empty) (good ?p - part)
               (in-slot ?p - part ?s - slot) (filled ?s - slot) (open ?s - slot))
  (:action take :parameters (?p - part)
    :precondition (and (in-tray ?p) (hand-empty))
    :effect (and (held ?p) (not (in-tray ?p)) (not (hand-empty))))
  (:action drop :parameters (?p - part)
    :precondition (held ?p)
    :effect (and (in-tray ?p) (hand-empty) (not (held ?p))))
  INSPECT
  (:action put :parameters (?p - part ?s - slot)
    :precondition (and (held ?p) (good ?p) (open ?s))
    :effect (and (in-slot ?p ?s) (filled ?s) (hand-empty) (not (held ?p)) (not (open ?s)))))";

fn problem(init_extra: &str, goal: &str) -> String {
    format!(
        "(define (problem p) (:domain pick)
  (:objects p1 p2 p3 p4 p5 p6 - part s1 - slot)
  (:init (hand-empty) (open s1) (in-tray p1) (in-tray p2) (in-tray p3) (in-tray p4)
         (in-tray p5) (in-tray p6) {init_extra})
  (:goal {goal}))"
    )
}

/// The domain, with `(inspect ?p)` making a held part good when `inspect`.
fn domain(inspect: bool) -> String {
    let action = "(:action inspect :parameters (?p - part)
    :precondition (held ?p) :effect (good ?p))";
    DOMAIN.replace("INSPECT", if inspect { action } else { "" })
}

fn solve(domain: &str, problem: &str, symmetry: bool) -> (planner::Plan, u64) {
    solve_with(domain, problem, symmetry, false)
}

fn solve_with(domain: &str, problem: &str, symmetry: bool, optimal: bool) -> (planner::Plan, u64) {
    let (d, p) = load_text(domain, problem);
    let opts = SearchOptions {
        symmetry,
        optimal,
        ..Default::default()
    };
    match planner::solve_with_stats(&d, &p, &opts).unwrap() {
        (Outcome::Plan(plan), stats) => (plan, stats.search.stored),
        (other, _) => panic!("symmetry {symmetry}: expected a plan, got {other:?}"),
    }
}

fn assert_plan_uses_only(domain: &str, problem: &str, part: &str) {
    let (with, _) = solve(domain, problem, true);
    let (without, _) = solve(domain, problem, false);
    assert_eq!(with.len(), without.len(), "pruning changed the plan length");
    assert!(
        with.steps.iter().all(|s| s.args.iter().any(|a| a == part)),
        "the plan must handle only {part}:\n{}",
        with.to_ipc()
    );
    let f = files(domain, problem);
    val_verdict(&f.domain, &f.problem, &with).expect("VAL accepts the plan");
}

#[test]
fn the_only_good_part_is_found_among_interchangeable_ones() {
    // Only p5 passed inspection and none can be inspected: the only plans put p5.
    let domain = domain(false);
    let problem = problem("(good p5)", "(filled s1)");
    let (d, p) = load_text(&domain, &problem);
    let task = planner::ground::ground(&d, &p).unwrap();
    let sym = Symmetry::new(&task).expect("the other parts are interchangeable");
    assert_eq!(sym.members(), 5, "p5 is not in the class of the others");
    assert_plan_uses_only(&domain, &problem, "p5");
}

#[test]
fn a_part_only_the_state_tells_apart_is_kept_and_plans_stay_optimal() {
    // Any part can be inspected, but p5 starts good: the shortest plan (take, put) needs p5.
    let domain = domain(true);
    let problem = problem("(good p5)", "(filled s1)");
    let (d, p) = load_text(&domain, &problem);
    let task = planner::ground::ground(&d, &p).unwrap();
    let sym = Symmetry::new(&task).expect("the parts are interchangeable in the task");
    assert_eq!(sym.members(), 6, "only the state tells p5 apart");
    for optimal in [true, false] {
        let (with, _) = solve_with(&domain, &problem, true, optimal);
        let (without, _) = solve_with(&domain, &problem, false, optimal);
        assert_eq!(with.len(), without.len(), "optimal {optimal}");
    }
    let (best, _) = solve_with(&domain, &problem, true, true);
    assert_eq!(best.len(), 2, "{}", best.to_ipc());
    assert!(best.steps.iter().all(|s| s.args[0] == "p5"));
}

#[test]
fn a_part_the_goal_names_is_not_pruned() {
    // Every part is good, but the goal wants p4 in the slot.
    let problem = problem(
        "(good p1) (good p2) (good p3) (good p4) (good p5) (good p6)",
        "(in-slot p4 s1)",
    );
    assert_plan_uses_only(&domain(false), &problem, "p4");
}

/// Two slots but one part: unsolvable, though not in the relaxation (a relaxed part stays
/// held after it is put), so the search must exhaust the reachable states.
const TWO_SLOTS_ONE_GOOD: &str = "(define (problem p) (:domain pick)
  (:objects p1 - part s1 s2 s3 s4 s5 - slot)
  (:init (hand-empty) (open s1) (open s2) (open s3) (open s4) (open s5) (in-tray p1))
  (:goal (and (filled s1) (filled s2))))";

#[test]
fn an_exhausted_pruned_space_still_proves_unsolvability_and_is_smaller() {
    let domain = domain(true);
    let (d, p) = load_text(&domain, TWO_SLOTS_ONE_GOOD);
    let task = planner::ground::ground(&d, &p).unwrap();
    let sym = Symmetry::new(&task).expect("the slots are interchangeable");
    // s1 and s2 (the goal names them) apart from s3..s5.
    assert_eq!(sym.members(), 5);
    let mut stored = Vec::new();
    for symmetry in [true, false] {
        let opts = SearchOptions {
            symmetry,
            ..Default::default()
        };
        match planner::solve_with_stats(&d, &p, &opts).unwrap() {
            (Outcome::Unsolvable(why), stats) => {
                assert!(why.contains("explored all"), "{why}");
                stored.push(stats.search.stored);
            }
            (other, _) => panic!("symmetry {symmetry}: expected unsolvable, got {other:?}"),
        }
    }
    assert!(
        stored[0] < stored[1],
        "{} states with pruning, {} without",
        stored[0],
        stored[1]
    );
}
