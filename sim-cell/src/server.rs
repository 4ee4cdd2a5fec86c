//! The cell's CRCL face: [`SimHandler`], a [`crcl::CrclHandler`] that runs each command on the
//! sim, and [`serve`], the TCP loop that feeds it.
//!
//! The handler starts each command as a task on the sim (a new command aborts the running one,
//! which leaves the arm where it was) and reports its progress. Every failure is a `CRCL_Error`
//! status with a StateDescription; nothing here closes a connection.
//!
//! [`serve`] is built from the crcl crate's server pieces (`FrameReader`, the XML codec and
//! `Units`) rather than `crcl::serve`, for two things the handler trait cannot express: after an
//! injected arm failure has been reported once, the arm answers nothing at all; and the gantry's
//! linear joints 1-3 are reported in length units (crcl's `Units` treats every joint as
//! revolute).
// NEEDS(crcl): `CrclHandler::status` returning `Option<CrclStatus>` (None = stay silent) and a
// per-joint unit kind would let the sim use `crcl::serve` directly.

use crcl::{
    AbsoluteRate, CommandInstance, CommandState, CommandStatus, CrclCommand, CrclStatus,
    GripperKind, GripperStatus, JointStatus, JointStatuses, Point, Pose, PoseStatus, Rate,
    SettingsStatus, Vector,
};
use crcl::{CrclHandler, FrameError, FrameReader, LengthUnit, Units};
use std::sync::{Arc, Mutex};
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};
use tokio::task::JoinHandle;

use crate::arm::PoseSpec;
use crate::cell::{self, Action, SimCell};

/// How a command ended, or that it is still running.
#[derive(Debug, Clone, PartialEq)]
enum Progress {
    Working,
    Done,
    Error(String),
}

/// The command the status reports on.
struct Current {
    id: i64,
    progress: Arc<Mutex<Progress>>,
    task: Option<JoinHandle<()>>,
}

/// Serves one simulated cell to the crcl server half.
pub struct SimHandler {
    cell: SimCell,
    current: Option<Current>,
}

impl SimHandler {
    /// A handler driving this cell.
    pub fn new(cell: SimCell) -> SimHandler {
        SimHandler {
            cell,
            current: None,
        }
    }

    /// The cell it drives.
    pub fn cell(&self) -> &SimCell {
        &self.cell
    }

    /// Whether the arm has failed and reported it, after which it must answer nothing.
    pub fn silent(&self) -> bool {
        self.cell.failed().is_some()
            && self
                .current
                .as_ref()
                .is_some_and(|c| matches!(*lock(&c.progress), Progress::Error(_)))
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl crcl::CrclHandler for SimHandler {
    fn command(&mut self, instance: CommandInstance) {
        // Preempt: the running command's task stops at its next await point.
        if let Some(task) = self.current.take().and_then(|c| c.task) {
            task.abort();
        }
        let id = instance.command.id;
        let action = action_of(&instance.command.body);
        let progress = Arc::new(Mutex::new(Progress::Working));
        let cell = self.cell.clone();
        let report = progress.clone();
        let task = tokio::spawn(async move {
            let end = match cell.execute(action).await {
                Ok(()) => Progress::Done,
                Err(e) => Progress::Error(e.to_string()),
            };
            *lock(&report) = end;
        });
        self.current = Some(Current {
            id,
            progress,
            task: Some(task),
        });
    }

    fn status(&mut self) -> CrclStatus {
        let (id, progress) = match &self.current {
            None => (0, None),
            Some(c) => (c.id, Some(lock(&c.progress).clone())),
        };
        let (state, description) = match progress {
            None => (CommandState::Ready, None),
            Some(Progress::Working) => (CommandState::Working, None),
            Some(Progress::Done) => (CommandState::Done, None),
            Some(Progress::Error(why)) => (CommandState::Error, Some(why)),
        };
        status_of(&self.cell, id, state, description)
    }
}

/// The sim's view of a CRCL command (already in SI units).
pub fn action_of(cmd: &CrclCommand) -> Action {
    use CrclCommand as C;
    match cmd {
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
        | C::GetStatus => Action::Accept(cmd.type_name().to_string()),
        other => Action::Unsupported(other.type_name().to_string()),
    }
}

fn spec_of(p: &Pose) -> PoseSpec {
    PoseSpec {
        point: [p.point.x, p.point.y, p.point.z],
        x_axis: [p.x_axis.i, p.x_axis.j, p.x_axis.k],
        z_axis: [p.z_axis.i, p.z_axis.j, p.z_axis.k],
    }
}

fn pose_of(s: &PoseSpec) -> Pose {
    let [x, y, z] = s.point;
    let v = |a: [f64; 3]| Vector::new(a[0], a[1], a[2]);
    Pose::new(Point::new(x, y, z), v(s.x_axis), v(s.z_axis))
}

fn rate_of(r: &Rate) -> cell::Rate {
    match r {
        Rate::Absolute(a) => cell::Rate::Absolute(a.setting),
        Rate::Relative(f) => cell::Rate::Relative(f.fraction),
    }
}

/// A full status of the cell in SI units, reporting on command `id`.
pub fn status_of(
    cell: &SimCell,
    id: i64,
    state: CommandState,
    description: Option<String>,
) -> CrclStatus {
    let arm = cell.status();
    let joints = arm
        .joints
        .iter()
        .enumerate()
        .map(|(i, q)| JointStatus {
            name: None,
            joint_number: i as i32 + 1,
            joint_position: Some(*q),
            joint_torque_or_force: None,
            joint_velocity: None,
        })
        .collect();
    let gripper = arm.effector.as_ref().map(|(name, vacuum)| GripperStatus {
        name: None,
        gripper_name: nmtoken(name),
        options: vec![],
        holding_object: Some(arm.holding.is_some()),
        kind: if *vacuum {
            GripperKind::Vacuum {
                is_powered: arm.setting > 0.0,
            }
        } else {
            // Openness as a separation, for a gripper whose full opening is 0.1 m.
            GripperKind::Parallel {
                separation: arm.setting * 0.1,
            }
        },
    });
    let abs = |v: f64| {
        Some(AbsoluteRate {
            name: None,
            setting: v,
        })
    };
    let settings = SettingsStatus {
        end_effector_setting: Some(arm.setting),
        trans_speed_absolute: abs(arm.limits.trans_speed),
        trans_accel_absolute: abs(arm.limits.trans_accel),
        rot_speed_absolute: abs(arm.limits.rot_speed),
        rot_accel_absolute: abs(arm.limits.rot_accel),
        min_cartesian_limit: arm.reach.map(|b| Point::new(b.min[0], b.min[1], b.min[2])),
        max_cartesian_limit: arm.reach.map(|b| Point::new(b.max[0], b.max[1], b.max[2])),
        ..SettingsStatus::default()
    };
    CrclStatus {
        name: None,
        command_status: CommandStatus {
            command_id: id,
            command_state: state,
            state_description: description,
            ..CommandStatus::default()
        },
        joint_statuses: Some(JointStatuses { name: None, joints }),
        pose_status: Some(PoseStatus {
            name: None,
            pose: pose_of(&arm.tool),
            twist: None,
            wrench: None,
            configuration: None,
        }),
        gripper_status: gripper,
        settings_status: Some(settings),
        sensor_statuses: None,
        guards_statuses: None,
    }
}

/// GripperName is an NMTOKEN: no spaces.
fn nmtoken(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_alphanumeric() || "._-:".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Why serving stopped.
#[derive(Debug, thiserror::Error)]
#[error("{context}: {source}")]
pub struct ServeError {
    /// What was being done.
    pub context: String,
    /// The socket error.
    pub source: std::io::Error,
}

/// Controller state shared by every connection: one arm, one set of units.
struct Controller {
    handler: SimHandler,
    units: Units,
    status_id: i64,
    /// The arm's failure has been reported; from now on it answers nothing.
    failure_reported: bool,
}

/// Accept CRCL clients forever, one task per connection, all driving the same cell. Returns
/// only when accepting fails; drop or abort the future to stop serving.
pub async fn serve(listener: TcpListener, cell: SimCell) -> Result<(), ServeError> {
    let controller = Arc::new(Mutex::new(Controller {
        handler: SimHandler::new(cell),
        units: Units::si(),
        status_id: 0,
        failure_reported: false,
    }));
    loop {
        let (stream, peer) = listener.accept().await.map_err(|source| ServeError {
            context: "accepting a CRCL client".into(),
            source,
        })?;
        let _ = stream.set_nodelay(true);
        tracing::debug!(%peer, "CRCL client connected");
        let controller = Arc::clone(&controller);
        tokio::spawn(async move {
            if let Err(e) = connection(stream, controller).await {
                tracing::debug!(%peer, error = %e, "CRCL connection ended");
            }
        });
    }
}

async fn connection(
    stream: TcpStream,
    controller: Arc<Mutex<Controller>>,
) -> Result<(), ServeError> {
    let (read, mut write) = stream.into_split();
    let mut reader = FrameReader::new(read);
    loop {
        let text = match reader.next_frame().await {
            Ok(Some(text)) => text,
            Ok(None) => return Ok(()),
            Err(FrameError::Io(source)) => {
                return Err(ServeError {
                    context: "reading from a CRCL client".into(),
                    source,
                });
            }
            Err(e) => {
                tracing::warn!(error = %e, "skipping a bad CRCL message");
                continue;
            }
        };
        let Some(reply) = dispatch(&text, &controller) else {
            continue;
        };
        write
            .write_all(reply.as_bytes())
            .await
            .map_err(|source| ServeError {
                context: "writing a CRCL status".into(),
                source,
            })?;
    }
}

/// Handle one document; the status text to send back, if any.
fn dispatch(text: &str, controller: &Mutex<Controller>) -> Option<String> {
    let mut instance = match crcl::decode_command_instance(text) {
        Ok(i) => i,
        Err(e) => {
            tracing::warn!(error = %e, "skipping a CRCL message that does not decode");
            return None;
        }
    };
    let mut c = lock(controller);
    if c.failure_reported {
        return None;
    }
    if instance.command.body != CrclCommand::GetStatus {
        c.units.command_to_si(&mut instance.command.body);
        c.handler.command(instance);
        return None;
    }
    let mut status = c.handler.status();
    if c.handler.silent() {
        c.failure_reported = true;
    }
    c.status_id += 1;
    status.command_status.status_id = c.status_id;
    let si_joints = status.joint_statuses.clone();
    c.units.status_from_si(&mut status);
    restore_linear_joints(&mut status, si_joints, c.units.length);
    Some(crcl::encode_status(&status))
}

/// Joints 1-3 of the gantry are linear: report them in length units, not angle units.
fn restore_linear_joints(status: &mut CrclStatus, si: Option<JointStatuses>, length: LengthUnit) {
    let (Some(out), Some(si)) = (&mut status.joint_statuses, si) else {
        return;
    };
    let per = crcl::units::metres_per(length);
    for (o, s) in out.joints.iter_mut().zip(si.joints).take(3) {
        o.joint_position = s.joint_position.map(|m| m / per);
    }
}
