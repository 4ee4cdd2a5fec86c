//! Miconic (IPC 2000, STRIPS): an elevator boards every passenger at their origin floor and lets
//! them off at their destination.

use super::rng::Rng;
use std::fmt::Write;

const DOMAIN: &str = "(define (domain miconic)
  (:requirements :strips :typing)
  (:types passenger floor)
  (:predicates (origin ?person - passenger ?floor - floor) (destin ?person - passenger ?floor - floor)
               (above ?floor1 - floor ?floor2 - floor) (boarded ?person - passenger)
               (served ?person - passenger) (lift-at ?floor - floor))
  (:action board
    :parameters (?f - floor ?p - passenger)
    :precondition (and (lift-at ?f) (origin ?p ?f))
    :effect (boarded ?p))
  (:action depart
    :parameters (?f - floor ?p - passenger)
    :precondition (and (lift-at ?f) (destin ?p ?f) (boarded ?p))
    :effect (and (not (boarded ?p)) (served ?p)))
  (:action up
    :parameters (?f1 - floor ?f2 - floor)
    :precondition (and (lift-at ?f1) (above ?f1 ?f2))
    :effect (and (lift-at ?f2) (not (lift-at ?f1))))
  (:action down
    :parameters (?f1 - floor ?f2 - floor)
    :precondition (and (lift-at ?f1) (above ?f2 ?f1))
    :effect (and (lift-at ?f2) (not (lift-at ?f1)))))
";

/// Domain and problem with `passengers` passengers over `passengers / 2 + 2` floors.
pub fn generate(passengers: usize, seed: u64) -> (String, String) {
    let mut rng = Rng::new(seed);
    let floors = passengers / 2 + 2;
    let mut p = format!("(define (problem miconic-{passengers})\n  (:domain miconic)\n  (:objects");
    for f in 0..floors {
        let _ = write!(p, " f{f}");
    }
    p.push_str(" - floor");
    for q in 1..=passengers {
        let _ = write!(p, " p{q}");
    }
    p.push_str(" - passenger)\n  (:init (lift-at f0)");
    for i in 0..floors {
        for j in i + 1..floors {
            let _ = write!(p, " (above f{i} f{j})");
        }
    }
    for q in 1..=passengers {
        let from = rng.below(floors);
        let to = (from + 1 + rng.below(floors - 1)) % floors;
        let _ = write!(p, "\n    (origin p{q} f{from}) (destin p{q} f{to})");
    }
    p.push_str(")\n  (:goal (and");
    for q in 1..=passengers {
        let _ = write!(p, " (served p{q})");
    }
    p.push_str(")))\n");
    (DOMAIN.to_string(), p)
}
