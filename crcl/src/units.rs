//! The client's current units, and conversion of commands to SI and statuses back.
//!
//! CRCL says SetLengthUnits / SetAngleUnits (and SetForceUnits / SetTorqueUnits) change how
//! every later command and status value is read; InitCanon resets to meter and radian (and
//! newton, newtonMeter). A controller keeps one [`Units`], passes each incoming command
//! through [`Units::command_to_si`], and each outgoing status through [`Units::status_from_si`].
//!
//! Joint positions and speeds are treated as angles (revolute joints); joint force/torque
//! settings, guard limits and sensor readings are left as sent, since their units depend on
//! the device rather than on these settings. Relative rates and fractions have no unit.

use crate::types::*;

/// Metres per unit.
pub fn metres_per(unit: LengthUnit) -> f64 {
    match unit {
        LengthUnit::Meter => 1.0,
        LengthUnit::Millimeter => 0.001,
        LengthUnit::Inch => 0.0254,
    }
}

/// Radians per unit.
pub fn radians_per(unit: AngleUnit) -> f64 {
    match unit {
        AngleUnit::Radian => 1.0,
        AngleUnit::Degree => std::f64::consts::PI / 180.0,
    }
}

/// Newtons per unit (pound-force, ounce-force).
pub fn newtons_per(unit: ForceUnit) -> f64 {
    match unit {
        ForceUnit::Newton => 1.0,
        ForceUnit::Pound => 4.448_221_615_260_5,
        ForceUnit::Ounce => 0.278_013_850_953_781_2,
    }
}

/// Newton-metres per unit.
pub fn newton_metres_per(unit: TorqueUnit) -> f64 {
    match unit {
        TorqueUnit::NewtonMeter => 1.0,
        TorqueUnit::FootPound => 1.355_817_948_331_400_4,
    }
}

/// The units a client currently speaks in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Units {
    /// Set by SetLengthUnits.
    pub length: LengthUnit,
    /// Set by SetAngleUnits.
    pub angle: AngleUnit,
    /// Set by SetForceUnits.
    pub force: ForceUnit,
    /// Set by SetTorqueUnits.
    pub torque: TorqueUnit,
}

/// Conversion factors in one direction.
struct Scale {
    length: f64,
    angle: f64,
    force: f64,
    torque: f64,
    /// Divide rather than multiply (SI to client), so a round trip is exact for SI units.
    inverse: bool,
}

impl Scale {
    fn apply(&self, v: &mut f64, factor: f64) {
        if factor != 1.0 {
            *v = if self.inverse {
                *v / factor
            } else {
                *v * factor
            };
        }
    }
    fn len(&self, v: &mut f64) {
        self.apply(v, self.length);
    }
    fn ang(&self, v: &mut f64) {
        self.apply(v, self.angle);
    }
    fn opt_len(&self, v: &mut Option<f64>) {
        if let Some(v) = v {
            self.len(v);
        }
    }
    fn opt_ang(&self, v: &mut Option<f64>) {
        if let Some(v) = v {
            self.ang(v);
        }
    }
    fn point(&self, p: &mut Point) {
        self.len(&mut p.x);
        self.len(&mut p.y);
        self.len(&mut p.z);
    }
    fn vector(&self, v: &mut Vector, factor: f64) {
        self.apply(&mut v.i, factor);
        self.apply(&mut v.j, factor);
        self.apply(&mut v.k, factor);
    }
    fn rate(&self, r: &mut Rate, factor: f64) {
        if let Rate::Absolute(a) = r {
            self.apply(&mut a.setting, factor);
        }
    }
    fn opt_rate(&self, r: &mut Option<Rate>, factor: f64) {
        if let Some(r) = r {
            self.rate(r, factor);
        }
    }
    fn tolerance(&self, t: &mut PoseTolerance) {
        self.opt_len(&mut t.x_point_tolerance);
        self.opt_len(&mut t.y_point_tolerance);
        self.opt_len(&mut t.z_point_tolerance);
        self.opt_ang(&mut t.x_axis_tolerance);
        self.opt_ang(&mut t.z_axis_tolerance);
    }
    fn pose(&self, p: &mut Pose) {
        self.point(&mut p.point);
        if let Some(set) = &mut p.set {
            self.opt_rate(&mut set.trans_speed, self.length);
            self.opt_rate(&mut set.trans_accel, self.length);
            self.opt_rate(&mut set.rot_speed, self.angle);
            self.opt_rate(&mut set.rot_accel, self.angle);
            if let Some(t) = &mut set.tolerance {
                self.tolerance(t);
            }
        }
    }
    fn joint_tolerances(&self, t: &mut JointPositionsTolerances) {
        for s in &mut t.settings {
            self.ang(&mut s.joint_position_tolerance);
        }
    }
    fn absolute(&self, r: &mut Option<AbsoluteRate>, factor: f64) {
        if let Some(r) = r {
            self.apply(&mut r.setting, factor);
        }
    }
}

impl Units {
    /// Meter, radian, newton, newtonMeter: the state after InitCanon.
    pub fn si() -> Self {
        Units::default()
    }

    fn scale(&self, inverse: bool) -> Scale {
        Scale {
            length: metres_per(self.length),
            angle: radians_per(self.angle),
            force: newtons_per(self.force),
            torque: newton_metres_per(self.torque),
            inverse,
        }
    }

    /// Convert an incoming command's values to SI, then apply any unit change it makes.
    pub fn command_to_si(&mut self, cmd: &mut CrclCommand) {
        convert_command(&self.scale(false), cmd);
        self.observe(cmd);
    }

    /// Apply the unit change a command makes (InitCanon resets to SI).
    pub fn observe(&mut self, cmd: &CrclCommand) {
        match cmd {
            CrclCommand::InitCanon => *self = Units::si(),
            CrclCommand::SetLengthUnits(u) => self.length = *u,
            CrclCommand::SetAngleUnits(u) => self.angle = *u,
            CrclCommand::SetForceUnits(u) => self.force = *u,
            CrclCommand::SetTorqueUnits(u) => self.torque = *u,
            _ => {}
        }
    }

    /// Convert an SI status to the client's units, and report those units in SettingsStatus.
    pub fn status_from_si(&self, status: &mut CrclStatus) {
        convert_status(&self.scale(true), status);
        if let Some(s) = &mut status.settings_status {
            s.length_unit_name = Some(self.length);
            s.angle_unit_name = Some(self.angle);
            s.force_unit_name = Some(self.force);
            s.torque_unit_name = Some(self.torque);
        }
    }

    /// Convert a client-unit status to SI (what a client does with a status it receives).
    pub fn status_to_si(&self, status: &mut CrclStatus) {
        convert_status(&self.scale(false), status);
    }
}

fn convert_command(s: &Scale, cmd: &mut CrclCommand) {
    use CrclCommand::*;
    match cmd {
        MoveTo { end_position, .. } => s.pose(end_position),
        MoveThroughTo { waypoints, .. } => waypoints.iter_mut().for_each(|p| s.pose(p)),
        MoveScrew(m) => {
            if let Some(p) = &mut m.start_position {
                s.pose(p);
            }
            if let Some(p) = &mut m.axis_point {
                s.point(p);
            }
            s.opt_len(&mut m.axial_distance_free);
            s.len(&mut m.axial_distance_screw);
            s.ang(&mut m.turn);
        }
        ActuateJoints {
            actuate_joints,
            joint_tolerances,
        } => {
            for j in actuate_joints {
                s.ang(&mut j.joint_position);
                if let JointDetails::SpeedAccel {
                    joint_speed,
                    joint_accel,
                    ..
                } = &mut j.joint_details
                {
                    s.opt_ang(joint_speed);
                    s.opt_ang(joint_accel);
                }
            }
            if let Some(t) = joint_tolerances {
                s.joint_tolerances(t);
            }
        }
        SetDefaultJointPositionsTolerances(t) => s.joint_tolerances(t),
        SetEndPoseTolerance(t) | SetIntermediatePoseTolerance(t) => s.tolerance(t),
        SetTransSpeed(r) | SetTransAccel(r) => s.rate(r, s.length),
        SetRotSpeed(r) | SetRotAccel(r) => s.rate(r, s.angle),
        _ => {}
    }
}

fn convert_status(s: &Scale, status: &mut CrclStatus) {
    if let Some(j) = &mut status.joint_statuses {
        for j in &mut j.joints {
            s.opt_ang(&mut j.joint_position);
            s.opt_ang(&mut j.joint_velocity);
            if let Some(t) = &mut j.joint_torque_or_force {
                s.apply(t, s.torque);
            }
        }
    }
    if let Some(p) = &mut status.pose_status {
        s.pose(&mut p.pose);
        if let Some(t) = &mut p.twist {
            s.vector(&mut t.linear_velocity, s.length);
            s.vector(&mut t.angular_velocity, s.angle);
        }
        if let Some(w) = &mut p.wrench {
            s.vector(&mut w.force, s.force);
            s.vector(&mut w.moment, s.torque);
        }
    }
    if let Some(g) = &mut status.gripper_status {
        match &mut g.kind {
            GripperKind::Parallel { separation } => s.len(separation),
            GripperKind::Vacuum { .. } => {}
            GripperKind::ThreeFinger(f) => {
                for v in [
                    &mut f.finger1_force,
                    &mut f.finger2_force,
                    &mut f.finger3_force,
                ]
                .into_iter()
                .flatten()
                {
                    s.apply(v, s.force);
                }
            }
        }
    }
    if let Some(set) = &mut status.settings_status {
        convert_settings(s, set);
    }
    if let Some(p) = status
        .guards_statuses
        .as_mut()
        .and_then(|g| g.trigger_pose.as_mut())
    {
        s.pose(p);
    }
}

fn convert_settings(s: &Scale, set: &mut SettingsStatus) {
    for l in &mut set.joint_limits {
        s.opt_ang(&mut l.joint_min_position);
        s.opt_ang(&mut l.joint_max_position);
        s.opt_ang(&mut l.joint_max_velocity);
        if let Some(t) = &mut l.joint_max_torque_or_force {
            s.apply(t, s.torque);
        }
    }
    for t in [
        &mut set.intermediate_pose_tolerance,
        &mut set.end_pose_tolerance,
    ]
    .into_iter()
    .flatten()
    {
        s.tolerance(t);
    }
    for p in [&mut set.max_cartesian_limit, &mut set.min_cartesian_limit]
        .into_iter()
        .flatten()
    {
        s.point(p);
    }
    s.absolute(&mut set.trans_speed_absolute, s.length);
    s.absolute(&mut set.trans_accel_absolute, s.length);
    s.absolute(&mut set.rot_speed_absolute, s.angle);
    s.absolute(&mut set.rot_accel_absolute, s.angle);
    if let Some(t) = &mut set.joint_tolerances {
        s.joint_tolerances(t);
    }
}
