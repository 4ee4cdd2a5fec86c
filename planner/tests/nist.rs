//! NIST's kitting domains and problems, checked against VAL.

mod common;

use common::*;
use planner::{Outcome, SearchOptions};

fn pddlplans(rel: &str) -> std::path::PathBuf {
    test_peers::nist(&format!("PDDLplans/{rel}"))
}

#[test]
fn a2b1c1_is_solved_and_val_accepts_the_plan() {
    let (dp, pp) = (
        pddlplans("domain-kitting.pddl"),
        pddlplans("a2b1c1/problem-a2b1c1.pddl"),
    );
    let (d, p) = load(&dp, &pp);
    let plan = plan_of(&d, &p, &SearchOptions::default());
    val_verdict(&dp, &pp, &plan).expect("VAL accepts the plan");
    assert!(planner::validate(&d, &p, &plan).is_valid());
    // NIST's own plan has 21 steps; ours is no longer.
    assert!(plan.len() <= 21, "{} steps", plan.len());
}

#[test]
fn a2b1c1_validator_agrees_with_val_on_broken_plans() {
    let (dp, pp) = (
        pddlplans("domain-kitting.pddl"),
        pddlplans("a2b1c1/problem-a2b1c1.pddl"),
    );
    let (d, p) = load(&dp, &pp);
    let plan = plan_of(&d, &p, &SearchOptions::default());
    for (what, broken) in broken_variants(&plan, &objects(&p)) {
        assert_agree(&d, &p, &dp, &pp, &broken, &what);
    }
}

#[test]
fn nist_plan_file_reads_and_validates_like_val() {
    // NIST's own plan for a2b1c1, written for this domain (VAL's verdict decides which way).
    let (dp, pp) = (
        pddlplans("domain-kitting.pddl"),
        pddlplans("a2b1c1/problem-a2b1c1.pddl"),
    );
    let (d, p) = load(&dp, &pp);
    let path = pddlplans("a2b1c1/pddlplan_a2b1c1.txt");
    let plan = planner::Plan::parse_ipc(
        "pddlplan_a2b1c1.txt",
        &std::fs::read_to_string(&path).unwrap(),
    )
    .unwrap();
    assert_eq!(plan.len(), 21);
    let ours = planner::validate(&d, &p, &plan);
    let val = test_peers::val_accepts(&dp, &pp, &path);
    assert_eq!(
        ours.is_valid(),
        val.is_ok(),
        "ours {:?} / VAL {val:?}",
        ours.failure
    );
}

/// Every `problem-fluents-*.pddl` NIST ships is unsolvable with `domain-fluents.pddl`:
/// `take-part` requires the static `(partstray-has-part ?tray ?part)`, which no problem
/// states (they give `part-location-partstray` and `origin-part` instead) and no action adds,
/// so no part can ever be taken and the goals `(= (quantity-kit K T) (capacity-kit K T))`
/// with capacities of 1 or more cannot be reached. The planner proves it in the relaxation.
#[test]
fn the_nist_fluent_problems_are_proven_unsolvable() {
    let dp = pddlplans("domain-fluents.pddl");
    let dirs = [
        "a2b1c1",
        "a2b2c1",
        "a2b3c3d1e1",
        "a2b3c5",
        "a4b3c2d1",
        "a4b3c3",
        "a4b4c2",
    ];
    for dir in dirs {
        let pp = pddlplans(&format!("{dir}/problem-fluents-{dir}.pddl"));
        let (d, p) = load(&dp, &pp);
        match planner::solve(&d, &p, &SearchOptions::default()).unwrap() {
            Outcome::Unsolvable(why) => assert!(why.contains("quantity-kit"), "{dir}: {why}"),
            other => panic!("{dir}: expected unsolvable, got {other:?}"),
        }
    }
}

/// With the missing `partstray-has-part` facts added, the same problems (fluent-to-fluent goals
/// included) are solved, and VAL accepts each plan.
#[test]
fn the_nist_fluent_problems_with_the_missing_facts_are_solved() {
    let dp = pddlplans("domain-fluents.pddl");
    let dtext = std::fs::read_to_string(&dp).unwrap();
    for dir in [
        "a2b1c1",
        "a2b2c1",
        "a2b3c3d1e1",
        "a2b3c5",
        "a4b3c2d1",
        "a4b3c3",
        "a4b4c2",
    ] {
        let text = std::fs::read_to_string(pddlplans(&format!("{dir}/problem-fluents-{dir}.pddl")))
            .unwrap();
        let patched = add_partstray_has_part(&text);
        let f = files(&dtext, &patched);
        let (d, p) = load(&f.domain, &f.problem);
        let plan = plan_of(&d, &p, &SearchOptions::default());
        val_verdict(&f.domain, &f.problem, &plan)
            .unwrap_or_else(|e| panic!("{dir}: VAL rejects: {e}"));
        assert!(planner::validate(&d, &p, &plan).is_valid(), "{dir}");
        for (what, broken) in broken_variants(&plan, &objects(&p)) {
            assert_agree(
                &d,
                &p,
                &f.domain,
                &f.problem,
                &broken,
                &format!("{dir}: {what}"),
            );
        }
    }
}

/// `(partstray-has-part T P)` for every `(origin-part P T)` of the problem.
fn add_partstray_has_part(text: &str) -> String {
    let mut extra = String::new();
    for line in text.lines() {
        let l = line.trim();
        if let Some(rest) = l.strip_prefix("(origin-part ") {
            let words: Vec<&str> = rest.trim_end_matches(')').split_whitespace().collect();
            if let [part, tray] = words[..] {
                extra.push_str(&format!("\t\t(partstray-has-part {tray} {part})\n"));
            }
        }
    }
    text.replacen("(:init", &format!("(:init\n{extra}"), 1)
}
