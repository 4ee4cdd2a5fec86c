//! One instance of every command type, and statuses with every section, encode to documents
//! that xmllint accepts against NIST's XSDs and decode back to the same values.

use crcl::*;

fn pose(x: f64) -> Pose {
    Pose::new(
        Point::new(x, -2.5, 0.00001),
        Vector::new(1.0, 0.0, 1.2246467991473532e-16),
        Vector::new(0.0, 0.0, -1.0),
    )
}

fn tolerance() -> PoseTolerance {
    PoseTolerance {
        name: Some("tol".into()),
        x_point_tolerance: Some(0.001),
        y_point_tolerance: Some(0.001),
        z_point_tolerance: None,
        x_axis_tolerance: Some(0.0017453292519943296),
        z_axis_tolerance: Some(1e-7),
    }
}

fn joint_tolerances() -> JointPositionsTolerances {
    JointPositionsTolerances {
        name: None,
        settings: vec![JointPositionToleranceSetting {
            name: None,
            joint_number: 1,
            joint_position_tolerance: 0.01,
        }],
    }
}

fn guard() -> Guard {
    Guard {
        name: Some("ft guard".into()),
        sensor_id: "ForceTorqueSim".into(),
        sub_field: Some("Fz".into()),
        limit_type: GuardLimit::IncreaseOverLimit,
        limit_value: 10.0,
        recheck_time_micro_seconds: Some(5000),
        check_count: Some(3),
        last_check_time: Some(1620650441159),
        last_check_value: Some(-0.5),
        require_trigger: Some(true),
        error_on_trigger: Some(false),
    }
}

/// Names every variant, so adding one to `CrclCommand` without a sample fails to compile.
fn variant_index(c: &CrclCommand) -> usize {
    use CrclCommand::*;
    match c {
        InitCanon => 0,
        EndCanon => 1,
        ActuateJoints { .. } => 2,
        CloseToolChanger => 3,
        OpenToolChanger => 4,
        ConfigureJointReports { .. } => 5,
        ConfigureStatusReport(_) => 6,
        DisableGripper { .. } => 7,
        DisableRobotParameterStatus { .. } => 8,
        DisableSensor { .. } => 9,
        Dwell { .. } => 10,
        EnableGripper { .. } => 11,
        EnableRobotParameterStatus { .. } => 12,
        EnableSensor { .. } => 13,
        GetStatus => 14,
        LoopBlockStart { .. } => 15,
        LoopBlockEnd { .. } => 16,
        Message { .. } => 17,
        MoveScrew(_) => 18,
        MoveThroughTo { .. } => 19,
        MoveTo { .. } => 20,
        RunProgram { .. } => 21,
        SetAngleUnits(_) => 22,
        SetDefaultJointPositionsTolerances(_) => 23,
        SetEndEffectorParameters(_) => 24,
        SetEndEffector { .. } => 25,
        SetEndPoseTolerance(_) => 26,
        SetForceUnits(_) => 27,
        SetIntermediatePoseTolerance(_) => 28,
        SetLengthUnits(_) => 29,
        SetMotionCoordination { .. } => 30,
        SetRobotParameters(_) => 31,
        SetRotAccel(_) => 32,
        SetRotSpeed(_) => 33,
        SetTorqueUnits(_) => 34,
        SetTransAccel(_) => 35,
        SetTransSpeed(_) => 36,
        StopMotion(_) => 37,
    }
}

const VARIANTS: usize = 38;

fn every_command() -> Vec<CrclCommand> {
    use CrclCommand::*;
    let mut waypoint = pose(3.0);
    waypoint.set = Some(Box::new(PoseSettings {
        coordinated: true,
        trans_speed: Some(Rate::absolute(0.25)),
        rot_speed: Some(Rate::relative(0.5)),
        trans_accel: Some(Rate::relative(1.0)),
        rot_accel: Some(Rate::absolute(2.0)),
        tolerance: Some(tolerance()),
    }));
    vec![
        InitCanon,
        EndCanon,
        ActuateJoints {
            actuate_joints: vec![
                ActuateJoint {
                    name: None,
                    joint_number: 1,
                    joint_position: 0.5,
                    joint_details: JointDetails::SpeedAccel {
                        name: None,
                        joint_speed: Some(1.0),
                        joint_accel: None,
                    },
                },
                ActuateJoint {
                    name: Some("j2".into()),
                    joint_number: 2,
                    joint_position: -0.5,
                    joint_details: JointDetails::ForceTorque {
                        name: None,
                        setting: Some(3.0),
                        change_rate: Some(0.1),
                    },
                },
            ],
            joint_tolerances: Some(joint_tolerances()),
        },
        CloseToolChanger,
        OpenToolChanger,
        ConfigureJointReports {
            reset_all: true,
            reports: vec![ConfigureJointReport {
                name: None,
                joint_number: 1,
                report_position: true,
                report_torque_or_force: false,
                report_velocity: true,
            }],
        },
        ConfigureStatusReport(StatusReportSelection {
            joint_statuses: true,
            pose_status: true,
            gripper_status: false,
            settings_status: true,
            sensors_status: false,
            guards_status: true,
        }),
        DisableGripper {
            gripper_name: "part_gripper".into(),
        },
        DisableRobotParameterStatus {
            robot_parameter_name: "payload".into(),
        },
        DisableSensor {
            sensor_id: "cam1".into(),
        },
        Dwell { dwell_time: 0.25 },
        EnableGripper {
            gripper_name: "part_gripper".into(),
            options: vec![ParameterSetting::new("force", "20")],
        },
        EnableRobotParameterStatus {
            robot_parameter_name: "payload".into(),
        },
        EnableSensor {
            sensor_id: "cam1".into(),
            options: vec![ParameterSetting::new("rate", "30")],
        },
        GetStatus,
        LoopBlockStart {
            loop_name: "outer".into(),
        },
        LoopBlockEnd {
            loop_name: "outer".into(),
            max_count: 3,
        },
        Message {
            message: "  hello <robot> & \"operator\"  ".into(),
        },
        MoveScrew(crcl::MoveScrew {
            start_position: Some(pose(1.0)),
            axis_point: Some(Point::new(1.0, 2.0, 3.0)),
            axial_distance_free: Some(0.01),
            axial_distance_screw: 0.02,
            turn: std::f64::consts::TAU,
        }),
        MoveThroughTo {
            move_straight: true,
            waypoints: vec![pose(1.0), waypoint],
            num_positions: 2,
        },
        MoveTo {
            move_straight: false,
            end_position: pose(0.5),
        },
        RunProgram {
            program_text: "<CRCLProgram/>".into(),
        },
        SetAngleUnits(AngleUnit::Degree),
        SetDefaultJointPositionsTolerances(joint_tolerances()),
        SetEndEffectorParameters(vec![ParameterSetting::new("mode", "vacuum")]),
        SetEndEffector { setting: 1.0 },
        SetEndPoseTolerance(tolerance()),
        SetForceUnits(ForceUnit::Pound),
        SetIntermediatePoseTolerance(tolerance()),
        SetLengthUnits(LengthUnit::Millimeter),
        SetMotionCoordination { coordinated: true },
        SetRobotParameters(vec![ParameterSetting::new("speedOverride", "50")]),
        SetRotAccel(Rate::absolute(1.5)),
        SetRotSpeed(Rate::relative(0.75)),
        SetTorqueUnits(TorqueUnit::FootPound),
        SetTransAccel(Rate::relative(0.1)),
        SetTransSpeed(Rate::absolute(200.0)),
        StopMotion(StopCondition::Fast),
    ]
}

fn assert_valid(xsd: &str, file_name: &str, text: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(file_name);
    std::fs::write(&path, text).unwrap();
    test_peers::xsd_valid(&test_peers::crcl_dir().join(xsd), &path)
        .unwrap_or_else(|e| panic!("{file_name} invalid: {e}\n{text}"));
}

#[test]
fn every_command_type_encodes_valid_and_round_trips() {
    let commands = every_command();
    let mut seen = [false; VARIANTS];
    for (i, body) in commands.into_iter().enumerate() {
        seen[variant_index(&body)] = true;
        let mut command = Command::new(i as i64 + 1, body);
        if i % 3 == 0 {
            command.guards.push(guard());
            command.name = Some(format!("cmd {i}"));
        }
        let mut instance = CommandInstance::new(command);
        if i % 2 == 0 {
            instance.program_file = Some("all.xml".into());
            instance.program_index = Some(i as i32);
            instance.program_length = Some(VARIANTS as i32);
        }
        let text = encode_command_instance(&instance);
        let name = format!("{}.xml", instance.command.body.type_name());
        assert_valid("CRCLCommandInstance.xsd", &name, &text);
        assert_eq!(decode_command_instance(&text).unwrap(), instance, "{name}");
    }
    assert!(seen.iter().all(|s| *s), "a variant has no sample");
}

#[test]
fn program_of_every_middle_command_is_valid() {
    let middle_commands = every_command()
        .into_iter()
        .filter(CrclCommand::is_middle)
        .enumerate()
        .map(|(i, b)| Command::new(i as i64 + 2, b))
        .collect();
    let program = Program {
        name: Some("everything".into()),
        init_canon: Command::new(1, CrclCommand::InitCanon),
        middle_commands,
        end_canon: Command::new(99, CrclCommand::EndCanon),
    };
    let text = encode_program(&program).unwrap();
    assert_valid("CRCLProgramInstance.xsd", "program.xml", &text);
    assert_eq!(decode_program(&text).unwrap(), program);
}

#[test]
fn program_with_misplaced_canon_is_refused() {
    let program = Program {
        name: None,
        init_canon: Command::new(1, CrclCommand::EndCanon),
        middle_commands: vec![],
        end_canon: Command::new(2, CrclCommand::EndCanon),
    };
    let err = encode_program(&program).unwrap_err();
    assert!(err.to_string().contains("InitCanon"), "{err}");
}

fn sensor<T>(id: &str, reading: T) -> SensorStatus<T> {
    SensorStatus {
        name: None,
        sensor_id: id.into(),
        read_count: 4,
        last_read_time: 1620650441159,
        parameter_settings: vec![ParameterSetting::new("gain", "2")],
        reading,
    }
}

fn full_status(gripper: GripperKind) -> CrclStatus {
    let rate = AbsoluteRate {
        name: None,
        setting: 0.5,
    };
    let fraction = RelativeRate {
        name: None,
        fraction: 0.5,
    };
    CrclStatus {
        name: Some("status".into()),
        command_status: CommandStatus {
            name: None,
            command_id: 7,
            status_id: 42,
            command_state: CommandState::Error,
            state_description: Some("pose unreachable".into()),
            program_file: Some("p.xml".into()),
            program_index: Some(3),
            program_length: Some(10),
            override_percent: Some(100),
        },
        joint_statuses: Some(JointStatuses {
            name: None,
            joints: (1..=6)
                .map(|n| JointStatus {
                    name: None,
                    joint_number: n,
                    joint_position: Some(n as f64 * 0.1),
                    joint_torque_or_force: (n == 2).then_some(3.7),
                    joint_velocity: Some(0.0),
                })
                .collect(),
        }),
        pose_status: Some(PoseStatus {
            name: None,
            pose: pose(0.1),
            twist: Some(Twist {
                name: None,
                linear_velocity: Vector::new(0.1, 0.0, 0.0),
                angular_velocity: Vector::new(0.0, 0.0, 0.2),
            }),
            wrench: Some(Wrench {
                name: None,
                force: Vector::new(0.0, 0.0, -9.81),
                moment: Vector::new(0.0, 0.0, 0.0),
            }),
            configuration: Some("elbow up".into()),
        }),
        gripper_status: Some(GripperStatus {
            name: None,
            gripper_name: "part_gripper".into(),
            options: vec![ParameterSetting::new("force", "20")],
            holding_object: Some(true),
            kind: gripper,
        }),
        settings_status: Some(SettingsStatus {
            name: None,
            angle_unit_name: Some(AngleUnit::Radian),
            end_effector_parameter_settings: vec![ParameterSetting::new("mode", "grip")],
            end_effector_setting: Some(0.0),
            force_unit_name: Some(ForceUnit::Newton),
            joint_limits: vec![JointLimit {
                name: None,
                joint_number: 1,
                joint_min_position: Some(-3.1),
                joint_max_position: Some(3.1),
                joint_max_torque_or_force: None,
                joint_max_velocity: Some(2.0),
            }],
            intermediate_pose_tolerance: Some(tolerance()),
            length_unit_name: Some(LengthUnit::Meter),
            max_cartesian_limit: Some(Point::new(2.0, 2.0, 2.0)),
            min_cartesian_limit: Some(Point::new(-2.0, -2.0, 0.0)),
            motion_coordinated: Some(false),
            end_pose_tolerance: Some(tolerance()),
            robot_parameter_settings: vec![ParameterSetting::new("payload", "1.5")],
            rot_accel_absolute: Some(rate.clone()),
            rot_accel_relative: Some(fraction.clone()),
            rot_speed_absolute: Some(rate.clone()),
            rot_speed_relative: Some(fraction.clone()),
            torque_unit_name: Some(TorqueUnit::NewtonMeter),
            trans_accel_absolute: Some(rate.clone()),
            trans_accel_relative: Some(fraction.clone()),
            trans_speed_absolute: Some(rate),
            trans_speed_relative: Some(fraction),
            joint_tolerances: Some(joint_tolerances()),
        }),
        sensor_statuses: Some(SensorStatuses {
            name: None,
            on_off: vec![sensor("door", true)],
            scalar: vec![sensor("temp", 21.5)],
            count: vec![sensor("parts", 12)],
            force_torque: vec![sensor(
                "ft",
                ForceTorque {
                    fx: 1.0,
                    fy: 2.0,
                    fz: 3.0,
                    tx: 0.1,
                    ty: 0.2,
                    tz: 0.3,
                },
            )],
        }),
        guards_statuses: Some(GuardsStatuses {
            name: None,
            guards: vec![guard()],
            trigger_count: 1,
            trigger_stop_time_micros: 5000,
            trigger_value: Some(510.00000000003433),
            trigger_pose: Some(pose(-0.18)),
        }),
    }
}

#[test]
fn statuses_with_every_section_and_gripper_kind_are_valid() {
    let grippers = [
        ("parallel", GripperKind::Parallel { separation: 0.044 }),
        ("vacuum", GripperKind::Vacuum { is_powered: true }),
        (
            "three_finger",
            GripperKind::ThreeFinger(ThreeFinger {
                finger1_position: Some(0.5),
                finger2_position: Some(0.25),
                finger3_position: None,
                finger1_force: Some(1.0),
                finger2_force: None,
                finger3_force: Some(2.0),
            }),
        ),
    ];
    for (label, kind) in grippers {
        let status = full_status(kind);
        let text = encode_status(&status);
        assert_valid("CRCLStatus.xsd", &format!("{label}.xml"), &text);
        assert_eq!(decode_status(&text).unwrap(), status, "{label}");
    }
}

#[test]
fn minimal_status_is_valid() {
    let status = CrclStatus::default();
    let text = encode_status(&status);
    assert_valid("CRCLStatus.xsd", "minimal.xml", &text);
    assert_eq!(decode_status(&text).unwrap(), status);
}
