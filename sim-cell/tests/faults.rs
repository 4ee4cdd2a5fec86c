//! Each injected fault, seen through CRCL over TCP and through vision.

mod common;

use common::*;
use crcl::{CrclCommand, CrclError};
use sim_cell::faults::{
    ArmFailure, Blackout, DropFault, FaultPlan, Offset, PartChoice, Removal, VisionNoise,
};
use sim_cell::vision::{LocateQuery, VisionError};
use std::time::Duration;

const PART_H: f64 = 0.15;

fn by_sku(sku: &str) -> LocateQuery {
    LocateQuery {
        sku: Some(sku.into()),
        ..LocateQuery::default()
    }
}

#[test]
fn faulty_and_flipped_parts_show_in_the_checks() {
    let cell = cell(FaultPlan {
        faulty_parts: PartChoice {
            names: vec!["part_a_1".into()],
            probability: 0.0,
        },
        flipped_parts: PartChoice {
            names: vec!["part_b_1".into()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    });
    let v = cell.vision();
    assert_eq!(v.is_faulty("part_a_1"), Ok(true));
    assert_eq!(v.is_faulty("part_a_2"), Ok(false));
    assert_eq!(v.is_flipped("part_b_1"), Ok(true));
    assert_eq!(v.is_flipped("part_c_1"), Ok(false));
    // Flipped in place: still resting in its tray.
    assert_eq!(cell.snapshot().objects["part_b_1"].on, "part_b_tray");
}

#[test]
fn faults_chosen_by_probability_repeat_under_the_same_seed() {
    let plan = FaultPlan {
        seed: 11,
        faulty_parts: PartChoice {
            names: vec![],
            probability: 0.5,
        },
        ..FaultPlan::default()
    };
    let faulty = |plan: &FaultPlan| {
        let snap = cell(plan.clone()).snapshot();
        snap.objects
            .into_iter()
            .filter(|(_, o)| o.faulty)
            .map(|(n, _)| n)
            .collect::<Vec<_>>()
    };
    assert_eq!(faulty(&plan), faulty(&plan));
}

#[tokio::test]
async fn the_gripper_drops_its_part_on_the_chosen_move() {
    let cell = cell(FaultPlan {
        drop: DropFault {
            at_move: Some(2),
            probability: 0.0,
        },
        ..FaultPlan::default()
    });
    let port = serve(&cell).await;
    let mut c = client(port).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    take_part_gripper(&mut c, &cell).await;
    let part = seen(&cell, "part_c_1");
    ok(&mut c, move_to(above(part, PART_H), 1.0)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 1.0 }).await;
    ok(&mut c, move_to(above(part, PART_H + 0.3), 1.0)).await;
    assert_eq!(
        cell.snapshot().held.as_deref(),
        Some("part_c_1"),
        "move 1 keeps it"
    );
    let table = seen(&cell, "work_table_1");
    ok(&mut c, move_to(above(table, 1.0), 1.0)).await;
    let snap = cell.snapshot();
    assert_eq!(snap.held, None, "move 2 dropped it");
    let fell = snap.objects["part_c_1"].pose.point;
    assert!(fell[2] < part[2] + 0.3, "it fell: {fell:?}");
    assert_ne!(snap.objects["part_c_1"].on, "part_gripper");
}

#[tokio::test]
async fn an_offset_tray_needs_late_binding() {
    let cell = cell(FaultPlan {
        offsets: vec![Offset {
            object: "part_a_tray".into(),
            translation: [0.08, -0.05, 0.0],
            yaw: 0.0,
        }],
        ..FaultPlan::default()
    });
    // The ontology's pose of part_a_1 (Init1: tray at 5.5, 1.0; part at +0.159, +0.1).
    let ontology = [5.659, 1.1, 0.0001];
    let actual = seen(&cell, "part_a_1");
    assert!((actual[0] - ontology[0] - 0.08).abs() < 1e-9);
    assert!((actual[1] - ontology[1] + 0.05).abs() < 1e-9);
    let port = serve(&cell).await;
    let mut c = client(port).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    take_part_gripper(&mut c, &cell).await;
    ok(&mut c, move_to(above(ontology, PART_H), 1.0)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 1.0 }).await;
    assert_eq!(
        cell.snapshot().held,
        None,
        "nothing where the ontology says"
    );
    ok(&mut c, CrclCommand::SetEndEffector { setting: 0.0 }).await;
    ok(&mut c, move_to(above(actual, PART_H), 1.0)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 1.0 }).await;
    assert_eq!(
        cell.snapshot().held.as_deref(),
        Some("part_a_1"),
        "found where vision says"
    );
}

#[test]
fn too_few_parts_of_a_sku() {
    let plan = FaultPlan {
        remove_parts: vec![Removal {
            sku: "stock_keeping_unit_part_a".into(),
            count: 1,
        }],
        ..FaultPlan::default()
    };
    let cell = cell(plan);
    let seen = cell
        .vision()
        .locate(&by_sku("stock_keeping_unit_part_a"))
        .expect("vision answers");
    assert_eq!(seen.len(), 1, "one of the two part_a is missing");
}

#[tokio::test]
async fn the_arm_fails_at_its_command_then_answers_nothing() {
    let cell = cell(FaultPlan {
        arm_failure: ArmFailure {
            at_command: Some(3),
            at_time: None,
        },
        ..FaultPlan::default()
    });
    let port = serve(&cell).await;
    let mut c = client(port).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    ok(&mut c, CrclCommand::Dwell { dwell_time: 0.5 }).await;
    let why = fails(&mut c, CrclCommand::Dwell { dwell_time: 0.5 }).await;
    assert!(why.contains("arm fault"), "{why}");
    let silence = c
        .execute(CrclCommand::InitCanon, Duration::from_millis(300))
        .await;
    assert!(
        matches!(silence, Err(CrclError::Timeout { .. })),
        "{silence:?}"
    );
    assert!(cell.snapshot().arm_failed);
}

#[tokio::test]
async fn the_arm_fails_at_its_time_during_a_move() {
    let cell = cell(FaultPlan {
        arm_failure: ArmFailure {
            at_command: None,
            at_time: Some(2.0),
        },
        ..FaultPlan::default()
    });
    let port = serve(&cell).await;
    let mut c = client(port).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    let why = fails(&mut c, move_to(seen(&cell, "part_gripper_holder"), 1.0)).await;
    assert!(why.contains("sim time 2"), "{why}");
    let at = cell.status().tool.point;
    assert!(at[0] > 0.25 && at[0] < 8.0, "stopped part way: {at:?}");
}

#[tokio::test]
async fn vision_blacks_out_for_its_period() {
    let cell = cell(FaultPlan {
        vision_blackouts: vec![Blackout {
            from: 1.0,
            until: 3.0,
        }],
        ..FaultPlan::default()
    });
    let q = by_sku("stock_keeping_unit_part_b");
    assert_eq!(cell.vision().locate(&q).expect("before").len(), 1);
    let port = serve(&cell).await;
    let mut c = client(port).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    ok(&mut c, CrclCommand::Dwell { dwell_time: 1.5 }).await;
    assert!(matches!(
        cell.vision().locate(&q),
        Err(VisionError::Blackout { .. })
    ));
    assert!(cell.vision().is_faulty("part_b_1").is_err());
    ok(&mut c, CrclCommand::Dwell { dwell_time: 1.5 }).await;
    let after = cell.vision().locate(&q).expect("after");
    assert_eq!(after[0].timestamp, 3.0);
}

#[test]
fn vision_noise_is_seeded() {
    let plan = FaultPlan {
        seed: 5,
        vision_noise: VisionNoise {
            position_sigma: 0.002,
            angle_sigma: 0.01,
        },
        ..FaultPlan::default()
    };
    let q = by_sku("stock_keeping_unit_part_a");
    let a = cell(plan.clone()).vision().locate(&q).expect("a");
    let b = cell(plan).vision().locate(&q).expect("b");
    assert_eq!(a, b);
    let truth = [5.659, 1.1, 0.0001];
    let d: f64 = (0..3)
        .map(|i| (a[0].pose.point[i] - truth[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d > 0.0 && d < 0.02, "noise {d}");
}
