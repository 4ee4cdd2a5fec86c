//! CRCLStatus.xsd: the status document a controller sends back.

use super::primitives::{
    AbsoluteRate, AngleUnit, ForceUnit, Guard, JointPositionsTolerances, LengthUnit,
    ParameterSetting, Point, Pose, PoseTolerance, RelativeRate, TorqueUnit, Twist, Wrench,
};

/// A `CRCLStatus` document.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CrclStatus {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `CommandStatus`: the state of the latest command.
    pub command_status: CommandStatus,
    /// `JointStatuses`.
    pub joint_statuses: Option<JointStatuses>,
    /// `PoseStatus`.
    pub pose_status: Option<PoseStatus>,
    /// `GripperStatus`.
    pub gripper_status: Option<GripperStatus>,
    /// `SettingsStatus`.
    pub settings_status: Option<SettingsStatus>,
    /// `SensorStatuses`.
    pub sensor_statuses: Option<SensorStatuses>,
    /// `GuardsStatuses`.
    pub guards_statuses: Option<GuardsStatuses>,
}

/// The state of a command (`CommandStateEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CommandState {
    /// `CRCL_Done`: finished successfully.
    Done,
    /// `CRCL_Error`: failed; see `state_description`.
    Error,
    /// `CRCL_Working`: in progress.
    Working,
    /// `CRCL_Ready`: idle, ready for a command.
    #[default]
    Ready,
}

impl CommandState {
    /// The XML literal, e.g. `CRCL_Done`.
    pub fn as_str(self) -> &'static str {
        match self {
            CommandState::Done => "CRCL_Done",
            CommandState::Error => "CRCL_Error",
            CommandState::Working => "CRCL_Working",
            CommandState::Ready => "CRCL_Ready",
        }
    }
}

/// `CommandStatusType`: which command the controller is on and how it is going.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CommandStatus {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `CommandID` of the latest command received.
    pub command_id: i64,
    /// `StatusID`, increasing with each status.
    pub status_id: i64,
    /// `CommandState`.
    pub command_state: CommandState,
    /// `StateDescription`, e.g. why the command failed.
    pub state_description: Option<String>,
    /// `ProgramFile`.
    pub program_file: Option<String>,
    /// `ProgramIndex`.
    pub program_index: Option<i32>,
    /// `ProgramLength`.
    pub program_length: Option<i32>,
    /// `OverridePercent`.
    pub override_percent: Option<i32>,
}

/// `JointStatusesType`: at least one joint.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointStatuses {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `JointStatus` elements.
    pub joints: Vec<JointStatus>,
}

/// `JointStatusType`: one joint.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointStatus {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `JointNumber`.
    pub joint_number: i32,
    /// `JointPosition`.
    pub joint_position: Option<f64>,
    /// `JointTorqueOrForce`.
    pub joint_torque_or_force: Option<f64>,
    /// `JointVelocity`.
    pub joint_velocity: Option<f64>,
}

/// `JointLimitType`: limits of one joint, in SettingsStatus.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointLimit {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `JointNumber`.
    pub joint_number: i32,
    /// `JointMinPosition`.
    pub joint_min_position: Option<f64>,
    /// `JointMaxPosition`.
    pub joint_max_position: Option<f64>,
    /// `JointMaxTorqueOrForce`.
    pub joint_max_torque_or_force: Option<f64>,
    /// `JointMaxVelocity`.
    pub joint_max_velocity: Option<f64>,
}

/// `PoseStatusType`: where the controlled point is.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseStatus {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `Pose`.
    pub pose: Pose,
    /// `Twist`.
    pub twist: Option<Twist>,
    /// `Wrench`.
    pub wrench: Option<Wrench>,
    /// `Configuration`.
    pub configuration: Option<String>,
}

/// `GripperStatusType` (abstract) with its concrete kind.
#[derive(Debug, Clone, PartialEq)]
pub struct GripperStatus {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `GripperName` (an NMTOKEN: no spaces).
    pub gripper_name: String,
    /// `GripperOption` elements.
    pub options: Vec<ParameterSetting>,
    /// `HoldingObject`.
    pub holding_object: Option<bool>,
    /// The concrete `xsi:type` and its fields.
    pub kind: GripperKind,
}

/// The concrete gripper status types.
#[derive(Debug, Clone, PartialEq)]
pub enum GripperKind {
    /// `ParallelGripperStatusType`.
    Parallel {
        /// `Separation`, length.
        separation: f64,
    },
    /// `VacuumGripperStatusType`.
    Vacuum {
        /// `IsPowered`.
        is_powered: bool,
    },
    /// `ThreeFingerGripperStatusType`.
    ThreeFinger(ThreeFinger),
}

/// The fields of `ThreeFingerGripperStatusType`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ThreeFinger {
    /// `Finger1Position`, fraction.
    pub finger1_position: Option<f64>,
    /// `Finger2Position`, fraction.
    pub finger2_position: Option<f64>,
    /// `Finger3Position`, fraction.
    pub finger3_position: Option<f64>,
    /// `Finger1Force`.
    pub finger1_force: Option<f64>,
    /// `Finger2Force`.
    pub finger2_force: Option<f64>,
    /// `Finger3Force`.
    pub finger3_force: Option<f64>,
}

/// `SettingsStatusType`: the controller's current settings, in XSD order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SettingsStatus {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `AngleUnitName`.
    pub angle_unit_name: Option<AngleUnit>,
    /// `EndEffectorParameterSetting` elements.
    pub end_effector_parameter_settings: Vec<ParameterSetting>,
    /// `EndEffectorSetting`, fraction.
    pub end_effector_setting: Option<f64>,
    /// `ForceUnitName`.
    pub force_unit_name: Option<ForceUnit>,
    /// `JointLimits` elements.
    pub joint_limits: Vec<JointLimit>,
    /// `IntermediatePoseTolerance`.
    pub intermediate_pose_tolerance: Option<PoseTolerance>,
    /// `LengthUnitName`.
    pub length_unit_name: Option<LengthUnit>,
    /// `MaxCartesianLimit`.
    pub max_cartesian_limit: Option<Point>,
    /// `MinCartesianLimit`.
    pub min_cartesian_limit: Option<Point>,
    /// `MotionCoordinated`.
    pub motion_coordinated: Option<bool>,
    /// `EndPoseTolerance`.
    pub end_pose_tolerance: Option<PoseTolerance>,
    /// `RobotParameterSetting` elements.
    pub robot_parameter_settings: Vec<ParameterSetting>,
    /// `RotAccelAbsolute`.
    pub rot_accel_absolute: Option<AbsoluteRate>,
    /// `RotAccelRelative`.
    pub rot_accel_relative: Option<RelativeRate>,
    /// `RotSpeedAbsolute`.
    pub rot_speed_absolute: Option<AbsoluteRate>,
    /// `RotSpeedRelative`.
    pub rot_speed_relative: Option<RelativeRate>,
    /// `TorqueUnitName`.
    pub torque_unit_name: Option<TorqueUnit>,
    /// `TransAccelAbsolute`.
    pub trans_accel_absolute: Option<AbsoluteRate>,
    /// `TransAccelRelative`.
    pub trans_accel_relative: Option<RelativeRate>,
    /// `TransSpeedAbsolute`.
    pub trans_speed_absolute: Option<AbsoluteRate>,
    /// `TransSpeedRelative`.
    pub trans_speed_relative: Option<RelativeRate>,
    /// `JointTolerances`.
    pub joint_tolerances: Option<JointPositionsTolerances>,
}

/// `SensorStatusesType`: readings grouped by sensor kind, in XSD order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorStatuses {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `OnOffSensorStatus` elements (`On`).
    pub on_off: Vec<SensorStatus<bool>>,
    /// `ScalarSensorStatus` elements (`ScalarValue.`, the schema's spelling).
    pub scalar: Vec<SensorStatus<f64>>,
    /// `CountSensorStatus` elements (`CountValue.`).
    pub count: Vec<SensorStatus<i32>>,
    /// `ForceTorqueSensorStatus` elements.
    pub force_torque: Vec<SensorStatus<ForceTorque>>,
}

/// `SensorStatusType` and its subtypes: the common fields plus a reading of type `T`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorStatus<T> {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `SensorID`.
    pub sensor_id: String,
    /// `ReadCount`.
    pub read_count: i32,
    /// `LastReadTime`, ms since 1970.
    pub last_read_time: i64,
    /// `SensorParameterSetting` elements.
    pub parameter_settings: Vec<ParameterSetting>,
    /// The subtype's reading.
    pub reading: T,
}

/// The reading of a `ForceTorqueSensorStatusType`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceTorque {
    /// `Fx`.
    pub fx: f64,
    /// `Fy`.
    pub fy: f64,
    /// `Fz`.
    pub fz: f64,
    /// `Tx`.
    pub tx: f64,
    /// `Ty`.
    pub ty: f64,
    /// `Tz`.
    pub tz: f64,
}

/// `GuardsStatusesType`: which guards fired.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GuardsStatuses {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `Guard` elements.
    pub guards: Vec<Guard>,
    /// `TriggerCount`.
    pub trigger_count: i32,
    /// `TriggerStopTimeMicros`.
    pub trigger_stop_time_micros: i64,
    /// `TriggerValue`.
    pub trigger_value: Option<f64>,
    /// `TriggerPose`.
    pub trigger_pose: Option<Pose>,
}
