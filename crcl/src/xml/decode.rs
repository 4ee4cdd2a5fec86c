//! Reading CRCL types from the element tree, enforcing XSD element order.

use super::tree::{Cursor, Node};
use crate::error::DecodeError;
use crate::types::*;

/// A type read from one complex element.
pub trait Decode: Sized {
    /// Read `self` from the element under `c`; the caller checks nothing is left over.
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError>;
}

/// Reads a whole element as `T`, checking that no unexpected children remain.
pub fn read<T: Decode>(parent: &Cursor<'_>, node: &Node) -> Result<T, DecodeError> {
    let mut c = parent.child(node);
    let v = T::decode(&mut c)?;
    c.end()?;
    Ok(v)
}

/// Cursor helpers for complex children.
pub trait Complex {
    /// A required complex child.
    fn req<T: Decode>(&mut self, name: &str) -> Result<T, DecodeError>;
    /// An optional complex child.
    fn opt<T: Decode>(&mut self, name: &str) -> Result<Option<T>, DecodeError>;
    /// Zero or more complex children.
    fn many<T: Decode>(&mut self, name: &str) -> Result<Vec<T>, DecodeError>;
}

impl Complex for Cursor<'_> {
    fn req<T: Decode>(&mut self, name: &str) -> Result<T, DecodeError> {
        let node = self.req_node(name)?;
        read(self, node)
    }

    fn opt<T: Decode>(&mut self, name: &str) -> Result<Option<T>, DecodeError> {
        match self.opt_node(name) {
            Some(node) => read(self, node).map(Some),
            None => Ok(None),
        }
    }

    fn many<T: Decode>(&mut self, name: &str) -> Result<Vec<T>, DecodeError> {
        let nodes = self.many_nodes(name);
        nodes.into_iter().map(|n| read(self, n)).collect()
    }
}

/// The `xsi:type` of the element, which must be one of `allowed`.
fn xsi_type<'a>(c: &Cursor<'a>, allowed: &[&str]) -> Result<&'a str, DecodeError> {
    let found = c.node().xsi_type.as_deref().unwrap_or("");
    if allowed.contains(&found) {
        Ok(found)
    } else {
        Err(DecodeError::BadType {
            path: c.path.clone(),
            found: found.to_owned(),
            expected: allowed.join(", "),
        })
    }
}

/// Fails unless the list has at least one item (XSD `maxOccurs="unbounded"` with min 1).
fn non_empty<T>(c: &Cursor<'_>, name: &str, v: Vec<T>) -> Result<Vec<T>, DecodeError> {
    if v.is_empty() {
        return Err(DecodeError::Missing {
            path: c.path.clone(),
            element: name.to_owned(),
        });
    }
    Ok(v)
}

impl Decode for Point {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(Point {
            name: c.name()?,
            x: c.req_val("X")?,
            y: c.req_val("Y")?,
            z: c.req_val("Z")?,
        })
    }
}

impl Decode for Vector {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(Vector {
            name: c.name()?,
            i: c.req_val("I")?,
            j: c.req_val("J")?,
            k: c.req_val("K")?,
        })
    }
}

impl Decode for Pose {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        let with_set = match c.node().xsi_type.as_deref() {
            None => false,
            Some(_) => xsi_type(c, &["PoseType", "PoseAndSetType"])? == "PoseAndSetType",
        };
        let name = c.name()?;
        let point = c.req("Point")?;
        let x_axis = c.req("XAxis")?;
        let z_axis = c.req("ZAxis")?;
        let set = if with_set {
            Some(Box::new(PoseSettings {
                coordinated: c.req_val("Coordinated")?,
                trans_speed: c.opt("TransSpeed")?,
                rot_speed: c.opt("RotSpeed")?,
                trans_accel: c.opt("TransAccel")?,
                rot_accel: c.opt("RotAccel")?,
                tolerance: c.opt("Tolerance")?,
            }))
        } else {
            None
        };
        Ok(Pose {
            name,
            point,
            x_axis,
            z_axis,
            set,
        })
    }
}

impl Decode for Twist {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(Twist {
            name: c.name()?,
            linear_velocity: c.req("LinearVelocity")?,
            angular_velocity: c.req("AngularVelocity")?,
        })
    }
}

impl Decode for Wrench {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(Wrench {
            name: c.name()?,
            force: c.req("Force")?,
            moment: c.req("Moment")?,
        })
    }
}

impl Decode for PoseTolerance {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(PoseTolerance {
            name: c.name()?,
            x_point_tolerance: c.opt_val("XPointTolerance")?,
            y_point_tolerance: c.opt_val("YPointTolerance")?,
            z_point_tolerance: c.opt_val("ZPointTolerance")?,
            x_axis_tolerance: c.opt_val("XAxisTolerance")?,
            z_axis_tolerance: c.opt_val("ZAxisTolerance")?,
        })
    }
}

impl Decode for ParameterSetting {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(ParameterSetting {
            name: c.name()?,
            parameter_name: c.req_token("ParameterName")?,
            parameter_value: c.req_token("ParameterValue")?,
        })
    }
}

impl Decode for AbsoluteRate {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(AbsoluteRate {
            name: c.name()?,
            setting: c.req_val("Setting")?,
        })
    }
}

impl Decode for RelativeRate {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(RelativeRate {
            name: c.name()?,
            fraction: c.req_val("Fraction")?,
        })
    }
}

/// The element name is the quantity; the xsi:type must be `<name>AbsoluteType` or `...Relative`.
impl Decode for Rate {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        let tag = &c.node().name;
        let absolute = format!("{tag}AbsoluteType");
        let relative = format!("{tag}RelativeType");
        if xsi_type(c, &[&absolute, &relative])? == absolute {
            AbsoluteRate::decode(c).map(Rate::Absolute)
        } else {
            RelativeRate::decode(c).map(Rate::Relative)
        }
    }
}

impl Decode for JointPositionToleranceSetting {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(JointPositionToleranceSetting {
            name: c.name()?,
            joint_number: c.req_val("JointNumber")?,
            joint_position_tolerance: c.req_val("JointPositionTolerance")?,
        })
    }
}

impl Decode for JointPositionsTolerances {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        let name = c.name()?;
        let settings = c.many("Setting")?;
        Ok(JointPositionsTolerances {
            name,
            settings: non_empty(c, "Setting", settings)?,
        })
    }
}

impl Decode for Guard {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(Guard {
            name: c.name()?,
            sensor_id: c.req_token("SensorID")?,
            sub_field: c.opt_token("SubField"),
            limit_type: c.req_val("LimitType")?,
            limit_value: c.req_val("LimitValue")?,
            recheck_time_micro_seconds: c.opt_val("RecheckTimeMicroSeconds")?,
            check_count: c.opt_val("CheckCount")?,
            last_check_time: c.opt_val("LastCheckTime")?,
            last_check_value: c.opt_val("LastCheckValue")?,
            require_trigger: c.opt_val("RequireTrigger")?,
            error_on_trigger: c.opt_val("ErrorOnTrigger")?,
        })
    }
}

impl Decode for ActuateJoint {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(ActuateJoint {
            name: c.name()?,
            joint_number: c.req_val("JointNumber")?,
            joint_position: c.req_val("JointPosition")?,
            joint_details: c.req("JointDetails")?,
        })
    }
}

impl Decode for JointDetails {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        let t = xsi_type(c, &["JointSpeedAccelType", "JointForceTorqueType"])?;
        let name = c.name()?;
        Ok(if t == "JointSpeedAccelType" {
            JointDetails::SpeedAccel {
                name,
                joint_speed: c.opt_val("JointSpeed")?,
                joint_accel: c.opt_val("JointAccel")?,
            }
        } else {
            JointDetails::ForceTorque {
                name,
                setting: c.opt_val("Setting")?,
                change_rate: c.opt_val("ChangeRate")?,
            }
        })
    }
}

impl Decode for ConfigureJointReport {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(ConfigureJointReport {
            name: c.name()?,
            joint_number: c.req_val("JointNumber")?,
            report_position: c.req_val("ReportPosition")?,
            report_torque_or_force: c.req_val("ReportTorqueOrForce")?,
            report_velocity: c.req_val("ReportVelocity")?,
        })
    }
}

/// Every command xsi:type this crate knows, in CRCLCommands.xsd order.
const COMMAND_TYPES: &[&str] = &[
    "InitCanonType",
    "EndCanonType",
    "ActuateJointsType",
    "CloseToolChangerType",
    "ConfigureJointReportsType",
    "ConfigureStatusReportType",
    "DisableGripperType",
    "DisableRobotParameterStatusType",
    "DisableSensorType",
    "DwellType",
    "EnableGripperType",
    "EnableRobotParameterStatusType",
    "EnableSensorType",
    "GetStatusType",
    "LoopBlockEndType",
    "LoopBlockStartType",
    "MessageType",
    "MoveScrewType",
    "MoveThroughToType",
    "MoveToType",
    "OpenToolChangerType",
    "RunProgramType",
    "SetAngleUnitsType",
    "SetDefaultJointPositonsTolerancesType",
    "SetEndEffectorParametersType",
    "SetEndEffectorType",
    "SetEndPoseToleranceType",
    "SetForceUnitsType",
    "SetIntermediatePoseToleranceType",
    "SetLengthUnitsType",
    "SetMotionCoordinationType",
    "SetRobotParametersType",
    "SetRotAccelType",
    "SetRotSpeedType",
    "SetTorqueUnitsType",
    "SetTransAccelType",
    "SetTransSpeedType",
    "StopMotionType",
];

/// Reads a command element; `fixed` is the type of a program's InitCanon/EndCanon slot.
pub fn decode_command(
    parent: &Cursor<'_>,
    node: &Node,
    fixed: Option<&str>,
) -> Result<Command, DecodeError> {
    let mut c = parent.child(node);
    let type_name = match (fixed, node.xsi_type.as_deref()) {
        (Some(f), None) => f,
        (Some(f), Some(_)) => xsi_type(&c, &[f])?,
        (None, _) => xsi_type(&c, COMMAND_TYPES)?,
    };
    let name = c.name()?;
    let id = c.req_val("CommandID")?;
    let guards = c.many("Guard")?;
    let body = decode_body(&mut c, type_name)?;
    c.end()?;
    Ok(Command {
        name,
        id,
        guards,
        body,
    })
}

/// The elements a command subtype adds after CommandID and Guard.
fn decode_body(c: &mut Cursor<'_>, type_name: &str) -> Result<CrclCommand, DecodeError> {
    use CrclCommand as C;
    Ok(match type_name {
        "InitCanonType" => C::InitCanon,
        "EndCanonType" => C::EndCanon,
        "CloseToolChangerType" => C::CloseToolChanger,
        "OpenToolChangerType" => C::OpenToolChanger,
        "GetStatusType" => C::GetStatus,
        "ActuateJointsType" => {
            let joints = c.many("ActuateJoint")?;
            C::ActuateJoints {
                actuate_joints: non_empty(c, "ActuateJoint", joints)?,
                joint_tolerances: c.opt("JointTolerances")?,
            }
        }
        "ConfigureJointReportsType" => C::ConfigureJointReports {
            reset_all: c.req_val("ResetAll")?,
            reports: c.many("ConfigureJointReport")?,
        },
        "ConfigureStatusReportType" => C::ConfigureStatusReport(StatusReportSelection {
            joint_statuses: c.req_val("ReportJointStatuses")?,
            pose_status: c.req_val("ReportPoseStatus")?,
            gripper_status: c.req_val("ReportGripperStatus")?,
            settings_status: c.req_val("ReportSettingsStatus")?,
            sensors_status: c.req_val("ReportSensorsStatus")?,
            guards_status: c.req_val("ReportGuardsStatus")?,
        }),
        "DisableGripperType" => C::DisableGripper {
            gripper_name: c.req_token("GripperName")?,
        },
        "DisableRobotParameterStatusType" => C::DisableRobotParameterStatus {
            robot_parameter_name: c.req_token("RobotParameterName")?,
        },
        "DisableSensorType" => C::DisableSensor {
            sensor_id: c.req_token("SensorID")?,
        },
        "DwellType" => C::Dwell {
            dwell_time: c.req_val("DwellTime")?,
        },
        "EnableGripperType" => C::EnableGripper {
            gripper_name: c.req_token("GripperName")?,
            options: c.many("GripperOption")?,
        },
        "EnableRobotParameterStatusType" => C::EnableRobotParameterStatus {
            robot_parameter_name: c.req_token("RobotParameterName")?,
        },
        "EnableSensorType" => C::EnableSensor {
            sensor_id: c.req_token("SensorID")?,
            options: c.many("SensorOption")?,
        },
        "LoopBlockStartType" => C::LoopBlockStart {
            loop_name: c.req_val("LoopName")?,
        },
        "LoopBlockEndType" => C::LoopBlockEnd {
            loop_name: c.req_val("LoopName")?,
            max_count: c.req_val("MaxCount")?,
        },
        "MessageType" => C::Message {
            message: c.req_val("Message")?,
        },
        "MoveScrewType" => C::MoveScrew(MoveScrew {
            start_position: c.opt("StartPosition")?,
            axis_point: c.opt("AxisPoint")?,
            axial_distance_free: c.opt_val("AxialDistanceFree")?,
            axial_distance_screw: c.req_val("AxialDistanceScrew")?,
            turn: c.req_val("Turn")?,
        }),
        "MoveThroughToType" => {
            let move_straight = c.req_val("MoveStraight")?;
            let waypoints = c.many("Waypoint")?;
            C::MoveThroughTo {
                move_straight,
                waypoints: non_empty(c, "Waypoint", waypoints)?,
                num_positions: c.req_val("NumPositions")?,
            }
        }
        "MoveToType" => C::MoveTo {
            move_straight: c.req_val("MoveStraight")?,
            end_position: c.req("EndPosition")?,
        },
        "RunProgramType" => C::RunProgram {
            program_text: c.req_val("ProgramText")?,
        },
        "SetAngleUnitsType" => C::SetAngleUnits(c.req_val("UnitName")?),
        "SetDefaultJointPositonsTolerancesType" => {
            C::SetDefaultJointPositionsTolerances(c.req("JointTolerances")?)
        }
        "SetEndEffectorParametersType" => {
            let p = c.many("ParameterSetting")?;
            C::SetEndEffectorParameters(non_empty(c, "ParameterSetting", p)?)
        }
        "SetEndEffectorType" => C::SetEndEffector {
            setting: c.req_val("Setting")?,
        },
        "SetEndPoseToleranceType" => C::SetEndPoseTolerance(c.req("Tolerance")?),
        "SetForceUnitsType" => C::SetForceUnits(c.req_val("UnitName")?),
        "SetIntermediatePoseToleranceType" => C::SetIntermediatePoseTolerance(c.req("Tolerance")?),
        "SetLengthUnitsType" => C::SetLengthUnits(c.req_val("UnitName")?),
        "SetMotionCoordinationType" => C::SetMotionCoordination {
            coordinated: c.req_val("Coordinated")?,
        },
        "SetRobotParametersType" => {
            let p = c.many("ParameterSetting")?;
            C::SetRobotParameters(non_empty(c, "ParameterSetting", p)?)
        }
        "SetRotAccelType" => C::SetRotAccel(c.req("RotAccel")?),
        "SetRotSpeedType" => C::SetRotSpeed(c.req("RotSpeed")?),
        "SetTorqueUnitsType" => C::SetTorqueUnits(c.req_val("UnitName")?),
        "SetTransAccelType" => C::SetTransAccel(c.req("TransAccel")?),
        "SetTransSpeedType" => C::SetTransSpeed(c.req("TransSpeed")?),
        "StopMotionType" => C::StopMotion(c.req_val("StopCondition")?),
        other => {
            return Err(DecodeError::BadType {
                path: c.path.clone(),
                found: other.to_owned(),
                expected: "a CRCLCommandType subtype".into(),
            });
        }
    })
}

impl Decode for CommandStatus {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(CommandStatus {
            name: c.name()?,
            command_id: c.req_val("CommandID")?,
            status_id: c.req_val("StatusID")?,
            command_state: c.req_val("CommandState")?,
            state_description: c.opt_val("StateDescription")?,
            program_file: c.opt_val("ProgramFile")?,
            program_index: c.opt_val("ProgramIndex")?,
            program_length: c.opt_val("ProgramLength")?,
            override_percent: c.opt_val("OverridePercent")?,
        })
    }
}

impl Decode for JointStatus {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(JointStatus {
            name: c.name()?,
            joint_number: c.req_val("JointNumber")?,
            joint_position: c.opt_val("JointPosition")?,
            joint_torque_or_force: c.opt_val("JointTorqueOrForce")?,
            joint_velocity: c.opt_val("JointVelocity")?,
        })
    }
}

impl Decode for JointStatuses {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        let name = c.name()?;
        let joints = c.many("JointStatus")?;
        Ok(JointStatuses {
            name,
            joints: non_empty(c, "JointStatus", joints)?,
        })
    }
}

impl Decode for JointLimit {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(JointLimit {
            name: c.name()?,
            joint_number: c.req_val("JointNumber")?,
            joint_min_position: c.opt_val("JointMinPosition")?,
            joint_max_position: c.opt_val("JointMaxPosition")?,
            joint_max_torque_or_force: c.opt_val("JointMaxTorqueOrForce")?,
            joint_max_velocity: c.opt_val("JointMaxVelocity")?,
        })
    }
}

impl Decode for PoseStatus {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(PoseStatus {
            name: c.name()?,
            pose: c.req("Pose")?,
            twist: c.opt("Twist")?,
            wrench: c.opt("Wrench")?,
            configuration: c.opt_val("Configuration")?,
        })
    }
}

impl Decode for GripperStatus {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        let t = xsi_type(
            c,
            &[
                "ParallelGripperStatusType",
                "VacuumGripperStatusType",
                "ThreeFingerGripperStatusType",
            ],
        )?;
        let name = c.name()?;
        let gripper_name = c.req_token("GripperName")?;
        let options = c.many("GripperOption")?;
        let holding_object = c.opt_val("HoldingObject")?;
        let kind = match t {
            "ParallelGripperStatusType" => GripperKind::Parallel {
                separation: c.req_val("Separation")?,
            },
            "VacuumGripperStatusType" => GripperKind::Vacuum {
                is_powered: c.req_val("IsPowered")?,
            },
            _ => GripperKind::ThreeFinger(ThreeFinger {
                finger1_position: c.opt_val("Finger1Position")?,
                finger2_position: c.opt_val("Finger2Position")?,
                finger3_position: c.opt_val("Finger3Position")?,
                finger1_force: c.opt_val("Finger1Force")?,
                finger2_force: c.opt_val("Finger2Force")?,
                finger3_force: c.opt_val("Finger3Force")?,
            }),
        };
        Ok(GripperStatus {
            name,
            gripper_name,
            options,
            holding_object,
            kind,
        })
    }
}

impl Decode for SettingsStatus {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(SettingsStatus {
            name: c.name()?,
            angle_unit_name: c.opt_val("AngleUnitName")?,
            end_effector_parameter_settings: c.many("EndEffectorParameterSetting")?,
            end_effector_setting: c.opt_val("EndEffectorSetting")?,
            force_unit_name: c.opt_val("ForceUnitName")?,
            joint_limits: c.many("JointLimits")?,
            intermediate_pose_tolerance: c.opt("IntermediatePoseTolerance")?,
            length_unit_name: c.opt_val("LengthUnitName")?,
            max_cartesian_limit: c.opt("MaxCartesianLimit")?,
            min_cartesian_limit: c.opt("MinCartesianLimit")?,
            motion_coordinated: c.opt_val("MotionCoordinated")?,
            end_pose_tolerance: c.opt("EndPoseTolerance")?,
            robot_parameter_settings: c.many("RobotParameterSetting")?,
            rot_accel_absolute: c.opt("RotAccelAbsolute")?,
            rot_accel_relative: c.opt("RotAccelRelative")?,
            rot_speed_absolute: c.opt("RotSpeedAbsolute")?,
            rot_speed_relative: c.opt("RotSpeedRelative")?,
            torque_unit_name: c.opt_val("TorqueUnitName")?,
            trans_accel_absolute: c.opt("TransAccelAbsolute")?,
            trans_accel_relative: c.opt("TransAccelRelative")?,
            trans_speed_absolute: c.opt("TransSpeedAbsolute")?,
            trans_speed_relative: c.opt("TransSpeedRelative")?,
            joint_tolerances: c.opt("JointTolerances")?,
        })
    }
}

/// A sensor reading read after the common SensorStatusType fields.
pub trait ReadingDecode: Sized {
    /// Read the subtype's own elements.
    fn decode_reading(c: &mut Cursor<'_>) -> Result<Self, DecodeError>;
}

impl ReadingDecode for bool {
    fn decode_reading(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        c.req_val("On")
    }
}

impl ReadingDecode for f64 {
    fn decode_reading(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        c.req_val("ScalarValue.")
    }
}

impl ReadingDecode for i32 {
    fn decode_reading(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        c.req_val("CountValue.")
    }
}

impl ReadingDecode for ForceTorque {
    fn decode_reading(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(ForceTorque {
            fx: c.req_val("Fx")?,
            fy: c.req_val("Fy")?,
            fz: c.req_val("Fz")?,
            tx: c.req_val("Tx")?,
            ty: c.req_val("Ty")?,
            tz: c.req_val("Tz")?,
        })
    }
}

impl<T: ReadingDecode> Decode for SensorStatus<T> {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(SensorStatus {
            name: c.name()?,
            sensor_id: c.req_token("SensorID")?,
            read_count: c.req_val("ReadCount")?,
            last_read_time: c.req_val("LastReadTime")?,
            parameter_settings: c.many("SensorParameterSetting")?,
            reading: T::decode_reading(c)?,
        })
    }
}

impl Decode for SensorStatuses {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(SensorStatuses {
            name: c.name()?,
            on_off: c.many("OnOffSensorStatus")?,
            scalar: c.many("ScalarSensorStatus")?,
            count: c.many("CountSensorStatus")?,
            force_torque: c.many("ForceTorqueSensorStatus")?,
        })
    }
}

impl Decode for GuardsStatuses {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(GuardsStatuses {
            name: c.name()?,
            guards: c.many("Guard")?,
            trigger_count: c.req_val("TriggerCount")?,
            trigger_stop_time_micros: c.req_val("TriggerStopTimeMicros")?,
            trigger_value: c.opt_val("TriggerValue")?,
            trigger_pose: c.opt("TriggerPose")?,
        })
    }
}

impl Decode for CrclStatus {
    fn decode(c: &mut Cursor<'_>) -> Result<Self, DecodeError> {
        Ok(CrclStatus {
            name: c.name()?,
            command_status: c.req("CommandStatus")?,
            joint_statuses: c.opt("JointStatuses")?,
            pose_status: c.opt("PoseStatus")?,
            gripper_status: c.opt("GripperStatus")?,
            settings_status: c.opt("SettingsStatus")?,
            sensor_statuses: c.opt("SensorStatuses")?,
            guards_statuses: c.opt("GuardsStatuses")?,
        })
    }
}
