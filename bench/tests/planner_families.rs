//! Every generated family at small sizes: solved, VAL-valid, and optimal where the family
//! knows its optimum.

// The planner's own test helpers, shared rather than copied: these tests live here only because
// they solve kitfleet-bench's families, and kitfleet-bench depends on the planner.
#[path = "../../planner/tests/common/mod.rs"]
mod common;

use common::*;
use kitfleet_bench::families::{Family, Variant};
use planner::SearchOptions;

#[test]
fn every_family_at_small_sizes_is_solved_and_val_valid() {
    for family in Family::ALL {
        for &variant in family.variants() {
            for &size in family.small_sizes() {
                let inst = family.generate(variant, size, 1);
                let what = format!("{} {variant:?} {size}", family.name());
                let f = files(&inst.domain, &inst.problem);
                let (d, p) = load(&f.domain, &f.problem);
                let plan = plan_of(&d, &p, &SearchOptions::default());
                val_verdict(&f.domain, &f.problem, &plan)
                    .unwrap_or_else(|e| panic!("{what}: VAL rejects: {e}"));
                if let Some(opt) = inst.optimal_length {
                    assert_eq!(plan.len(), opt, "{what}: not optimal");
                }
            }
        }
    }
}

#[test]
fn the_interchangeable_family_optimum_is_what_optimal_search_finds() {
    for parts in [4, 9] {
        let inst = Family::Slots.generate(Variant::Strips, parts, 1);
        let (d, p) = load_text(&inst.domain, &inst.problem);
        let opts = SearchOptions {
            optimal: true,
            ..Default::default()
        };
        assert_eq!(
            Some(plan_of(&d, &p, &opts).len()),
            inst.optimal_length,
            "{parts}"
        );
    }
}

/// Depots with 15 crates (seed 1): h^FF alone stalls for good here (no improvement after its
/// 6,457th evaluation in 60 s); the default search starts two searches with LAMA's landmark
/// count beside it, and one of them finds the plan.
#[test]
fn a_stalled_greedy_search_is_joined_by_landmark_searches_and_solves_depots_15() {
    let inst = Family::Depots.generate(Variant::Strips, 15, 1);
    let f = files(&inst.domain, &inst.problem);
    let (d, p) = load(&f.domain, &f.problem);
    let (out, stats) = planner::solve_with_stats(&d, &p, &SearchOptions::default()).unwrap();
    let planner::Outcome::Plan(plan) = out else {
        panic!("expected a plan, got {out:?}");
    };
    assert_eq!(stats.search.joined_searches, 2, "{stats:?}");
    val_verdict(&f.domain, &f.problem, &plan).unwrap_or_else(|e| panic!("VAL rejects: {e}"));
}
