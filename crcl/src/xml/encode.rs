//! Writing CRCL types as indented XML, each element in the order its XSD sequence demands.

use super::value::XmlValue;
use crate::types::*;

/// The namespace of `xsi:type`, declared on every root.
pub const XSI_NS: &str = "http://www.w3.org/2001/XMLSchema-instance";

/// An indenting XML text writer.
pub struct Writer {
    out: String,
    depth: usize,
}

impl Writer {
    /// A writer that has written the XML declaration.
    pub fn new() -> Self {
        Writer {
            out: String::from("<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"yes\"?>\n"),
            depth: 0,
        }
    }

    /// The document text.
    pub fn finish(self) -> String {
        self.out
    }

    fn indent(&mut self) {
        for _ in 0..self.depth {
            self.out.push_str("    ");
        }
    }

    /// A root start tag that declares the xsi namespace.
    pub fn root(&mut self, name: &str) {
        self.out
            .push_str(&format!("<{name} xmlns:xsi=\"{XSI_NS}\">\n"));
        self.depth = 1;
    }

    /// A start tag, with `xsi:type` when given.
    pub fn open(&mut self, name: &str, xsi_type: Option<&str>) {
        self.indent();
        match xsi_type {
            Some(t) => self.out.push_str(&format!("<{name} xsi:type=\"{t}\">\n")),
            None => self.out.push_str(&format!("<{name}>\n")),
        }
        self.depth += 1;
    }

    /// An end tag.
    pub fn close(&mut self, name: &str) {
        self.depth = self.depth.saturating_sub(1);
        self.indent();
        self.out.push_str(&format!("</{name}>\n"));
    }

    /// A leaf element with escaped text.
    pub fn val<T: XmlValue>(&mut self, name: &str, value: &T) {
        self.indent();
        let text = value.to_xml();
        self.out.push_str(&format!(
            "<{name}>{}</{name}>\n",
            quick_xml::escape::escape(&text)
        ));
    }

    /// A leaf element when the value is present.
    pub fn opt_val<T: XmlValue>(&mut self, name: &str, value: &Option<T>) {
        if let Some(v) = value {
            self.val(name, v);
        }
    }

    /// The optional `Name` every DataThingType starts with.
    pub fn name(&mut self, name: &Option<String>) {
        self.opt_val("Name", name);
    }

    /// A complex element.
    pub fn elem<T: Encode + ?Sized>(&mut self, tag: &str, value: &T) {
        value.encode(self, tag);
    }

    /// A complex element when present.
    pub fn opt_elem<T: Encode>(&mut self, tag: &str, value: &Option<T>) {
        if let Some(v) = value {
            v.encode(self, tag);
        }
    }

    /// One complex element per item.
    pub fn elems<T: Encode>(&mut self, tag: &str, values: &[T]) {
        for v in values {
            v.encode(self, tag);
        }
    }
}

impl Default for Writer {
    fn default() -> Self {
        Writer::new()
    }
}

/// A type written as one complex element named by its context.
pub trait Encode {
    /// Write `self` as element `tag`.
    fn encode(&self, w: &mut Writer, tag: &str);
}

impl Encode for Point {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("X", &self.x);
        w.val("Y", &self.y);
        w.val("Z", &self.z);
        w.close(tag);
    }
}

impl Encode for Vector {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("I", &self.i);
        w.val("J", &self.j);
        w.val("K", &self.k);
        w.close(tag);
    }
}

impl Encode for Pose {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, self.set.as_ref().map(|_| "PoseAndSetType"));
        w.name(&self.name);
        w.elem("Point", &self.point);
        w.elem("XAxis", &self.x_axis);
        w.elem("ZAxis", &self.z_axis);
        if let Some(set) = &self.set {
            w.val("Coordinated", &set.coordinated);
            w.opt_elem("TransSpeed", &set.trans_speed);
            w.opt_elem("RotSpeed", &set.rot_speed);
            w.opt_elem("TransAccel", &set.trans_accel);
            w.opt_elem("RotAccel", &set.rot_accel);
            w.opt_elem("Tolerance", &set.tolerance);
        }
        w.close(tag);
    }
}

impl Encode for Twist {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elem("LinearVelocity", &self.linear_velocity);
        w.elem("AngularVelocity", &self.angular_velocity);
        w.close(tag);
    }
}

impl Encode for Wrench {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elem("Force", &self.force);
        w.elem("Moment", &self.moment);
        w.close(tag);
    }
}

impl Encode for PoseTolerance {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.opt_val("XPointTolerance", &self.x_point_tolerance);
        w.opt_val("YPointTolerance", &self.y_point_tolerance);
        w.opt_val("ZPointTolerance", &self.z_point_tolerance);
        w.opt_val("XAxisTolerance", &self.x_axis_tolerance);
        w.opt_val("ZAxisTolerance", &self.z_axis_tolerance);
        w.close(tag);
    }
}

impl Encode for ParameterSetting {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("ParameterName", &self.parameter_name);
        w.val("ParameterValue", &self.parameter_value);
        w.close(tag);
    }
}

impl Encode for AbsoluteRate {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("Setting", &self.setting);
        w.close(tag);
    }
}

impl Encode for RelativeRate {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("Fraction", &self.fraction);
        w.close(tag);
    }
}

/// The element name is the quantity (`TransSpeed`, `RotAccel`, ...), so the xsi:type is
/// `<tag>AbsoluteType` or `<tag>RelativeType`.
impl Encode for Rate {
    fn encode(&self, w: &mut Writer, tag: &str) {
        match self {
            Rate::Absolute(a) => {
                w.open(tag, Some(&format!("{tag}AbsoluteType")));
                w.name(&a.name);
                w.val("Setting", &a.setting);
            }
            Rate::Relative(r) => {
                w.open(tag, Some(&format!("{tag}RelativeType")));
                w.name(&r.name);
                w.val("Fraction", &r.fraction);
            }
        }
        w.close(tag);
    }
}

impl Encode for JointPositionToleranceSetting {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("JointNumber", &self.joint_number);
        w.val("JointPositionTolerance", &self.joint_position_tolerance);
        w.close(tag);
    }
}

impl Encode for JointPositionsTolerances {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elems("Setting", &self.settings);
        w.close(tag);
    }
}

impl Encode for Guard {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("SensorID", &self.sensor_id);
        w.opt_val("SubField", &self.sub_field);
        w.val("LimitType", &self.limit_type);
        w.val("LimitValue", &self.limit_value);
        w.opt_val("RecheckTimeMicroSeconds", &self.recheck_time_micro_seconds);
        w.opt_val("CheckCount", &self.check_count);
        w.opt_val("LastCheckTime", &self.last_check_time);
        w.opt_val("LastCheckValue", &self.last_check_value);
        w.opt_val("RequireTrigger", &self.require_trigger);
        w.opt_val("ErrorOnTrigger", &self.error_on_trigger);
        w.close(tag);
    }
}

impl Encode for ActuateJoint {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("JointNumber", &self.joint_number);
        w.val("JointPosition", &self.joint_position);
        w.elem("JointDetails", &self.joint_details);
        w.close(tag);
    }
}

impl Encode for JointDetails {
    fn encode(&self, w: &mut Writer, tag: &str) {
        match self {
            JointDetails::SpeedAccel {
                name,
                joint_speed,
                joint_accel,
            } => {
                w.open(tag, Some("JointSpeedAccelType"));
                w.name(name);
                w.opt_val("JointSpeed", joint_speed);
                w.opt_val("JointAccel", joint_accel);
            }
            JointDetails::ForceTorque {
                name,
                setting,
                change_rate,
            } => {
                w.open(tag, Some("JointForceTorqueType"));
                w.name(name);
                w.opt_val("Setting", setting);
                w.opt_val("ChangeRate", change_rate);
            }
        }
        w.close(tag);
    }
}

impl Encode for ConfigureJointReport {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("JointNumber", &self.joint_number);
        w.val("ReportPosition", &self.report_position);
        w.val("ReportTorqueOrForce", &self.report_torque_or_force);
        w.val("ReportVelocity", &self.report_velocity);
        w.close(tag);
    }
}

/// A command element; `typed` is false for a program's InitCanon/EndCanon, whose type is fixed.
pub fn encode_command(w: &mut Writer, tag: &str, cmd: &Command, typed: bool) {
    w.open(tag, typed.then(|| cmd.body.type_name()));
    w.name(&cmd.name);
    w.val("CommandID", &cmd.id);
    w.elems("Guard", &cmd.guards);
    encode_body(w, &cmd.body);
    w.close(tag);
}

/// The elements a command subtype adds after CommandID and Guard.
fn encode_body(w: &mut Writer, body: &CrclCommand) {
    use CrclCommand::*;
    match body {
        InitCanon | EndCanon | CloseToolChanger | OpenToolChanger | GetStatus => {}
        ActuateJoints {
            actuate_joints,
            joint_tolerances,
        } => {
            w.elems("ActuateJoint", actuate_joints);
            w.opt_elem("JointTolerances", joint_tolerances);
        }
        ConfigureJointReports { reset_all, reports } => {
            w.val("ResetAll", reset_all);
            w.elems("ConfigureJointReport", reports);
        }
        ConfigureStatusReport(s) => {
            w.val("ReportJointStatuses", &s.joint_statuses);
            w.val("ReportPoseStatus", &s.pose_status);
            w.val("ReportGripperStatus", &s.gripper_status);
            w.val("ReportSettingsStatus", &s.settings_status);
            w.val("ReportSensorsStatus", &s.sensors_status);
            w.val("ReportGuardsStatus", &s.guards_status);
        }
        DisableGripper { gripper_name } => w.val("GripperName", gripper_name),
        DisableRobotParameterStatus {
            robot_parameter_name,
        }
        | EnableRobotParameterStatus {
            robot_parameter_name,
        } => w.val("RobotParameterName", robot_parameter_name),
        DisableSensor { sensor_id } => w.val("SensorID", sensor_id),
        Dwell { dwell_time } => w.val("DwellTime", dwell_time),
        EnableGripper {
            gripper_name,
            options,
        } => {
            w.val("GripperName", gripper_name);
            w.elems("GripperOption", options);
        }
        EnableSensor { sensor_id, options } => {
            w.val("SensorID", sensor_id);
            w.elems("SensorOption", options);
        }
        LoopBlockStart { loop_name } => w.val("LoopName", loop_name),
        LoopBlockEnd {
            loop_name,
            max_count,
        } => {
            w.val("LoopName", loop_name);
            w.val("MaxCount", max_count);
        }
        Message { message } => w.val("Message", message),
        MoveScrew(m) => {
            w.opt_elem("StartPosition", &m.start_position);
            w.opt_elem("AxisPoint", &m.axis_point);
            w.opt_val("AxialDistanceFree", &m.axial_distance_free);
            w.val("AxialDistanceScrew", &m.axial_distance_screw);
            w.val("Turn", &m.turn);
        }
        MoveThroughTo {
            move_straight,
            waypoints,
            num_positions,
        } => {
            w.val("MoveStraight", move_straight);
            w.elems("Waypoint", waypoints);
            w.val("NumPositions", num_positions);
        }
        MoveTo {
            move_straight,
            end_position,
        } => {
            w.val("MoveStraight", move_straight);
            w.elem("EndPosition", end_position);
        }
        RunProgram { program_text } => w.val("ProgramText", program_text),
        SetAngleUnits(u) => w.val("UnitName", u),
        SetDefaultJointPositionsTolerances(t) => w.elem("JointTolerances", t),
        SetEndEffectorParameters(p) | SetRobotParameters(p) => w.elems("ParameterSetting", p),
        SetEndEffector { setting } => w.val("Setting", setting),
        SetEndPoseTolerance(t) | SetIntermediatePoseTolerance(t) => w.elem("Tolerance", t),
        SetForceUnits(u) => w.val("UnitName", u),
        SetLengthUnits(u) => w.val("UnitName", u),
        SetMotionCoordination { coordinated } => w.val("Coordinated", coordinated),
        SetRotAccel(r) => w.elem("RotAccel", r),
        SetRotSpeed(r) => w.elem("RotSpeed", r),
        SetTorqueUnits(u) => w.val("UnitName", u),
        SetTransAccel(r) => w.elem("TransAccel", r),
        SetTransSpeed(r) => w.elem("TransSpeed", r),
        StopMotion(c) => w.val("StopCondition", c),
    }
}

impl Encode for CommandStatus {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("CommandID", &self.command_id);
        w.val("StatusID", &self.status_id);
        w.val("CommandState", &self.command_state);
        w.opt_val("StateDescription", &self.state_description);
        w.opt_val("ProgramFile", &self.program_file);
        w.opt_val("ProgramIndex", &self.program_index);
        w.opt_val("ProgramLength", &self.program_length);
        w.opt_val("OverridePercent", &self.override_percent);
        w.close(tag);
    }
}

impl Encode for JointStatus {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("JointNumber", &self.joint_number);
        w.opt_val("JointPosition", &self.joint_position);
        w.opt_val("JointTorqueOrForce", &self.joint_torque_or_force);
        w.opt_val("JointVelocity", &self.joint_velocity);
        w.close(tag);
    }
}

impl Encode for JointStatuses {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elems("JointStatus", &self.joints);
        w.close(tag);
    }
}

impl Encode for JointLimit {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("JointNumber", &self.joint_number);
        w.opt_val("JointMinPosition", &self.joint_min_position);
        w.opt_val("JointMaxPosition", &self.joint_max_position);
        w.opt_val("JointMaxTorqueOrForce", &self.joint_max_torque_or_force);
        w.opt_val("JointMaxVelocity", &self.joint_max_velocity);
        w.close(tag);
    }
}

impl Encode for PoseStatus {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elem("Pose", &self.pose);
        w.opt_elem("Twist", &self.twist);
        w.opt_elem("Wrench", &self.wrench);
        w.opt_val("Configuration", &self.configuration);
        w.close(tag);
    }
}

impl Encode for GripperStatus {
    fn encode(&self, w: &mut Writer, tag: &str) {
        let xsi_type = match self.kind {
            GripperKind::Parallel { .. } => "ParallelGripperStatusType",
            GripperKind::Vacuum { .. } => "VacuumGripperStatusType",
            GripperKind::ThreeFinger(_) => "ThreeFingerGripperStatusType",
        };
        w.open(tag, Some(xsi_type));
        w.name(&self.name);
        w.val("GripperName", &self.gripper_name);
        w.elems("GripperOption", &self.options);
        w.opt_val("HoldingObject", &self.holding_object);
        match &self.kind {
            GripperKind::Parallel { separation } => w.val("Separation", separation),
            GripperKind::Vacuum { is_powered } => w.val("IsPowered", is_powered),
            GripperKind::ThreeFinger(f) => {
                w.opt_val("Finger1Position", &f.finger1_position);
                w.opt_val("Finger2Position", &f.finger2_position);
                w.opt_val("Finger3Position", &f.finger3_position);
                w.opt_val("Finger1Force", &f.finger1_force);
                w.opt_val("Finger2Force", &f.finger2_force);
                w.opt_val("Finger3Force", &f.finger3_force);
            }
        }
        w.close(tag);
    }
}

impl Encode for SettingsStatus {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.opt_val("AngleUnitName", &self.angle_unit_name);
        w.elems(
            "EndEffectorParameterSetting",
            &self.end_effector_parameter_settings,
        );
        w.opt_val("EndEffectorSetting", &self.end_effector_setting);
        w.opt_val("ForceUnitName", &self.force_unit_name);
        w.elems("JointLimits", &self.joint_limits);
        w.opt_elem(
            "IntermediatePoseTolerance",
            &self.intermediate_pose_tolerance,
        );
        w.opt_val("LengthUnitName", &self.length_unit_name);
        w.opt_elem("MaxCartesianLimit", &self.max_cartesian_limit);
        w.opt_elem("MinCartesianLimit", &self.min_cartesian_limit);
        w.opt_val("MotionCoordinated", &self.motion_coordinated);
        w.opt_elem("EndPoseTolerance", &self.end_pose_tolerance);
        w.elems("RobotParameterSetting", &self.robot_parameter_settings);
        w.opt_elem("RotAccelAbsolute", &self.rot_accel_absolute);
        w.opt_elem("RotAccelRelative", &self.rot_accel_relative);
        w.opt_elem("RotSpeedAbsolute", &self.rot_speed_absolute);
        w.opt_elem("RotSpeedRelative", &self.rot_speed_relative);
        w.opt_val("TorqueUnitName", &self.torque_unit_name);
        w.opt_elem("TransAccelAbsolute", &self.trans_accel_absolute);
        w.opt_elem("TransAccelRelative", &self.trans_accel_relative);
        w.opt_elem("TransSpeedAbsolute", &self.trans_speed_absolute);
        w.opt_elem("TransSpeedRelative", &self.trans_speed_relative);
        w.opt_elem("JointTolerances", &self.joint_tolerances);
        w.close(tag);
    }
}

/// A sensor reading written after the common SensorStatusType fields.
pub trait Reading {
    /// Write the subtype's own elements.
    fn encode_reading(&self, w: &mut Writer);
}

impl Reading for bool {
    fn encode_reading(&self, w: &mut Writer) {
        w.val("On", self);
    }
}

impl Reading for f64 {
    fn encode_reading(&self, w: &mut Writer) {
        w.val("ScalarValue.", self);
    }
}

impl Reading for i32 {
    fn encode_reading(&self, w: &mut Writer) {
        w.val("CountValue.", self);
    }
}

impl Reading for ForceTorque {
    fn encode_reading(&self, w: &mut Writer) {
        w.val("Fx", &self.fx);
        w.val("Fy", &self.fy);
        w.val("Fz", &self.fz);
        w.val("Tx", &self.tx);
        w.val("Ty", &self.ty);
        w.val("Tz", &self.tz);
    }
}

impl<T: Reading> Encode for SensorStatus<T> {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.val("SensorID", &self.sensor_id);
        w.val("ReadCount", &self.read_count);
        w.val("LastReadTime", &self.last_read_time);
        w.elems("SensorParameterSetting", &self.parameter_settings);
        self.reading.encode_reading(w);
        w.close(tag);
    }
}

impl Encode for SensorStatuses {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elems("OnOffSensorStatus", &self.on_off);
        w.elems("ScalarSensorStatus", &self.scalar);
        w.elems("CountSensorStatus", &self.count);
        w.elems("ForceTorqueSensorStatus", &self.force_torque);
        w.close(tag);
    }
}

impl Encode for GuardsStatuses {
    fn encode(&self, w: &mut Writer, tag: &str) {
        w.open(tag, None);
        w.name(&self.name);
        w.elems("Guard", &self.guards);
        w.val("TriggerCount", &self.trigger_count);
        w.val("TriggerStopTimeMicros", &self.trigger_stop_time_micros);
        w.opt_val("TriggerValue", &self.trigger_value);
        w.opt_elem("TriggerPose", &self.trigger_pose);
        w.close(tag);
    }
}
