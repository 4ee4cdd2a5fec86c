//! Recovery against sim-cell fault injection: a dropped part, a faulty part, a flipped part,
//! trays and parts moved away from the ontology, too few parts, and an arm failure.

mod common;

use cell_agent::buildkit::{BuildKitConfig, KitOutcome};
use common::*;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use sim_cell::FaultPlan;
use sim_cell::faults::{ArmFailure, DropFault, Offset, PartChoice, Removal};

const INIT: &str = "kittingInstancesInit1.xml";
const GOAL: &str = "kittingInstancesGoal1.xml";

/// A reject place on the floor beside the work table, tool pointing down.
fn reject_pose() -> Isometry3<f64> {
    Isometry3::from_parts(
        nalgebra::Translation3::new(0.5, -0.5, 0.3),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn config() -> BuildKitConfig {
    BuildKitConfig {
        reject_pose: Some(reject_pose()),
        max_recoveries: 4,
        ..BuildKitConfig::default()
    }
}

/// Carrying moves 1 to 3 carry the kit tray (take-kitTray's last move, place-kitTray's
/// two); move 4 lifts the first part out of its tray and move 5 carries it towards the kit,
/// where it is dropped on the way. The skill set takes parts only out of parts trays (NIST's
/// take-part), so the dropped part stays where it fell and the replan takes a spare of its
/// SKU.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_part_is_resensed_and_the_kit_replanned() {
    let faults = FaultPlan {
        drop: DropFault {
            at_move: Some(5),
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let init = init1_with_spare_a(dir.path());
    let mut rig = rig_at(&init, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let Built {
        report, recoveries, ..
    } = built(outcome, &rig.events);
    assert!(recoveries >= 1, "the drop was noticed and recovered from");
    assert!(report.complete(), "{report:#?}");
    // The sim dropped a part on the way to the kit; the kit is full without it.
    let snap = rig.sim.snapshot();
    let in_kit: Vec<String> = snap
        .slots
        .iter()
        .filter(|s| s.tray == report.tray)
        .filter_map(|s| s.part.clone())
        .collect();
    assert_eq!(in_kit.len(), 4, "{:#?}", snap.slots);
    let dropped: Vec<&String> = snap
        .objects
        .iter()
        .filter(|(n, o)| o.class == "Part" && !in_kit.contains(n) && o.on != "part_a_tray")
        .map(|(n, _)| n)
        .filter(|n| n.starts_with("part_a"))
        .collect();
    assert_eq!(
        dropped.len(),
        1,
        "one a part lies where it fell: {:#?}",
        snap.objects
    );
    assert!(
        rig.events
            .events()
            .iter()
            .any(|e| e.failure_reason.contains(dropped[0].as_str())),
        "a failure names the dropped part"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn moved_trays_and_parts_are_found_by_late_binding() {
    let faults = FaultPlan {
        offsets: vec![
            Offset {
                object: "part_a_tray".into(),
                translation: [0.04, -0.03, 0.0],
                yaw: 0.0,
            },
            Offset {
                object: "kit_tray_1".into(),
                translation: [0.03, 0.02, 0.0],
                yaw: 0.0,
            },
        ],
        ..FaultPlan::default()
    };
    let mut rig = rig(INIT, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let Built { report, .. } = built(outcome, &rig.events);
    assert!(report.complete(), "{report:#?}");
    let sensed = rig
        .agent
        .world_model()
        .sensed_at("part_a_tray")
        .await
        .expect("world model");
    assert!(sensed.is_some(), "the moved tray's pose was late-bound");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn too_few_parts_block_the_kit_with_the_missing_sku() {
    let faults = FaultPlan {
        remove_parts: vec![Removal {
            sku: "stock_keeping_unit_part_b".into(),
            count: 1,
        }],
        ..FaultPlan::default()
    };
    let mut rig = rig(INIT, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let KitOutcome::Blocked { missing, .. } = &outcome else {
        dump_failures(&rig.events);
        panic!("expected a blocked kit: {outcome:#?}");
    };
    assert_eq!(
        missing.get("stock_keeping_unit_part_b"),
        Some(&1),
        "{outcome:#?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_arm_error_faults_the_cell_with_the_state_description() {
    let faults = FaultPlan {
        arm_failure: ArmFailure {
            at_command: Some(5),
            at_time: None,
        },
        ..FaultPlan::default()
    };
    let mut rig = rig(INIT, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let KitOutcome::Faulted { state_description } = &outcome else {
        panic!("expected a fault: {outcome:#?}");
    };
    assert!(
        state_description.contains("injected failure at command 5"),
        "{state_description}"
    );
}

/// The inspect-part document that ships beside the core set.
fn inspect_part() -> String {
    std::fs::read_to_string(ontology::skill::shipped_dir().join("extra/inspect-part.xml"))
        .expect("inspect-part document")
}

/// Init1 with a third part of SKU a in its tray: Init1 has exactly the two the kit needs, and
/// a rejected part must be replaced by another of its SKU.
fn init1_with_spare_a(dir: &std::path::Path) -> std::path::PathBuf {
    with_spare_part(INIT, "part_a_1", "part_a_3", [-0.159, 0.1], dir)
}

/// A part whose inspection fails is put at the reject location and another of its SKU goes
/// into the kit; the kit completes. `bad` must be a part the plan takes (the planner is
/// deterministic; if it comes to prefer the spare, the check that `bad` failed its
/// inspection says so rather than the test passing without a rejection).
async fn rejected_and_replaced(faults: FaultPlan, bad: &str) {
    let dir = tempfile::tempdir().expect("temp dir");
    let init = init1_with_spare_a(dir.path());
    let mut rig = rig_at(&init, faults, skills(&[&inspect_part()]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let Built {
        steps,
        report,
        recoveries,
    } = built(outcome, &rig.events);
    assert!(report.complete(), "{report:#?}");
    assert!(recoveries >= 1, "the failed inspection was recovered from");
    assert!(
        !steps
            .iter()
            .any(|s| s.action == "place-part" && s.args.iter().any(|a| a == bad)),
        "{bad} was never placed: {steps:#?}"
    );
    assert!(
        report.slots.iter().all(|s| s.part.as_deref() != Some(bad)),
        "{report:#?}"
    );
    // The failure named the inspection's predicate, and recovery set the part aside.
    let events = rig.events.events();
    assert!(events.iter().any(|e| {
        e.action == "inspect-part"
            && e.args.iter().any(|a| a == bad)
            && e.predicates
                .iter()
                .any(|p| p.predicate == "part-is-inspected" && !p.holds)
    }));
    assert!(events.iter().any(|e| {
        e.recovery
            .as_ref()
            .is_some_and(|r| r.detail.contains(&format!("set {bad} aside")))
    }));
    // The sim agrees: the part lies outside the kit tray, and every slot of the kit is
    // filled with another part.
    let snap = rig.sim.snapshot();
    assert_ne!(
        snap.objects[bad].on, "kit_tray_1",
        "{:#?}",
        snap.objects[bad]
    );
    let [x, y, _] = snap.objects[bad].pose.point;
    let reject = reject_pose().translation.vector;
    assert!(
        (x - reject.x).hypot(y - reject.y) < 0.05,
        "{bad} lies at the reject location: {:#?}",
        snap.objects[bad]
    );
    let in_kit: Vec<_> = snap
        .slots
        .iter()
        .filter(|s| s.tray == "kit_tray_1")
        .filter_map(|s| s.part.clone())
        .collect();
    assert_eq!(in_kit.len(), 4, "{:#?}", snap.slots);
    assert!(!in_kit.iter().any(|p| p == bad), "{in_kit:?}");
}

/// A faulty part fails inspection (the inspect-part document's Quality-Ok observable): it is
/// put at the reject location and another part of its SKU goes into the kit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_faulty_part_is_rejected_and_another_of_its_sku_taken() {
    let faults = FaultPlan {
        faulty_parts: PartChoice {
            names: vec!["part_a_2".into()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    rejected_and_replaced(faults, "part_a_2").await;
}

/// A flipped part fails the inspection's orientation observable (Is-Flipped) and is
/// recovered from the same way: rejected, another of its SKU taken.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flipped_part_is_rejected_and_another_of_its_sku_taken() {
    let faults = FaultPlan {
        flipped_parts: PartChoice {
            names: vec!["part_a_2".into()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    rejected_and_replaced(faults, "part_a_2").await;
}
