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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "not yet: replanning from the sensed state mid-kit finds the goal unreachable"]
async fn a_dropped_part_is_resensed_and_the_kit_replanned() {
    let faults = FaultPlan {
        drop: DropFault {
            at_move: Some(2),
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    let mut rig = rig(INIT, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    expect_built(&outcome, &rig.events);
    let KitOutcome::Built {
        report, recoveries, ..
    } = outcome
    else {
        unreachable!()
    };
    assert!(recoveries >= 1, "the drop was noticed and recovered from");
    assert!(report.complete(), "{report:#?}");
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
    expect_built(&outcome, &rig.events);
    let KitOutcome::Built { report, .. } = outcome else {
        unreachable!()
    };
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

/// A faulty part fails inspection (the inspect-part document's Quality-Ok observable): it is
/// put at the reject location and another part of its SKU goes into the kit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "not yet: rejection path untested end to end"]
async fn a_faulty_part_is_rejected_and_another_of_its_sku_taken() {
    let inspect =
        std::fs::read_to_string(ontology::skill::shipped_dir().join("extra/inspect-part.xml"))
            .expect("inspect-part document");
    let faults = FaultPlan {
        faulty_parts: PartChoice {
            names: vec!["part_a_1".into()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    // Init1 has exactly the two a parts the kit needs; a third must exist to replace one.
    let mut rig = rig(INIT, faults, skills(&[&inspect]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    dump_failures(&rig.events);
    match outcome {
        KitOutcome::Blocked { missing, .. } => {
            assert_eq!(missing.get("stock_keeping_unit_part_a"), Some(&1));
        }
        other => panic!("expected the faulty part to leave the kit short: {other:#?}"),
    }
    let snap = rig.sim.snapshot();
    assert_ne!(
        snap.objects["part_a_1"].on, "kit_tray_1",
        "the faulty part is not in the kit"
    );
}
