//! [`SimHandler`], a [`crcl::CrclHandler`] that runs each command on the sim as a task and
//! reports its progress, and [`status_of`], the cell as a CRCLStatus.
//!
//! A new command aborts the running one, which leaves the arm where it was. Every failure is a
//! `CRCL_Error` status with a StateDescription: a value the sim refuses ([`super::values`]), a
//! command that fails on the sim, and a command task that panics.

use crcl::{
    AbsoluteRate, CommandInstance, CommandState, CommandStatus, CrclStatus, GripperKind,
    GripperStatus, JointStatus, JointStatuses, Point, Pose, PoseStatus, SettingsStatus, Vector,
};
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::task::JoinHandle;

use super::actions::action_of;
use crate::arm::PoseSpec;
use crate::cell::{Action, SimCell};

/// The StateDescription of a command whose task panicked.
const PANICKED: &str = "the simulator failed while running this command (its task panicked)";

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

impl Current {
    /// A command that ended before any task started (a refused value).
    fn ended(id: i64, end: Progress) -> Current {
        Current {
            id,
            progress: Arc::new(Mutex::new(end)),
            task: None,
        }
    }
}

/// Where a command task reports how it ended. Dropped unsettled while its task unwinds from a
/// panic, it reports `CRCL_Error`, so that a panic never leaves the status at CRCL_Working.
struct Outcome {
    report: Option<Arc<Mutex<Progress>>>,
}

impl Outcome {
    fn settle(mut self, end: Progress) {
        if let Some(report) = self.report.take() {
            *lock(&report) = end;
        }
    }
}

impl Drop for Outcome {
    fn drop(&mut self) {
        // Unsettled and not unwinding means the task was aborted by a newer command, whose own
        // progress the status reports now: nothing to say about this one.
        let Some(report) = self.report.take() else {
            return;
        };
        if std::thread::panicking() {
            tracing::error!("a CRCL command task panicked; reporting CRCL_Error");
            *lock(&report) = Progress::Error(PANICKED.into());
        }
    }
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

    /// Run `action` as a task reporting on command `id`.
    fn start(&self, id: i64, action: Action) -> Current {
        let progress = Arc::new(Mutex::new(Progress::Working));
        let cell = self.cell.clone();
        let outcome = Outcome {
            report: Some(progress.clone()),
        };
        let task = tokio::spawn(async move {
            let end = match cell.execute(action).await {
                Ok(()) => Progress::Done,
                Err(e) => Progress::Error(e.to_string()),
            };
            outcome.settle(end);
        });
        Current {
            id,
            progress,
            task: Some(task),
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl crcl::CrclHandler for SimHandler {
    fn command(&mut self, instance: CommandInstance) {
        // Preempt, even for a refused command: the status reports the newest CommandID.
        if let Some(task) = self.current.take().and_then(|c| c.task) {
            task.abort();
        }
        let id = instance.command.id;
        self.current = Some(match action_of(&instance.command.body) {
            Ok(action) => self.start(id, action),
            Err(refused) => {
                tracing::info!(id, %refused, "refusing a CRCL command");
                Current::ended(id, Progress::Error(refused.to_string()))
            }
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

fn pose_of(s: &PoseSpec) -> Pose {
    let [x, y, z] = s.point;
    let v = |a: [f64; 3]| Vector::new(a[0], a[1], a[2]);
    Pose::new(Point::new(x, y, z), v(s.x_axis), v(s.z_axis))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_panicking_command_task_reports_crcl_error() {
        let progress = Arc::new(Mutex::new(Progress::Working));
        let outcome = Outcome {
            report: Some(progress.clone()),
        };
        let task = tokio::spawn(async move {
            let _outcome = outcome;
            panic!("a bug in the sim");
        });
        assert!(task.await.is_err_and(|e| e.is_panic()));
        assert_eq!(*lock(&progress), Progress::Error(PANICKED.into()));
    }

    #[tokio::test]
    async fn an_aborted_command_task_leaves_its_progress_alone() {
        let progress = Arc::new(Mutex::new(Progress::Working));
        let outcome = Outcome {
            report: Some(progress.clone()),
        };
        let task = tokio::spawn(async move {
            let _outcome = outcome;
            std::future::pending::<()>().await;
        });
        task.abort();
        assert!(task.await.is_err_and(|e| e.is_cancelled()));
        assert_eq!(*lock(&progress), Progress::Working);
    }
}
