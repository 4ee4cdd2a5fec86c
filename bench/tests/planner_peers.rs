//! Optimal mode against Fast Downward, the external adapter, and the benchmark family, with VAL.

// The planner's own test helpers, shared rather than copied: these tests live here only because
// they solve kitfleet-bench's families, and kitfleet-bench depends on the planner.
#[path = "../../planner/tests/common/mod.rs"]
mod common;

use common::*;
use kitfleet_bench::families::Variant;
use kitfleet_bench::families::tied::generate;
use planner::external::ExternalPlanner;
use planner::{Outcome, SearchOptions};
use std::time::Duration;

/// Driver options go before the files, search options after them.
fn fd_template(before: &str, after: &str) -> String {
    format!(
        "python3 '{}' {before} --plan-file {{plan}} {{domain}} {{problem}} {after}",
        test_peers::fast_downward().display()
    )
}

#[test]
fn optimal_plan_lengths_match_fast_downward_lmcut() {
    let fd = ExternalPlanner::new(fd_template("", "--search 'astar(lmcut())'"));
    for parts in [1, 2, 3, 4, 5] {
        let (dt, pt) = generate(Variant::Strips, parts);
        let f = files(&dt, &pt);
        let (d, p) = load(&f.domain, &f.problem);
        let ours = plan_of(
            &d,
            &p,
            &SearchOptions {
                optimal: true,
                ..Default::default()
            },
        );
        val_verdict(&f.domain, &f.problem, &ours)
            .unwrap_or_else(|e| panic!("{parts} parts: VAL rejects: {e}"));
        let (theirs, _) = fd
            .solve(&f.domain, &f.problem, Some(Duration::from_secs(300)))
            .unwrap();
        let Outcome::Plan(theirs) = theirs else {
            panic!("{parts} parts: Fast Downward: {theirs:?}")
        };
        assert_eq!(ours.len(), theirs.len(), "{parts} parts");
    }
}

#[test]
fn optimal_mode_solves_nist_a2b1c1_no_longer_than_satisficing() {
    let dp = test_peers::nist("PDDLplans/domain-kitting.pddl");
    let pp = test_peers::nist("PDDLplans/a2b1c1/problem-a2b1c1.pddl");
    let (d, p) = load(&dp, &pp);
    let opt = plan_of(
        &d,
        &p,
        &SearchOptions {
            optimal: true,
            ..Default::default()
        },
    );
    let sat = plan_of(&d, &p, &SearchOptions::default());
    val_verdict(&dp, &pp, &opt).unwrap();
    assert!(opt.len() <= sat.len());
}

#[test]
fn family_plans_are_val_valid_and_the_validator_agrees_on_broken_ones() {
    for (variant, parts) in [
        (Variant::Strips, 8),
        (Variant::Numeric, 8),
        (Variant::Strips, 64),
        (Variant::Numeric, 32),
    ] {
        let (dt, pt) = generate(variant, parts);
        let f = files(&dt, &pt);
        let (d, p) = load(&f.domain, &f.problem);
        let plan = plan_of(&d, &p, &SearchOptions::default());
        let what = format!("{variant:?} {parts}");
        assert!(
            assert_agree(&d, &p, &f.domain, &f.problem, &plan, &what),
            "{what}: plan invalid"
        );
        for (how, broken) in broken_variants(&plan, &objects(&p)) {
            assert_agree(
                &d,
                &p,
                &f.domain,
                &f.problem,
                &broken,
                &format!("{what}: {how}"),
            );
        }
    }
}

#[test]
fn external_fast_downward_plans_are_read_back_and_valid() {
    let (dt, pt) = generate(Variant::Strips, 4);
    let f = files(&dt, &pt);
    let (d, p) = load(&f.domain, &f.problem);
    let fd = ExternalPlanner::new(fd_template("--alias lama-first", ""));
    let (out, stats) = fd
        .solve(&f.domain, &f.problem, Some(Duration::from_secs(300)))
        .unwrap();
    let Outcome::Plan(plan) = out else {
        panic!("{out:?}: {}", stats.output_tail)
    };
    assert!(planner::validate(&d, &p, &plan).is_valid());
    assert!(stats.max_rss_kib > 0);
}

#[test]
fn external_timeout_kills_the_whole_process_group() {
    let dir = tempfile::tempdir().unwrap();
    let pidfile = dir.path().join("pid");
    // A grandchild that would outlive a plain kill of the shell.
    let template = format!("sleep 600 & echo $! > '{}'; wait", pidfile.display());
    let (out, stats) = ExternalPlanner::new(template)
        .solve(
            &dir.path().join("d"),
            &dir.path().join("p"),
            Some(Duration::from_millis(300)),
        )
        .unwrap();
    assert!(matches!(out, Outcome::Timeout(_)), "{out:?}");
    assert!(stats.timed_out);
    let pid = std::fs::read_to_string(&pidfile)
        .unwrap()
        .trim()
        .to_string();
    // The killed sleep is gone or a zombie awaiting its reaper; poll until it is reaped.
    let gone = (0..500).any(|_| {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        let alive = stat
            .split(") ")
            .nth(1)
            .is_some_and(|rest| !rest.starts_with('Z'));
        if alive {
            std::thread::sleep(Duration::from_millis(10));
        }
        !alive
    });
    assert!(gone, "sleep {pid} survived the timeout");
}

#[test]
fn external_planner_without_plan_is_an_error_naming_the_command() {
    let dir = tempfile::tempdir().unwrap();
    let err = ExternalPlanner::new("echo nothing here; exit 3")
        .solve(&dir.path().join("d"), &dir.path().join("p"), None)
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("echo nothing here") && msg.contains("Some(3)"),
        "{msg}"
    );
}
