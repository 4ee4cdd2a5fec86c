//! Depots (IPC 2002, STRIPS): hoists stack crates on pallets at depots and distributors, trucks
//! carry crates between them; random start and goal stacks.

use super::rng::Rng;
use std::fmt::Write;

const DOMAIN: &str = "(define (domain depot)
  (:requirements :strips :typing)
  (:types place locatable - object
          depot distributor - place
          truck hoist surface - locatable
          pallet crate - surface)
  (:predicates (at ?x - locatable ?y - place) (on ?x - crate ?y - surface) (in ?x - crate ?y - truck)
               (lifting ?x - hoist ?y - crate) (available ?x - hoist) (clear ?x - surface))
  (:action drive
    :parameters (?x - truck ?y - place ?z - place)
    :precondition (and (at ?x ?y))
    :effect (and (not (at ?x ?y)) (at ?x ?z)))
  (:action lift
    :parameters (?x - hoist ?y - crate ?z - surface ?p - place)
    :precondition (and (at ?x ?p) (available ?x) (at ?y ?p) (on ?y ?z) (clear ?y))
    :effect (and (not (at ?y ?p)) (lifting ?x ?y) (not (clear ?y)) (not (available ?x)) (clear ?z) (not (on ?y ?z))))
  (:action drop
    :parameters (?x - hoist ?y - crate ?z - surface ?p - place)
    :precondition (and (at ?x ?p) (at ?z ?p) (clear ?z) (lifting ?x ?y))
    :effect (and (available ?x) (not (lifting ?x ?y)) (at ?y ?p) (not (clear ?z)) (clear ?y) (on ?y ?z)))
  (:action load
    :parameters (?x - hoist ?y - crate ?z - truck ?p - place)
    :precondition (and (at ?x ?p) (at ?z ?p) (lifting ?x ?y))
    :effect (and (not (lifting ?x ?y)) (in ?y ?z) (available ?x)))
  (:action unload
    :parameters (?x - hoist ?y - crate ?z - truck ?p - place)
    :precondition (and (at ?x ?p) (at ?z ?p) (available ?x) (in ?y ?z))
    :effect (and (not (in ?y ?z)) (not (available ?x)) (lifting ?x ?y))))
";

/// Random stacks of `crates` over `pallets`: each entry is a pallet's crates, bottom first.
fn stacks(crates: &[usize], pallets: usize, rng: &mut Rng) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); pallets];
    for &c in crates {
        out[rng.below(pallets)].push(c);
    }
    out
}

fn describe(stacks: &[Vec<usize>], out: &mut String) {
    for (p, s) in stacks.iter().enumerate() {
        let mut below = format!("pallet{p}");
        for &c in s {
            let _ = write!(out, " (on crate{c} {below})");
            below = format!("crate{c}");
        }
    }
}

/// Domain and problem with `crates` crates; places, pallets and trucks grow with it.
pub fn generate(crates: usize, seed: u64) -> (String, String) {
    let mut rng = Rng::new(seed);
    let (depots, distributors) = (1 + crates / 10, 1 + crates / 10);
    let places = depots + distributors;
    let pallets = places + crates / 10;
    let trucks = 2 + crates / 20;
    let place = |i: usize| {
        if i < depots {
            format!("depot{i}")
        } else {
            format!("distributor{}", i - depots)
        }
    };
    let at_of_pallet: Vec<usize> = (0..pallets)
        .map(|p| if p < places { p } else { rng.below(places) })
        .collect();
    let mut p = format!("(define (problem depot-{crates})\n  (:domain depot)\n  (:objects");
    for i in 0..depots {
        let _ = write!(p, " depot{i}");
    }
    p.push_str(" - depot");
    for i in 0..distributors {
        let _ = write!(p, " distributor{i}");
    }
    p.push_str(" - distributor");
    for i in 0..trucks {
        let _ = write!(p, " truck{i}");
    }
    p.push_str(" - truck");
    for i in 0..pallets {
        let _ = write!(p, " pallet{i}");
    }
    p.push_str(" - pallet");
    for i in 0..crates {
        let _ = write!(p, " crate{i}");
    }
    p.push_str(" - crate");
    for i in 0..places {
        let _ = write!(p, " hoist{i}");
    }
    p.push_str(" - hoist)\n  (:init");
    for (i, &at) in at_of_pallet.iter().enumerate() {
        let _ = write!(p, " (at pallet{i} {})", place(at));
    }
    for i in 0..trucks {
        let _ = write!(p, " (at truck{i} {})", place(rng.below(places)));
    }
    for i in 0..places {
        let _ = write!(p, " (at hoist{i} {}) (available hoist{i})", place(i));
    }
    let all: Vec<usize> = (0..crates).collect();
    let init = stacks(&all, pallets, &mut rng);
    describe(&init, &mut p);
    for (pi, s) in init.iter().enumerate() {
        for &c in s {
            let _ = write!(p, " (at crate{c} {})", place(at_of_pallet[pi]));
        }
        match s.last() {
            Some(c) => {
                let _ = write!(p, " (clear crate{c})");
            }
            None => {
                let _ = write!(p, " (clear pallet{pi})");
            }
        }
    }
    let mut goal_crates = all.clone();
    rng.shuffle(&mut goal_crates);
    goal_crates.truncate(crates.div_ceil(2).max(1));
    p.push_str(")\n  (:goal (and");
    describe(&stacks(&goal_crates, pallets, &mut rng), &mut p);
    p.push_str(")))\n");
    (DOMAIN.to_string(), p)
}
