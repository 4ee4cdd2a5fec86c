//! Logistics (IPC 2000, typed STRIPS): packages moved between locations by trucks within a city
//! and by airplanes between airports.

use super::rng::Rng;
use std::fmt::Write;

const DOMAIN: &str = "(define (domain logistics)
  (:requirements :strips :typing)
  (:types truck airplane - vehicle
          package vehicle - physobj
          airport location - place
          city place physobj - object)
  (:predicates (in-city ?loc - place ?city - city) (at ?obj - physobj ?loc - place) (in ?pkg - package ?veh - vehicle))
  (:action load-truck
    :parameters (?pkg - package ?truck - truck ?loc - place)
    :precondition (and (at ?truck ?loc) (at ?pkg ?loc))
    :effect (and (not (at ?pkg ?loc)) (in ?pkg ?truck)))
  (:action load-airplane
    :parameters (?pkg - package ?airplane - airplane ?loc - place)
    :precondition (and (at ?pkg ?loc) (at ?airplane ?loc))
    :effect (and (not (at ?pkg ?loc)) (in ?pkg ?airplane)))
  (:action unload-truck
    :parameters (?pkg - package ?truck - truck ?loc - place)
    :precondition (and (at ?truck ?loc) (in ?pkg ?truck))
    :effect (and (not (in ?pkg ?truck)) (at ?pkg ?loc)))
  (:action unload-airplane
    :parameters (?pkg - package ?airplane - airplane ?loc - place)
    :precondition (and (in ?pkg ?airplane) (at ?airplane ?loc))
    :effect (and (not (in ?pkg ?airplane)) (at ?pkg ?loc)))
  (:action drive-truck
    :parameters (?truck - truck ?loc-from - place ?loc-to - place ?city - city)
    :precondition (and (at ?truck ?loc-from) (in-city ?loc-from ?city) (in-city ?loc-to ?city))
    :effect (and (not (at ?truck ?loc-from)) (at ?truck ?loc-to)))
  (:action fly-airplane
    :parameters (?airplane - airplane ?loc-from - airport ?loc-to - airport)
    :precondition (at ?airplane ?loc-from)
    :effect (and (not (at ?airplane ?loc-from)) (at ?airplane ?loc-to))))
";

/// Locations of a city besides its airport.
const LOCATIONS_PER_CITY: usize = 2;

/// The number of cities for `packages` packages (4 for 8, 8 for 20, 14 for 40, as in issue 16).
pub fn cities(packages: usize) -> usize {
    (packages + 4) / 3
}

/// Domain and problem with `packages` packages, random start and goal places from `seed`.
pub fn generate(packages: usize, seed: u64) -> (String, String) {
    let mut rng = Rng::new(seed);
    let c = cities(packages).max(2);
    let planes = c / 4 + 1;
    // Place `i*(L+1)` is city i's airport; the next L are its other locations.
    let per = LOCATIONS_PER_CITY + 1;
    let place = |i: usize| {
        if i.is_multiple_of(per) {
            format!("apt{}", i / per + 1)
        } else {
            format!("pos{}-{}", i / per + 1, i % per)
        }
    };
    let mut p =
        format!("(define (problem logistics-{c}-{packages})\n  (:domain logistics)\n  (:objects");
    for i in 1..=c {
        let _ = write!(p, " city{i} - city truck{i} - truck apt{i} - airport");
        for l in 1..per {
            let _ = write!(p, " pos{i}-{l} - location");
        }
    }
    for a in 1..=planes {
        let _ = write!(p, " plane{a} - airplane");
    }
    for k in 1..=packages {
        let _ = write!(p, " pkg{k} - package");
    }
    p.push_str(")\n  (:init");
    for i in 0..c * per {
        let _ = write!(p, "\n    (in-city {} city{})", place(i), i / per + 1);
    }
    for i in 1..=c {
        let _ = write!(
            p,
            " (at truck{i} {})",
            place((i - 1) * per + rng.below(per))
        );
    }
    for a in 1..=planes {
        let _ = write!(p, " (at plane{a} apt{})", rng.below(c) + 1);
    }
    let mut goals = String::new();
    for k in 1..=packages {
        let _ = write!(p, "\n    (at pkg{k} {})", place(rng.below(c * per)));
        let _ = write!(goals, " (at pkg{k} {})", place(rng.below(c * per)));
    }
    let _ = write!(p, ")\n  (:goal (and{goals})))\n");
    (DOMAIN.to_string(), p)
}
