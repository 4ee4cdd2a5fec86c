//! The Init1 cell over real TCP with the crcl client: loading, a kitting sequence, CRCL
//! semantics, MOVE_ALL_RED_PEGS, and XSD validity of what the sim writes.

mod common;

use common::*;
use crcl::{CommandState, CrclCommand, CrclError, Document, LengthUnit};
use sim_cell::{FaultPlan, TimeScale};
use std::sync::{Arc, Mutex};

const PART_H: f64 = 0.15;
const TRAY_H: f64 = 0.15;
const TABLE_H: f64 = 0.5;

#[test]
fn init1_cell_loads() {
    let cell = cell(FaultPlan::default());
    let snap = cell.snapshot();
    assert_eq!(snap.effector.as_deref(), Some("tray_gripper"));
    assert_eq!(snap.objects["part_a_1"].on, "part_a_tray");
    assert_eq!(snap.objects["part_gripper"].on, "part_gripper_holder");
    let slots: Vec<&str> = snap
        .slots
        .iter()
        .filter(|s| s.tray == "kit_tray_1")
        .map(|s| s.slot.as_str())
        .collect();
    assert_eq!(
        slots.len(),
        4,
        "kit_design_a2b1c1 has four parts: {slots:?}"
    );
    assert!(snap.slots.iter().all(|s| s.part.is_none()));
    let p = snap.objects["part_a_1"].pose.point;
    assert!((p[0] - 5.659).abs() < 1e-9 && (p[1] - 1.1).abs() < 1e-9);
}

/// Init1's kit tray starts in the empty-tray box: carry it to the work table with the tray
/// gripper, swap to the part gripper, and kit part_a_1 into slot a_1, all in millimetres.
#[tokio::test]
async fn a_crcl_sequence_puts_a_part_in_a_kit_slot() {
    let cell = cell(FaultPlan::default());
    let port = serve(&cell).await;
    let mut c = client(port).await;
    let mm = 1000.0;
    ok(&mut c, CrclCommand::InitCanon).await;
    ok(&mut c, CrclCommand::SetLengthUnits(LengthUnit::Millimeter)).await;

    // The kit tray, from the supply box to the middle of the work table.
    let tray = seen(&cell, "kit_tray_1");
    ok(&mut c, move_to(above(tray, TRAY_H), mm)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 1.0 }).await;
    assert_eq!(cell.snapshot().held.as_deref(), Some("kit_tray_1"));
    let table = seen(&cell, "work_table_1");
    ok(&mut c, move_to(above(table, TABLE_H + TRAY_H + 0.01), mm)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 0.0 }).await;
    assert_eq!(cell.snapshot().objects["kit_tray_1"].on, "work_table_1");

    // Swap effectors at the changing station.
    ok(&mut c, move_to(seen(&cell, "tray_gripper_holder"), mm)).await;
    ok(&mut c, CrclCommand::OpenToolChanger).await;
    ok(&mut c, move_to(seen(&cell, "part_gripper_holder"), mm)).await;
    ok(&mut c, CrclCommand::CloseToolChanger).await;
    assert_eq!(cell.snapshot().effector.as_deref(), Some("part_gripper"));

    // Pick part_a_1 and place it in slot a_1 of the kit tray.
    let part = seen(&cell, "part_a_1");
    ok(&mut c, move_to(above(part, PART_H + 0.1), mm)).await;
    ok(&mut c, move_to(above(part, PART_H), mm)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 1.0 }).await;
    assert_eq!(cell.snapshot().held.as_deref(), Some("part_a_1"));
    let slot = cell
        .snapshot()
        .slots
        .iter()
        .find(|s| s.slot == "part_ref_and_pose_kit_a2b1c1_a_1")
        .map(|s| s.tray.clone())
        .expect("slot a_1");
    assert_eq!(slot, "kit_tray_1");
    let tray = seen(&cell, "kit_tray_1");
    let slot_at = [tray[0] - 0.14, tray[1] + 0.07, tray[2]];
    ok(&mut c, move_to(above(slot_at, PART_H + 0.005), mm)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 0.0 }).await;

    let snap = cell.snapshot();
    assert_eq!(
        snap.slot("kit_tray_1", "part_ref_and_pose_kit_a2b1c1_a_1"),
        Some("part_a_1")
    );
    assert_eq!(snap.objects["part_a_1"].on, "kit_tray_1");
    assert_eq!(snap.held, None);

    // The status speaks millimetres, as the client asked.
    let st = c.status().await.expect("status");
    let p = st.pose_status.expect("pose").pose.point;
    assert!((p.x - slot_at[0] * mm).abs() < 1e-6, "x = {} mm", p.x);
    let joints = st.joint_statuses.expect("joints").joints;
    assert_eq!(joints.len(), 6);
    ok(&mut c, CrclCommand::EndCanon).await;
}

#[tokio::test]
async fn failures_are_crcl_errors_and_the_connection_survives() {
    let cell = cell(FaultPlan::default());
    let port = serve(&cell).await;
    let mut c = client(port).await;
    let home = seen(&cell, "work_table_1");
    let why = fails(&mut c, move_to(above(home, 1.0), 1.0)).await;
    assert!(why.contains("InitCanon"), "{why}");
    ok(&mut c, CrclCommand::InitCanon).await;
    let why = fails(&mut c, move_to([0.0, 0.0, 50.0], 1.0)).await;
    assert!(why.contains("outside the robot's work volume"), "{why}");
    let mut long = down(above(home, 1.0), 1.0);
    long.x_axis.i = 2.0;
    let why = fails(
        &mut c,
        CrclCommand::MoveTo {
            move_straight: false,
            end_position: long,
        },
    )
    .await;
    assert!(why.contains("XAxis") && why.contains("unit"), "{why}");
    let mut skew = down(above(home, 1.0), 1.0);
    skew.z_axis = crcl::Vector::new(0.6, 0.0, -0.8);
    let why = fails(
        &mut c,
        CrclCommand::MoveTo {
            move_straight: false,
            end_position: skew,
        },
    )
    .await;
    assert!(why.contains("orthogonal"), "{why}");
    let why = fails(&mut c, CrclCommand::OpenToolChanger).await;
    assert!(why.contains("holder"), "{why}");
    let why = fails(&mut c, CrclCommand::CloseToolChanger).await;
    assert!(why.contains("already holds tray_gripper"), "{why}");
    // Still connected and working.
    ok(&mut c, move_to(above(home, 1.0), 1.0)).await;
    ok(&mut c, CrclCommand::EndCanon).await;
    let why = fails(&mut c, CrclCommand::Dwell { dwell_time: 0.1 }).await;
    assert!(why.contains("InitCanon"), "after EndCanon: {why}");
}

#[tokio::test]
async fn a_new_command_preempts_the_running_one() {
    let config = sim_cell::SimConfig {
        time_scale: TimeScale::Factor(10.0),
        ..sim_cell::SimConfig::default()
    };
    let cell = sim_cell::SimCell::load(&init1(), config).expect("Init1");
    let port = serve(&cell).await;
    let mut c = client(port).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    let start = cell.status().tool.point;
    // Several metres at 0.5 m/s: over a simulated minute, so it is surely still moving.
    let far = c.send(move_to([8.5, 1.0, 1.5], 1.0)).await.expect("send");
    let near = [start[0] + 0.05, start[1], start[2] - 0.05];
    let st = c
        .execute(move_to(near, 1.0), TIMEOUT)
        .await
        .expect("the second move runs");
    assert!(st.command_id > far);
    let at = cell.status().tool.point;
    assert!(
        (at[0] - near[0]).abs() < 1e-9 && (at[2] - near[2]).abs() < 1e-9,
        "{at:?}"
    );
    let st = c.status().await.expect("status");
    assert_eq!(st.command_status.command_state, CommandState::Done);
}

#[tokio::test]
async fn move_all_red_pegs_streams_without_a_protocol_error() {
    let cell = cell(FaultPlan::default());
    let port = serve(&cell).await;
    let mut c = client(port).await;
    let text = std::fs::read_to_string(test_peers::crcl_dir().join("MOVE_ALL_RED_PEGS.xml"))
        .expect("the program is in data/nist/crcl");
    let program = match crcl::decode_document(&text).expect("decodes") {
        Document::Program(p) => p,
        other => panic!("expected a program, got {}", other.kind()),
    };
    let (mut done, mut errors) = (0, 0);
    for cmd in program.commands() {
        match c.execute_command(cmd.clone(), TIMEOUT).await {
            Ok(_) => done += 1,
            Err(CrclError::CommandFailed { description, .. }) => {
                assert!(!description.is_empty(), "a CRCL_Error says why");
                errors += 1;
            }
            Err(e) => panic!("protocol error at command {}: {e}", cmd.id),
        }
    }
    assert_eq!(done + errors, program.commands().count());
    // Its poses are at z = -80 mm, below this cell's work volume.
    assert!(errors > 0 && done > 0, "done {done}, errors {errors}");
}

/// Record what the sim writes during a session with successes and failures, and validate
/// every status document against CRCLStatus.xsd.
#[tokio::test]
async fn every_status_on_the_wire_validates() {
    let cell = cell(FaultPlan::default());
    let port = serve(&cell).await;
    let record = Arc::new(Mutex::new(Vec::new()));
    let front = recording_proxy(port, record.clone()).await;
    let mut c = client(front).await;
    let _ = fails(&mut c, CrclCommand::Dwell { dwell_time: 0.1 }).await;
    ok(&mut c, CrclCommand::InitCanon).await;
    ok(&mut c, CrclCommand::SetLengthUnits(LengthUnit::Inch)).await;
    let tray = seen(&cell, "kit_tray_1");
    ok(&mut c, move_to(above(tray, TRAY_H), 1.0 / 0.0254)).await;
    ok(&mut c, CrclCommand::SetEndEffector { setting: 1.0 }).await;
    let _ = fails(&mut c, move_to([0.0, 0.0, 100.0], 1000.0)).await;
    ok(&mut c, CrclCommand::EndCanon).await;
    drop(c);

    let bytes = record.lock().expect("record").clone();
    let mut frames = crcl::FrameDecoder::new();
    frames.push(&bytes);
    let dir = tempfile::tempdir().expect("tempdir");
    let schema = test_peers::crcl_dir().join("CRCLStatus.xsd");
    let mut n = 0;
    while let Some(frame) = frames.next_frame() {
        let doc = frame.expect("the sim writes whole documents");
        let file = dir.path().join(format!("status{n}.xml"));
        std::fs::write(&file, &doc).expect("write sample");
        if let Err(e) = test_peers::xsd_valid(&schema, &file) {
            panic!("status {n} is not valid:\n{e}\n{doc}");
        }
        n += 1;
    }
    assert!(n >= 7, "one status per poll at least: {n}");
}
