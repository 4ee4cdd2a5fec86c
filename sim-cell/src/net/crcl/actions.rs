//! How CRCL commands (already in SI units) become the sim's [`Action`]s, after their values
//! pass [`values::check`].

use crcl::{CrclCommand, Pose, Rate};

use super::values::{self, ValueError};
use crate::arm::PoseSpec;
use crate::cell::{self, Action};

/// The sim's view of a CRCL command (already in SI units), or why its values are refused.
pub fn action_of(cmd: &CrclCommand) -> Result<Action, ValueError> {
    use CrclCommand as C;
    values::check(cmd)?;
    Ok(match cmd {
        C::InitCanon => Action::InitCanon,
        C::EndCanon => Action::EndCanon,
        C::MoveTo { end_position, .. } => Action::MoveTo(spec_of(end_position)),
        C::MoveThroughTo { waypoints, .. } => {
            Action::MoveThroughTo(waypoints.iter().map(spec_of).collect())
        }
        C::CloseToolChanger => Action::CloseToolChanger,
        C::OpenToolChanger => Action::OpenToolChanger,
        C::SetEndEffector { setting } => Action::SetEndEffector(*setting),
        C::SetTransSpeed(r) => Action::SetTransSpeed(rate_of(r)),
        C::SetTransAccel(r) => Action::SetTransAccel(rate_of(r)),
        C::SetRotSpeed(r) => Action::SetRotSpeed(rate_of(r)),
        C::SetRotAccel(r) => Action::SetRotAccel(rate_of(r)),
        C::Dwell { dwell_time } => Action::Dwell(*dwell_time),
        C::StopMotion(_) => Action::StopMotion,
        // Settings the sim keeps no state for, and reports that change nothing in the world.
        C::SetLengthUnits(_)
        | C::SetAngleUnits(_)
        | C::SetForceUnits(_)
        | C::SetTorqueUnits(_)
        | C::SetEndPoseTolerance(_)
        | C::SetIntermediatePoseTolerance(_)
        | C::SetMotionCoordination { .. }
        | C::SetDefaultJointPositionsTolerances(_)
        | C::ConfigureJointReports { .. }
        | C::ConfigureStatusReport(_)
        | C::Message { .. }
        | C::EnableGripper { .. }
        | C::DisableGripper { .. }
        // The sim has no sensors or tunable parameters to set: accepted, nothing changes.
        | C::EnableSensor { .. }
        | C::DisableSensor { .. }
        | C::SetRobotParameters(_)
        | C::SetEndEffectorParameters(_)
        | C::EnableRobotParameterStatus { .. }
        | C::DisableRobotParameterStatus { .. }
        | C::GetStatus => Action::Accept(cmd.type_name().to_string()),
        // Joint space, screw motions, programs and loops are not modelled: a gantry sim that
        // pretended to run them would lie about the world.
        C::ActuateJoints { .. }
        | C::MoveScrew(_)
        | C::RunProgram { .. }
        | C::LoopBlockStart { .. }
        | C::LoopBlockEnd { .. } => Action::Unsupported(cmd.type_name().to_string()),
    })
}

fn spec_of(p: &Pose) -> PoseSpec {
    PoseSpec {
        point: [p.point.x, p.point.y, p.point.z],
        x_axis: [p.x_axis.i, p.x_axis.j, p.x_axis.k],
        z_axis: [p.z_axis.i, p.z_axis.j, p.z_axis.k],
    }
}

fn rate_of(r: &Rate) -> cell::Rate {
    match r {
        Rate::Absolute(a) => cell::Rate::Absolute(a.setting),
        Rate::Relative(f) => cell::Rate::Relative(f.fraction),
    }
}
