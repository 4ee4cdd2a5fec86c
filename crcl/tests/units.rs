//! SetLengthUnits / SetAngleUnits change how later commands and statuses are read.

use crcl::*;

fn move_to(x: f64) -> CrclCommand {
    CrclCommand::MoveTo {
        move_straight: true,
        end_position: Pose::new(
            Point::new(x, 0.0, -80.0),
            Vector::new(1.0, 0.0, 0.0),
            Vector::new(0.0, 0.0, -1.0),
        ),
    }
}

fn end_x(cmd: &CrclCommand) -> f64 {
    match cmd {
        CrclCommand::MoveTo { end_position, .. } => end_position.point.x,
        other => panic!("not a MoveTo: {other:?}"),
    }
}

#[test]
fn later_commands_convert_to_si_and_init_canon_resets() {
    let mut units = Units::si();
    let mut cmds = vec![
        CrclCommand::InitCanon,
        move_to(0.5),
        CrclCommand::SetLengthUnits(LengthUnit::Millimeter),
        move_to(577.0),
        CrclCommand::SetAngleUnits(AngleUnit::Degree),
        CrclCommand::SetRotSpeed(Rate::absolute(90.0)),
        CrclCommand::SetTransSpeed(Rate::relative(0.5)),
        CrclCommand::InitCanon,
        move_to(2.0),
    ];
    for c in &mut cmds {
        units.command_to_si(c);
    }
    assert_eq!(end_x(&cmds[1]), 0.5);
    assert!((end_x(&cmds[3]) - 0.577).abs() < 1e-12);
    assert_eq!(
        cmds[5],
        CrclCommand::SetRotSpeed(Rate::absolute(std::f64::consts::FRAC_PI_2))
    );
    assert_eq!(cmds[6], CrclCommand::SetTransSpeed(Rate::relative(0.5)));
    assert_eq!(end_x(&cmds[8]), 2.0, "InitCanon resets to meter");
    assert_eq!(units, Units::si());
}

#[test]
fn status_goes_back_to_client_units() {
    let mut units = Units::si();
    units.command_to_si(&mut CrclCommand::SetLengthUnits(LengthUnit::Inch));
    units.command_to_si(&mut CrclCommand::SetAngleUnits(AngleUnit::Degree));
    let mut status = CrclStatus {
        joint_statuses: Some(JointStatuses {
            name: None,
            joints: vec![JointStatus {
                joint_number: 1,
                joint_position: Some(std::f64::consts::PI),
                ..JointStatus::default()
            }],
        }),
        pose_status: Some(PoseStatus {
            pose: Pose::new(
                Point::new(0.0254, 0.254, 0.0),
                Vector::new(1.0, 0.0, 0.0),
                Vector::new(0.0, 0.0, 1.0),
            ),
            ..PoseStatus::default()
        }),
        settings_status: Some(SettingsStatus::default()),
        ..CrclStatus::default()
    };
    units.status_from_si(&mut status);
    let p = &status.pose_status.as_ref().unwrap().pose.point;
    assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 10.0).abs() < 1e-12);
    let j = status.joint_statuses.as_ref().unwrap().joints[0].joint_position;
    assert!((j.unwrap() - 180.0).abs() < 1e-9);
    let s = status.settings_status.as_ref().unwrap();
    assert_eq!(s.length_unit_name, Some(LengthUnit::Inch));
    assert_eq!(s.angle_unit_name, Some(AngleUnit::Degree));
    // The axes are unit vectors and stay as they are.
    assert_eq!(
        status.pose_status.unwrap().pose.z_axis,
        Vector::new(0.0, 0.0, 1.0)
    );
}

#[test]
fn red_pegs_program_lands_in_metres() {
    let text =
        std::fs::read_to_string(test_peers::crcl_dir().join("MOVE_ALL_RED_PEGS.xml")).unwrap();
    let program = decode_program(&text).unwrap();
    let mut units = Units::si();
    let mut max_abs = 0.0f64;
    for cmd in program.commands() {
        let mut body = cmd.body.clone();
        units.command_to_si(&mut body);
        if let CrclCommand::MoveTo { end_position, .. } = &body {
            max_abs = max_abs
                .max(end_position.point.x.abs())
                .max(end_position.point.y.abs());
        }
    }
    assert_eq!(units.length, LengthUnit::Millimeter);
    assert!(
        max_abs > 0.1 && max_abs < 2.0,
        "poses in metres, got {max_abs}"
    );
}
