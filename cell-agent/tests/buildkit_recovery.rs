//! Recovery against sim-cell fault injection: a dropped part, a faulty part, a flipped part,
//! trays and parts moved away from the ontology, too few parts, and an arm failure.

mod common;

use std::time::Duration;

use cell_agent::buildkit::{BuildKitConfig, KitFailure, KitJob};
use cell_agent::plan;
use cell_agent::recovery::Cause;
use common::*;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use sim_cell::FaultPlan;
use sim_cell::faults::{ArmFailure, DropFault, Offset, PartChoice, Removal};

const INIT: &str = "kittingInstancesInit1.xml";
const GOAL: &str = "kittingInstancesGoal1.xml";

/// The shipped skill set's REJECT_LOCATION (constants.xml): the floor beside the work table.
fn reject_pose() -> Isometry3<f64> {
    Isometry3::from_parts(
        nalgebra::Translation3::new(0.5, -0.5, 0.3),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn config() -> BuildKitConfig {
    BuildKitConfig {
        max_recoveries: 4,
        ..BuildKitConfig::default()
    }
}

/// Carrying moves 1 to 3 carry the kit tray (take-kitTray's last move, place-kitTray's
/// two); move 4 lifts the first part out of its tray and move 5 carries it towards the kit,
/// where it is dropped on the way. Recovery tells the drop apart (the part moved, and is
/// neither held nor in a slot), and the replan from the sensed state picks it up where it fell
/// with the shipped retrieve-part and puts it in the kit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_part_is_picked_up_where_it_fell_and_placed() {
    let faults = FaultPlan {
        drop: DropFault {
            at_move: Some(5),
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    let mut rig = rig(INIT, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let Built {
        steps,
        report,
        recoveries,
    } = built(outcome, &rig.events);
    assert!(recoveries >= 1, "the drop was noticed and recovered from");
    assert!(report.complete(), "{report:#?}");
    let events = rig.events.events();
    let dropped = events
        .iter()
        .filter_map(|e| e.recovery.as_ref())
        .find(|r| r.cause == Cause::DroppedPart as i32)
        .map(|r| r.part.clone())
        .expect("a recovery names the drop as its cause");
    assert!(
        steps
            .iter()
            .any(|s| s.action == "retrieve-part" && s.args.contains(&dropped)),
        "{dropped} was picked up again: {steps:#?}"
    );
    // Init1 has no spare part: the kit is full because the dropped part is in it.
    let snap = rig.sim.snapshot();
    let in_kit: Vec<String> = snap
        .slots
        .iter()
        .filter(|s| s.tray == report.tray)
        .filter_map(|s| s.part.clone())
        .collect();
    assert_eq!(in_kit.len(), 4, "{:#?}", snap.slots);
    assert!(in_kit.contains(&dropped), "{in_kit:?}");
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
    let Err(KitFailure::Blocked { missing, .. }) = &outcome else {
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
    let Err(KitFailure::Faulted { state_description }) = &outcome else {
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

/// The kit job of Goal1 with the plan kb-store would send: planned from the files, before
/// anything is sensed (so it may name a part that turns out bad).
fn job_planned_from_files(init: &std::path::Path, skills: &ontology::skill::SkillSet) -> KitJob {
    let mut j = job(GOAL);
    let init = ontology::workstation::load_file(init).expect("init loads");
    let problem = plan::problem(skills, &init, &j.goal).expect("problem");
    j.plan = Some(plan::solve(skills, &problem, Duration::from_secs(60)).expect("a plan"));
    j
}

/// The second part of SKU a the plan takes (the planner is deterministic; choosing the bad
/// part from the plan keeps the test about a part the plan really uses).
fn second_a_part(job: &KitJob) -> String {
    let taken: Vec<&String> = job
        .plan
        .iter()
        .flatten()
        .filter(|s| s.action == "take-part")
        .filter_map(|s| s.args.get(1))
        .filter(|p| p.starts_with("part_a"))
        .collect();
    taken
        .get(1)
        .map(|p| (*p).clone())
        .expect("the plan takes two a parts")
}

/// A bad part the plan names is told apart by its `cause`, set aside at the skill set's
/// REJECT_LOCATION by set-aside-part, and another of its SKU goes into the kit.
async fn rejected_and_replaced(faults: impl Fn(&str) -> FaultPlan, extra: &[&str], cause: Cause) {
    let dir = tempfile::tempdir().expect("temp dir");
    let init = init1_with_spare_a(dir.path());
    let set = skills(extra);
    let planned = job_planned_from_files(&init, &set);
    let bad = second_a_part(&planned);
    let mut rig = rig_at(&init, faults(&bad), set, config()).await;
    let outcome = rig.agent.build_kit(&planned).await;
    let Built {
        steps,
        report,
        recoveries,
    } = built(outcome, &rig.events);
    assert!(report.complete(), "{report:#?}");
    assert!(recoveries >= 1, "the bad part was recovered from");
    assert!(
        !steps
            .iter()
            .any(|s| s.action == "place-part" && s.args.contains(&bad)),
        "{bad} was never placed: {steps:#?}"
    );
    assert!(
        steps
            .iter()
            .any(|s| s.action == "set-aside-part" && s.args.contains(&bad)),
        "{bad} was set aside by the skill: {steps:#?}"
    );
    let events = rig.events.events();
    assert!(
        events.iter().filter_map(|e| e.recovery.as_ref()).any(|r| {
            r.cause == cause as i32 && r.part == bad && r.detail.contains("set aside")
        }),
        "a recovery names {bad} and {cause:?}"
    );
    // The sim agrees: the part lies at the reject location, and every slot of the kit is
    // filled with another part.
    let snap = rig.sim.snapshot();
    let [x, y, _] = snap.objects[&bad].pose.point;
    let reject = reject_pose().translation.vector;
    assert!(
        (x - reject.x).hypot(y - reject.y) < 0.05,
        "{bad} lies at the reject location: {:#?}",
        snap.objects[&bad]
    );
    let in_kit: Vec<_> = snap
        .slots
        .iter()
        .filter(|s| s.tray == "kit_tray_1")
        .filter_map(|s| s.part.clone())
        .collect();
    assert_eq!(in_kit.len(), 4, "{:#?}", snap.slots);
    assert!(!in_kit.contains(&bad), "{in_kit:?}");
}

/// A faulty part fails inspection (the inspect-part document's Quality-Ok observable) while
/// held: it is put at the reject location and another part of its SKU goes into the kit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_faulty_part_is_rejected_and_another_of_its_sku_taken() {
    let faults = |bad: &str| FaultPlan {
        faulty_parts: PartChoice {
            names: vec![bad.to_string()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    rejected_and_replaced(faults, &[&inspect_part()], Cause::FaultyPart).await;
}

/// A flipped part is caught by the shipped take-part's upright precondition (ARIAC's rule),
/// before the gripper touches it: it is picked out of its tray, set aside, and another of
/// its SKU taken.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flipped_part_is_caught_before_it_is_taken_and_set_aside() {
    let faults = |bad: &str| FaultPlan {
        flipped_parts: PartChoice {
            names: vec![bad.to_string()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    rejected_and_replaced(faults, &[], Cause::FlippedPart).await;
}

/// Planned from the sensed state, a flipped part is never chosen at all.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_from_the_sensed_state_never_takes_a_flipped_part() {
    let dir = tempfile::tempdir().expect("temp dir");
    let init = init1_with_spare_a(dir.path());
    let faults = FaultPlan {
        flipped_parts: PartChoice {
            names: vec!["part_a_2".into()],
            probability: 0.0,
        },
        ..FaultPlan::default()
    };
    let mut rig = rig_at(&init, faults, skills(&[]), config()).await;
    let outcome = rig.agent.build_kit(&job(GOAL)).await;
    let Built { steps, report, .. } = built(outcome, &rig.events);
    assert!(report.complete(), "{report:#?}");
    assert!(
        !steps.iter().any(|s| s.args.iter().any(|a| a == "part_a_2")),
        "{steps:#?}"
    );
}
