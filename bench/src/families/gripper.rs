//! Gripper (IPC 1998): a robot with two grippers carries every ball from room A to room B.

use std::fmt::Write;

const DOMAIN: &str = "(define (domain gripper-strips)
  (:predicates (room ?r) (ball ?b) (gripper ?g) (at-robby ?r) (at ?b ?r) (free ?g) (carry ?o ?g))
  (:action move
    :parameters (?from ?to)
    :precondition (and (room ?from) (room ?to) (at-robby ?from))
    :effect (and (at-robby ?to) (not (at-robby ?from))))
  (:action pick
    :parameters (?obj ?room ?gripper)
    :precondition (and (ball ?obj) (room ?room) (gripper ?gripper) (at ?obj ?room) (at-robby ?room) (free ?gripper))
    :effect (and (carry ?obj ?gripper) (not (at ?obj ?room)) (not (free ?gripper))))
  (:action drop
    :parameters (?obj ?room ?gripper)
    :precondition (and (ball ?obj) (room ?room) (gripper ?gripper) (carry ?obj ?gripper) (at-robby ?room))
    :effect (and (at ?obj ?room) (free ?gripper) (not (carry ?obj ?gripper)))))
";

/// Domain and problem with `balls` balls.
pub fn generate(balls: usize) -> (String, String) {
    let mut p = format!(
        "(define (problem gripper-{balls})\n  (:domain gripper-strips)\n  (:objects rooma roomb left right"
    );
    for b in 1..=balls {
        let _ = write!(p, " ball{b}");
    }
    p.push_str(")\n  (:init (room rooma) (room roomb) (gripper left) (gripper right) (at-robby rooma) (free left) (free right)");
    for b in 1..=balls {
        let _ = write!(p, "\n    (ball ball{b}) (at ball{b} rooma)");
    }
    p.push_str(")\n  (:goal (and");
    for b in 1..=balls {
        let _ = write!(p, " (at ball{b} roomb)");
    }
    p.push_str(")))\n");
    (DOMAIN.to_string(), p)
}
