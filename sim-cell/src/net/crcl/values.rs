//! Which command values the sim's controller accepts. A value out of range is refused with
//! `CRCL_Error` before it reaches the sim: a NaN or an infinity would otherwise reach
//! arithmetic that panics (an infinite Dwell is an unrepresentable `Duration`) or poisons the
//! world with NaN poses.

use crcl::{CrclCommand, JointPositionsTolerances, Pose, PoseTolerance, Rate};
use std::ops::RangeInclusive;

/// The longest Dwell the controller takes, seconds (a day): far beyond any real wait, and
/// short enough that sim time stays meaningful.
pub const MAX_DWELL_SECS: f64 = 86_400.0;

/// A command value the controller refuses; the message is the StateDescription.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// A number out of its range (NaN and infinities included).
    #[error("{command} refused: {field} is {value}; it must be {rule}")]
    OutOfRange {
        /// The command's type name, e.g. `DwellType`.
        command: &'static str,
        /// The element, e.g. `DwellTime` or `Waypoint 2 XAxis`.
        field: String,
        /// The value as received (in SI units).
        value: f64,
        /// What it must be.
        rule: &'static str,
    },
    /// A list the command needs is empty.
    #[error("{command} refused: it has no {field}")]
    Missing {
        /// The command's type name.
        command: &'static str,
        /// The missing element.
        field: &'static str,
    },
}

/// Check every value of a command (in SI units) the sim would act on.
pub fn check(cmd: &CrclCommand) -> Result<(), ValueError> {
    use CrclCommand as C;
    let name = cmd.type_name();
    match cmd {
        C::Dwell { dwell_time } => within(
            name,
            "DwellTime",
            *dwell_time,
            0.0..=MAX_DWELL_SECS,
            "from 0 to 86400 seconds",
        ),
        C::MoveTo { end_position, .. } => pose(name, "EndPosition", end_position),
        C::MoveThroughTo { waypoints, .. } => {
            if waypoints.is_empty() {
                return Err(ValueError::Missing {
                    command: name,
                    field: "Waypoint",
                });
            }
            waypoints
                .iter()
                .enumerate()
                .try_for_each(|(i, w)| pose(name, &format!("Waypoint {}", i + 1), w))
        }
        C::SetEndEffector { setting } => {
            within(name, "Setting", *setting, 0.0..=1.0, "from 0 to 1")
        }
        C::SetTransSpeed(r) | C::SetTransAccel(r) | C::SetRotSpeed(r) | C::SetRotAccel(r) => {
            rate(name, r)
        }
        C::SetEndPoseTolerance(t) | C::SetIntermediatePoseTolerance(t) => pose_tolerance(name, t),
        C::SetDefaultJointPositionsTolerances(t) => joint_tolerances(name, t),
        _ => Ok(()),
    }
}

fn within(
    command: &'static str,
    field: &str,
    value: f64,
    range: RangeInclusive<f64>,
    rule: &'static str,
) -> Result<(), ValueError> {
    // `contains` is false for NaN, so NaN is refused with the rest.
    if range.contains(&value) {
        return Ok(());
    }
    Err(ValueError::OutOfRange {
        command,
        field: field.to_string(),
        value,
        rule,
    })
}

/// Finite coordinates and non-zero axes; unit length and orthogonality are the arm's checks
/// (`PoseError`), which say by how much they miss.
fn pose(command: &'static str, field: &str, p: &Pose) -> Result<(), ValueError> {
    let point = [("X", p.point.x), ("Y", p.point.y), ("Z", p.point.z)];
    for (axis, v) in point {
        finite(command, &format!("{field} Point {axis}"), v)?;
    }
    for (axis, v) in [("XAxis", &p.x_axis), ("ZAxis", &p.z_axis)] {
        let field = format!("{field} {axis}");
        for (part, c) in [("I", v.i), ("J", v.j), ("K", v.k)] {
            finite(command, &format!("{field} {part}"), c)?;
        }
        let length = (v.i * v.i + v.j * v.j + v.k * v.k).sqrt();
        if length == 0.0 {
            return Err(ValueError::OutOfRange {
                command,
                field: format!("{field} length"),
                value: length,
                rule: "1 (a unit vector)",
            });
        }
    }
    Ok(())
}

fn finite(command: &'static str, field: &str, value: f64) -> Result<(), ValueError> {
    within(
        command,
        field,
        value,
        f64::MIN..=f64::MAX,
        "a finite number",
    )
}

fn rate(command: &'static str, r: &Rate) -> Result<(), ValueError> {
    match r {
        Rate::Absolute(a) => {
            // Above zero: a zero speed would make every later move last for ever.
            within(
                command,
                "Setting",
                a.setting,
                f64::MIN_POSITIVE..=f64::MAX,
                "above 0",
            )
        }
        Rate::Relative(f) => within(
            command,
            "Fraction",
            f.fraction,
            f64::MIN_POSITIVE..=1.0,
            "above 0 and at most 1",
        ),
    }
}

fn pose_tolerance(command: &'static str, t: &PoseTolerance) -> Result<(), ValueError> {
    let fields = [
        ("XPointTolerance", t.x_point_tolerance),
        ("YPointTolerance", t.y_point_tolerance),
        ("ZPointTolerance", t.z_point_tolerance),
        ("XAxisTolerance", t.x_axis_tolerance),
        ("ZAxisTolerance", t.z_axis_tolerance),
    ];
    fields
        .into_iter()
        .filter_map(|(field, v)| v.map(|v| (field, v)))
        .try_for_each(|(field, v)| tolerance(command, field, v))
}

fn joint_tolerances(command: &'static str, t: &JointPositionsTolerances) -> Result<(), ValueError> {
    t.settings.iter().try_for_each(|s| {
        let field = format!("joint {} JointPositionTolerance", s.joint_number);
        tolerance(command, &field, s.joint_position_tolerance)
    })
}

fn tolerance(command: &'static str, field: &str, value: f64) -> Result<(), ValueError> {
    within(
        command,
        field,
        value,
        0.0..=f64::MAX,
        "a finite number, 0 or more",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crcl::{Point, Vector};

    fn down(x: f64) -> Pose {
        Pose::new(
            Point::new(x, 0.0, 1.0),
            Vector::new(1.0, 0.0, 0.0),
            Vector::new(0.0, 0.0, -1.0),
        )
    }

    fn refused(cmd: CrclCommand) -> String {
        match check(&cmd) {
            Err(e) => e.to_string(),
            Ok(()) => panic!("{cmd:?} was accepted"),
        }
    }

    #[test]
    fn dwells_must_be_finite_and_bounded() {
        assert!(check(&CrclCommand::Dwell { dwell_time: 0.5 }).is_ok());
        assert!(check(&CrclCommand::Dwell { dwell_time: 0.0 }).is_ok());
        let why = refused(CrclCommand::Dwell {
            dwell_time: f64::INFINITY,
        });
        assert_eq!(
            why,
            "DwellType refused: DwellTime is inf; it must be from 0 to 86400 seconds"
        );
        refused(CrclCommand::Dwell {
            dwell_time: f64::NAN,
        });
        refused(CrclCommand::Dwell { dwell_time: -1.0 });
        refused(CrclCommand::Dwell { dwell_time: 1e300 });
    }

    #[test]
    fn poses_must_be_finite_with_non_zero_axes() {
        let ok = CrclCommand::MoveTo {
            move_straight: true,
            end_position: down(1.0),
        };
        assert!(check(&ok).is_ok());
        let why = refused(CrclCommand::MoveTo {
            move_straight: true,
            end_position: down(f64::NAN),
        });
        assert!(why.contains("EndPosition Point X is NaN"), "{why}");
        let mut zero = down(1.0);
        zero.z_axis = Vector::new(0.0, 0.0, 0.0);
        let why = refused(CrclCommand::MoveThroughTo {
            move_straight: true,
            waypoints: vec![down(1.0), zero],
            num_positions: 2,
        });
        assert!(why.contains("Waypoint 2 ZAxis length is 0"), "{why}");
        refused(CrclCommand::MoveThroughTo {
            move_straight: true,
            waypoints: vec![],
            num_positions: 0,
        });
    }

    #[test]
    fn rates_settings_and_tolerances_have_ranges() {
        assert!(check(&CrclCommand::SetTransSpeed(Rate::absolute(0.2))).is_ok());
        assert!(check(&CrclCommand::SetRotAccel(Rate::relative(1.0))).is_ok());
        let why = refused(CrclCommand::SetTransSpeed(Rate::absolute(-1.0)));
        assert!(why.contains("Setting is -1; it must be above 0"), "{why}");
        refused(CrclCommand::SetTransAccel(Rate::absolute(0.0)));
        refused(CrclCommand::SetRotSpeed(Rate::absolute(f64::INFINITY)));
        refused(CrclCommand::SetRotAccel(Rate::relative(1.5)));
        refused(CrclCommand::SetEndEffector { setting: f64::NAN });
        refused(CrclCommand::SetEndEffector { setting: 1.1 });
        let tol = PoseTolerance {
            x_point_tolerance: Some(-0.001),
            ..PoseTolerance::default()
        };
        let why = refused(CrclCommand::SetEndPoseTolerance(tol));
        assert!(why.contains("XPointTolerance is -0.001"), "{why}");
        let joints = JointPositionsTolerances {
            name: None,
            settings: vec![crcl::JointPositionToleranceSetting {
                name: None,
                joint_number: 3,
                joint_position_tolerance: f64::NAN,
            }],
        };
        let why = refused(CrclCommand::SetDefaultJointPositionsTolerances(joints));
        assert!(
            why.contains("joint 3 JointPositionTolerance is NaN"),
            "{why}"
        );
    }
}
