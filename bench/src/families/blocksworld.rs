//! Blocksworld (IPC 2000, 4 operators): random towers rearranged into other random towers.

use super::rng::Rng;
use std::fmt::Write;

const DOMAIN: &str = "(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up
    :parameters (?x)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x)))
  (:action put-down
    :parameters (?x)
    :precondition (holding ?x)
    :effect (and (not (holding ?x)) (clear ?x) (handempty) (ontable ?x)))
  (:action stack
    :parameters (?x ?y)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y)))
  (:action unstack
    :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x) (clear ?y) (not (clear ?x)) (not (handempty)) (not (on ?x ?y)))))
";

/// Random towers: each block goes on the table or on top of a random earlier tower.
fn towers(n: usize, rng: &mut Rng) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (1..=n).collect();
    rng.shuffle(&mut order);
    let mut towers: Vec<Vec<usize>> = Vec::new();
    for b in order {
        let k = rng.below(towers.len() + 1);
        match towers.get_mut(k) {
            Some(t) => t.push(b),
            None => towers.push(vec![b]),
        }
    }
    towers
}

fn describe(towers: &[Vec<usize>], out: &mut String, with_clear: bool) {
    for t in towers {
        let _ = write!(out, " (ontable b{})", t[0]);
        for w in t.windows(2) {
            let _ = write!(out, " (on b{} b{})", w[1], w[0]);
        }
        if with_clear {
            let _ = write!(out, " (clear b{})", t[t.len() - 1]);
        }
    }
}

/// Domain and problem with `blocks` blocks, random start and goal towers from `seed`.
pub fn generate(blocks: usize, seed: u64) -> (String, String) {
    let mut rng = Rng::new(seed);
    let (init, goal) = (towers(blocks, &mut rng), towers(blocks, &mut rng));
    let mut p = format!("(define (problem blocks-{blocks})\n  (:domain blocks)\n  (:objects");
    for b in 1..=blocks {
        let _ = write!(p, " b{b}");
    }
    p.push_str(")\n  (:init (handempty)");
    describe(&init, &mut p, true);
    p.push_str(")\n  (:goal (and");
    describe(&goal, &mut p, false);
    p.push_str(")))\n");
    (DOMAIN.to_string(), p)
}
