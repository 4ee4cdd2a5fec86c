//! CRCLCommands.xsd: every `CRCLCommandType` subtype, plus the instance and program documents.

use super::primitives::{
    AngleUnit, ForceUnit, Guard, JointPositionsTolerances, LengthUnit, ParameterSetting, Point,
    Pose, PoseTolerance, Rate, TorqueUnit,
};

/// One `CRCLCommand` / `MiddleCommand` element: the fields every command has, plus its body.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `CommandID`; the client picks a fresh one per command.
    pub id: i64,
    /// `Guard` elements.
    pub guards: Vec<Guard>,
    /// What the command says.
    pub body: CrclCommand,
}

impl Command {
    /// A command with this id, no name and no guards.
    pub fn new(id: i64, body: CrclCommand) -> Self {
        Command {
            name: None,
            id,
            guards: Vec::new(),
            body,
        }
    }
}

/// A `CRCLCommandInstance` document: one command sent to the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandInstance {
    /// Optional `Name` of the instance.
    pub name: Option<String>,
    /// `CRCLCommand`.
    pub command: Command,
    /// `ProgramFile`, when the command came from a program.
    pub program_file: Option<String>,
    /// `ProgramIndex`; InitCanon is 0.
    pub program_index: Option<i32>,
    /// `ProgramLength`.
    pub program_length: Option<i32>,
}

impl CommandInstance {
    /// An instance holding just this command.
    pub fn new(command: Command) -> Self {
        CommandInstance {
            name: None,
            command,
            program_file: None,
            program_index: None,
            program_length: None,
        }
    }
}

/// A `CRCLProgram` document: InitCanon, middle commands, EndCanon.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    /// Optional `Name` of the program.
    pub name: Option<String>,
    /// `InitCanon`; its body must be [`CrclCommand::InitCanon`].
    pub init_canon: Command,
    /// `MiddleCommand` elements; none may be InitCanon or EndCanon.
    pub middle_commands: Vec<Command>,
    /// `EndCanon`; its body must be [`CrclCommand::EndCanon`].
    pub end_canon: Command,
}

impl Program {
    /// All commands in execution order.
    pub fn commands(&self) -> impl Iterator<Item = &Command> {
        std::iter::once(&self.init_canon)
            .chain(self.middle_commands.iter())
            .chain(std::iter::once(&self.end_canon))
    }
}

/// The body of a CRCL command, one variant per `CRCLCommandType` subtype in CRCLCommands.xsd.
#[derive(Debug, Clone, PartialEq)]
pub enum CrclCommand {
    /// `InitCanonType`: start a session; units reset to meter and radian.
    InitCanon,
    /// `EndCanonType`: end the session.
    EndCanon,
    /// `ActuateJointsType` (often called MoveToJoints).
    ActuateJoints {
        /// `ActuateJoint`, at least one.
        actuate_joints: Vec<ActuateJoint>,
        /// `JointTolerances`.
        joint_tolerances: Option<JointPositionsTolerances>,
    },
    /// `CloseToolChangerType`: lock the tool changer onto the effector under it.
    CloseToolChanger,
    /// `OpenToolChangerType`: release the effector into its holder.
    OpenToolChanger,
    /// `ConfigureJointReportsType`.
    ConfigureJointReports {
        /// `ResetAll`.
        reset_all: bool,
        /// `ConfigureJointReport` elements.
        reports: Vec<ConfigureJointReport>,
    },
    /// `ConfigureStatusReportType`: which status sections to report.
    ConfigureStatusReport(StatusReportSelection),
    /// `DisableGripperType`.
    DisableGripper {
        /// `GripperName`.
        gripper_name: String,
    },
    /// `DisableRobotParameterStatusType`.
    DisableRobotParameterStatus {
        /// `RobotParameterName`.
        robot_parameter_name: String,
    },
    /// `DisableSensorType`.
    DisableSensor {
        /// `SensorID`.
        sensor_id: String,
    },
    /// `DwellType`: wait.
    Dwell {
        /// `DwellTime`, seconds.
        dwell_time: f64,
    },
    /// `EnableGripperType`.
    EnableGripper {
        /// `GripperName`.
        gripper_name: String,
        /// `GripperOption` elements.
        options: Vec<ParameterSetting>,
    },
    /// `EnableRobotParameterStatusType`.
    EnableRobotParameterStatus {
        /// `RobotParameterName`.
        robot_parameter_name: String,
    },
    /// `EnableSensorType`.
    EnableSensor {
        /// `SensorID`.
        sensor_id: String,
        /// `SensorOption` elements.
        options: Vec<ParameterSetting>,
    },
    /// `GetStatusType`: ask for a CRCLStatus; the server answers it without the handler.
    GetStatus,
    /// `LoopBlockStartType`.
    LoopBlockStart {
        /// `LoopName`.
        loop_name: String,
    },
    /// `LoopBlockEndType`.
    LoopBlockEnd {
        /// `LoopName`.
        loop_name: String,
        /// `MaxCount`.
        max_count: i32,
    },
    /// `MessageType`: text for the operator.
    Message {
        /// `Message`.
        message: String,
    },
    /// `MoveScrewType`.
    MoveScrew(MoveScrew),
    /// `MoveThroughToType`: move through waypoints.
    MoveThroughTo {
        /// `MoveStraight`.
        move_straight: bool,
        /// `Waypoint` elements, at least one.
        waypoints: Vec<Pose>,
        /// `NumPositions`.
        num_positions: i32,
    },
    /// `MoveToType`: move the controlled point to a pose.
    MoveTo {
        /// `MoveStraight`.
        move_straight: bool,
        /// `EndPosition`.
        end_position: Pose,
    },
    /// `RunProgramType`: run a program given as text.
    RunProgram {
        /// `ProgramText`.
        program_text: String,
    },
    /// `SetAngleUnitsType`.
    SetAngleUnits(AngleUnit),
    /// `SetDefaultJointPositonsTolerancesType` (the schema's spelling).
    SetDefaultJointPositionsTolerances(JointPositionsTolerances),
    /// `SetEndEffectorParametersType`.
    SetEndEffectorParameters(Vec<ParameterSetting>),
    /// `SetEndEffectorType`: a positive setting means open/powered/on, zero closed/unpowered/off.
    SetEndEffector {
        /// `Setting`, 0 to 1.
        setting: f64,
    },
    /// `SetEndPoseToleranceType`.
    SetEndPoseTolerance(PoseTolerance),
    /// `SetForceUnitsType`.
    SetForceUnits(ForceUnit),
    /// `SetIntermediatePoseToleranceType`.
    SetIntermediatePoseTolerance(PoseTolerance),
    /// `SetLengthUnitsType`.
    SetLengthUnits(LengthUnit),
    /// `SetMotionCoordinationType`.
    SetMotionCoordination {
        /// `Coordinated`.
        coordinated: bool,
    },
    /// `SetRobotParametersType`.
    SetRobotParameters(Vec<ParameterSetting>),
    /// `SetRotAccelType`.
    SetRotAccel(Rate),
    /// `SetRotSpeedType`.
    SetRotSpeed(Rate),
    /// `SetTorqueUnitsType`.
    SetTorqueUnits(TorqueUnit),
    /// `SetTransAccelType`.
    SetTransAccel(Rate),
    /// `SetTransSpeedType`.
    SetTransSpeed(Rate),
    /// `StopMotionType`.
    StopMotion(StopCondition),
}

impl CrclCommand {
    /// The `xsi:type` name of this command, e.g. `MoveToType`.
    pub fn type_name(&self) -> &'static str {
        use CrclCommand::*;
        match self {
            InitCanon => "InitCanonType",
            EndCanon => "EndCanonType",
            ActuateJoints { .. } => "ActuateJointsType",
            CloseToolChanger => "CloseToolChangerType",
            OpenToolChanger => "OpenToolChangerType",
            ConfigureJointReports { .. } => "ConfigureJointReportsType",
            ConfigureStatusReport(_) => "ConfigureStatusReportType",
            DisableGripper { .. } => "DisableGripperType",
            DisableRobotParameterStatus { .. } => "DisableRobotParameterStatusType",
            DisableSensor { .. } => "DisableSensorType",
            Dwell { .. } => "DwellType",
            EnableGripper { .. } => "EnableGripperType",
            EnableRobotParameterStatus { .. } => "EnableRobotParameterStatusType",
            EnableSensor { .. } => "EnableSensorType",
            GetStatus => "GetStatusType",
            LoopBlockStart { .. } => "LoopBlockStartType",
            LoopBlockEnd { .. } => "LoopBlockEndType",
            Message { .. } => "MessageType",
            MoveScrew(_) => "MoveScrewType",
            MoveThroughTo { .. } => "MoveThroughToType",
            MoveTo { .. } => "MoveToType",
            RunProgram { .. } => "RunProgramType",
            SetAngleUnits(_) => "SetAngleUnitsType",
            SetDefaultJointPositionsTolerances(_) => "SetDefaultJointPositonsTolerancesType",
            SetEndEffectorParameters(_) => "SetEndEffectorParametersType",
            SetEndEffector { .. } => "SetEndEffectorType",
            SetEndPoseTolerance(_) => "SetEndPoseToleranceType",
            SetForceUnits(_) => "SetForceUnitsType",
            SetIntermediatePoseTolerance(_) => "SetIntermediatePoseToleranceType",
            SetLengthUnits(_) => "SetLengthUnitsType",
            SetMotionCoordination { .. } => "SetMotionCoordinationType",
            SetRobotParameters(_) => "SetRobotParametersType",
            SetRotAccel(_) => "SetRotAccelType",
            SetRotSpeed(_) => "SetRotSpeedType",
            SetTorqueUnits(_) => "SetTorqueUnitsType",
            SetTransAccel(_) => "SetTransAccelType",
            SetTransSpeed(_) => "SetTransSpeedType",
            StopMotion(_) => "StopMotionType",
        }
    }

    /// True for commands allowed as a program's `MiddleCommand` (all but InitCanon/EndCanon).
    pub fn is_middle(&self) -> bool {
        !matches!(self, CrclCommand::InitCanon | CrclCommand::EndCanon)
    }
}

/// One joint target of ActuateJoints (`ActuateJointType`).
#[derive(Debug, Clone, PartialEq)]
pub struct ActuateJoint {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `JointNumber`.
    pub joint_number: i32,
    /// `JointPosition`, angle units for revolute joints.
    pub joint_position: f64,
    /// `JointDetails`.
    pub joint_details: JointDetails,
}

/// How a joint gets to its target (abstract `JointDetailsType`).
#[derive(Debug, Clone, PartialEq)]
pub enum JointDetails {
    /// `JointSpeedAccelType`.
    SpeedAccel {
        /// Optional `Name`.
        name: Option<String>,
        /// `JointSpeed`.
        joint_speed: Option<f64>,
        /// `JointAccel`.
        joint_accel: Option<f64>,
    },
    /// `JointForceTorqueType`.
    ForceTorque {
        /// Optional `Name`.
        name: Option<String>,
        /// `Setting`.
        setting: Option<f64>,
        /// `ChangeRate`.
        change_rate: Option<f64>,
    },
}

/// One joint's report configuration (`ConfigureJointReportType`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConfigureJointReport {
    /// Optional `Name`.
    pub name: Option<String>,
    /// `JointNumber`.
    pub joint_number: i32,
    /// `ReportPosition`.
    pub report_position: bool,
    /// `ReportTorqueOrForce`.
    pub report_torque_or_force: bool,
    /// `ReportVelocity`.
    pub report_velocity: bool,
}

/// The body of `ConfigureStatusReportType`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StatusReportSelection {
    /// `ReportJointStatuses`.
    pub joint_statuses: bool,
    /// `ReportPoseStatus`.
    pub pose_status: bool,
    /// `ReportGripperStatus`.
    pub gripper_status: bool,
    /// `ReportSettingsStatus`.
    pub settings_status: bool,
    /// `ReportSensorsStatus`.
    pub sensors_status: bool,
    /// `ReportGuardsStatus`.
    pub guards_status: bool,
}

/// The body of `MoveScrewType`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MoveScrew {
    /// `StartPosition`.
    pub start_position: Option<Pose>,
    /// `AxisPoint`.
    pub axis_point: Option<Point>,
    /// `AxialDistanceFree`, length.
    pub axial_distance_free: Option<f64>,
    /// `AxialDistanceScrew`, length.
    pub axial_distance_screw: f64,
    /// `Turn`, angle.
    pub turn: f64,
}

/// How to stop (`StopConditionEnumType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StopCondition {
    /// `Immediate`.
    Immediate,
    /// `Fast`.
    Fast,
    /// `Normal`.
    #[default]
    Normal,
}
