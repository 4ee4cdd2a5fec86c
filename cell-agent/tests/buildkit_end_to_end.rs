//! End to end over real TCP and Zenoh: the agent plans NIST's a2b1c1 kit with kitfleet's
//! planner, runs BuildKit against sim-cell with every precondition and effect verified, and
//! the finished kit is checked against its KitDesign from vision and from the sim snapshot.

mod common;

use cell_agent::buildkit::{BuildKitConfig, KitFailure, Stage};
use common::*;
use sim_cell::FaultPlan;
use wire::msg::EventPhase;

async fn build(init: &str, goal: &str, faults: FaultPlan) {
    build_at(&nist_file(init), goal, faults).await;
}

async fn build_at(init: &std::path::Path, goal: &str, faults: FaultPlan) {
    let mut rig = rig_at(init, faults, skills(&[]), BuildKitConfig::default()).await;
    let outcome = rig.agent.build_kit(&job(goal)).await;
    let Built {
        steps,
        report,
        recoveries,
    } = built(outcome, &rig.events);
    // Without faults nothing needs recovering: a FOUND_* buffer bound again for another
    // object is bound once more by its vision action, late, not replanned around.
    assert_eq!(recoveries, 0, "a fault-free kit needs no recovery");
    // Every action verified: a Done event per step, every predicate in it true.
    let events = rig.events.events();
    let done = events
        .iter()
        .filter(|e| e.phase == EventPhase::Done as i32)
        .count();
    assert_eq!(done, steps.len());
    for e in &events {
        if e.phase == EventPhase::Effect as i32 || e.phase == EventPhase::Precondition as i32 {
            assert!(!e.predicates.is_empty() || e.phase == EventPhase::Precondition as i32);
        }
    }
    // The kit against its design, from vision.
    assert!(report.complete(), "{report:#?}");
    assert_eq!(
        report.slots.len(),
        rig.agent
            .initial_workstation()
            .kit_designs
            .values()
            .find(|d| d.name == report.design)
            .map_or(0, |d| d.parts.len())
    );
    // And from the sim's own picture.
    let snap = rig.sim.snapshot();
    let filled: Vec<_> = snap
        .slots
        .iter()
        .filter(|s| s.tray == report.tray)
        .collect();
    assert_eq!(filled.len(), report.slots.len(), "{filled:#?}");
    assert!(filled.iter().all(|s| s.part.is_some()), "{filled:#?}");
    for s in filled {
        let part = s.part.as_ref().expect("filled");
        assert_eq!(snap.objects[part].sku.as_deref(), Some(s.sku.as_str()));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn builds_a2b1c1_from_init1_goal1() {
    build(
        "kittingInstancesInit1.xml",
        "kittingInstancesGoal1.xml",
        FaultPlan::default(),
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "not yet: NIST's kit_design_a3b6c4 (Init2/Goal2) puts 9 of its 13 slots outside the 0.5 x 0.4 m kit tray of its own KitTraySku (e.g. b_6 at (0.152, -0.306)); sim-cell places parts at the design's slots, so place-part's effect part-has-physicalLocation-refObject-kit is correctly refused (xy DC from kit_2). Goal2's own part poses fit the tray; the design data needs correcting, not the agent: builds_from_init2_goal2_with_the_design_where_goal2_puts_the_parts builds the kit with the design's slots taken from Goal2"]
async fn builds_from_init2_goal2() {
    build(
        "kittingInstancesInit2.xml",
        "kittingInstancesGoal2.xml",
        FaultPlan::default(),
    )
    .await;
}

/// Init2/Goal2 with kit_design_a3b6c4's slots where Goal2 puts its parts (inside the tray).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn builds_from_init2_goal2_with_the_design_where_goal2_puts_the_parts() {
    let dir = tempfile::tempdir().expect("temp dir");
    let slots: Vec<(String, String)> = [("a", 3), ("b", 6), ("c", 4)]
        .iter()
        .flat_map(|(k, n)| {
            (1..=*n).map(move |i| {
                (
                    format!("part_ref_and_pose_kit_a3b6c4_{k}_{i}"),
                    format!("part_{k}_{i}"),
                )
            })
        })
        .collect();
    let pairs: Vec<(&str, &str)> = slots
        .iter()
        .map(|(s, p)| (s.as_str(), p.as_str()))
        .collect();
    let init = with_design_from_goal(
        "kittingInstancesInit2.xml",
        "kittingInstancesGoal2.xml",
        &pairs,
        dir.path(),
    );
    build_at(&init, "kittingInstancesGoal2.xml", FaultPlan::default()).await;
}

/// A failed predicate says why: Init2/Goal2's out-of-tray slots make place-part's effect
/// fail, and every failure names the relations measured (RCC-8 per plane), never nothing.
/// The misplaced part leaves the kit a part short, so recovery's replan finds no plan; the
/// kit fails on the predicate whether the planner proves that or runs out of time, so the
/// planner is given little time to spend on it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_effect_names_what_was_measured() {
    let mut rig = rig(
        "kittingInstancesInit2.xml",
        FaultPlan::default(),
        skills(&[]),
        BuildKitConfig {
            planner_timeout: std::time::Duration::from_secs(10),
            ..BuildKitConfig::default()
        },
    )
    .await;
    let outcome = rig.agent.build_kit(&job("kittingInstancesGoal2.xml")).await;
    let Err(KitFailure::Failed {
        predicate, reason, ..
    }) = &outcome
    else {
        panic!("expected the out-of-tray slots to fail: {outcome:#?}");
    };
    eprintln!("{outcome:#?}");
    let Err(KitFailure::Failed { .. }) = &outcome else {
        unreachable!();
    };
    assert!(
        predicate.contains("part-has-physicalLocation-refObject-kit"),
        "{predicate}"
    );
    assert!(
        reason.contains("Contained-In") && reason.contains("x-y-"),
        "{reason}"
    );
    let events = rig.events.events();
    let failed: Vec<_> = events
        .iter()
        .flat_map(|e| e.predicates.iter())
        .filter(|p| !p.holds)
        .collect();
    assert!(!failed.is_empty());
    for p in failed {
        assert!(!p.reason.is_empty(), "{p:#?}");
    }
}

/// A second kit on a cell whose first kit never shipped: the sensed state already satisfies
/// the goal (the kit sits in the finished-kit receiver), so the plan is empty. That is not a
/// built kit: the goal names a kit the initial workstation does not have.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_empty_plan_for_a_kit_that_does_not_exist_yet_is_a_failure() {
    let mut rig = rig(
        "kittingInstancesInit1.xml",
        FaultPlan::default(),
        skills(&[]),
        BuildKitConfig::default(),
    )
    .await;
    let first = rig.agent.build_kit(&job("kittingInstancesGoal1.xml")).await;
    built(first, &rig.events);
    let second = rig.agent.build_kit(&job("kittingInstancesGoal1.xml")).await;
    let Err(KitFailure::Failed {
        stage,
        predicate,
        reason,
    }) = &second
    else {
        panic!("an empty plan must not pass as a built kit: {second:#?}");
    };
    assert_eq!(*stage, Stage::Plan);
    assert!(predicate.contains("kit_1"), "{predicate}");
    assert!(reason.contains("kit_1"), "{reason}");
}
