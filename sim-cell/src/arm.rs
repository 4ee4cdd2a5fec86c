//! The kinematic arm: Cartesian moves under speed and acceleration limits.
//!
//! The arm is modelled as a six-axis Cartesian gantry, which is what the NIST kitting cells
//! describe (a robot hung over the cell, tool pointing down): joints 1-3 are linear axes (metres)
//! carrying the tool point along the robot base's x, y and z; joints 4-6 are a roll-pitch-yaw
//! wrist (radians, the tool orientation relative to the base as Z-Y-X Euler angles). A joint move
//! and a straight move therefore follow the same path, and every pose inside the work volume has
//! exactly one joint solution.
//!
//! Each segment of a move follows a trapezoidal velocity profile: the translation and the rotation
//! are each profiled under their own limits, and the slower one sets the segment's duration.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::volume::WorkVolume;

/// How far an axis may be from unit length, or two axes from orthogonal (dot product).
pub const AXIS_TOLERANCE: f64 = 1e-3;

/// Speed and acceleration settings of the arm, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Translation speed, m/s.
    pub trans_speed: f64,
    /// Translation acceleration, m/s².
    pub trans_accel: f64,
    /// Rotation speed, rad/s.
    pub rot_speed: f64,
    /// Rotation acceleration, rad/s².
    pub rot_accel: f64,
}

impl Limits {
    /// The hardware maxima: settings above them are clamped.
    pub const MAX: Limits = Limits {
        trans_speed: 2.0,
        trans_accel: 4.0,
        rot_speed: 3.0,
        rot_accel: 6.0,
    };

    /// The settings after InitCanon.
    pub const DEFAULT: Limits = Limits {
        trans_speed: 0.5,
        trans_accel: 1.0,
        rot_speed: 1.0,
        rot_accel: 2.0,
    };

    /// The same limits with every value clamped to (0, MAX].
    pub fn clamped(self) -> Limits {
        let c = |v: f64, max: f64| {
            if v.is_finite() && v > 0.0 {
                v.min(max)
            } else {
                max
            }
        };
        Limits {
            trans_speed: c(self.trans_speed, Limits::MAX.trans_speed),
            trans_accel: c(self.trans_accel, Limits::MAX.trans_accel),
            rot_speed: c(self.rot_speed, Limits::MAX.rot_speed),
            rot_accel: c(self.rot_accel, Limits::MAX.rot_accel),
        }
    }
}

/// Why a pose cannot be a target.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// An axis is not unit length.
    #[error("{axis} ({i}, {j}, {k}) is not a unit vector (length {len:.6})")]
    NotUnit {
        /// `XAxis` or `ZAxis`.
        axis: &'static str,
        /// Components.
        i: f64,
        /// Components.
        j: f64,
        /// Components.
        k: f64,
        /// Its length.
        len: f64,
    },
    /// XAxis and ZAxis are not orthogonal.
    #[error("XAxis and ZAxis are not orthogonal (dot product {dot:.6})")]
    NotOrthogonal {
        /// Their dot product.
        dot: f64,
    },
    /// A coordinate is NaN or infinite.
    #[error("a pose coordinate is not a finite number")]
    NotFinite,
    /// The point is outside the work volume.
    #[error("point ({x:.4}, {y:.4}, {z:.4}) m is outside the robot's work volume")]
    Unreachable {
        /// Coordinates in metres.
        x: f64,
        /// Coordinates in metres.
        y: f64,
        /// Coordinates in metres.
        z: f64,
    },
}

/// A pose as CRCL states it: a point and two axes, SI units, workstation frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseSpec {
    /// The point, metres.
    pub point: [f64; 3],
    /// The x axis.
    pub x_axis: [f64; 3],
    /// The z axis.
    pub z_axis: [f64; 3],
}

impl PoseSpec {
    /// The axes and point of an isometry.
    pub fn from_isometry(p: &Isometry3<f64>) -> PoseSpec {
        let r = p.rotation;
        PoseSpec {
            point: p.translation.vector.into(),
            x_axis: (r * Vector3::x()).into(),
            z_axis: (r * Vector3::z()).into(),
        }
    }

    /// Check the axes and build the isometry.
    pub fn to_isometry(&self) -> Result<Isometry3<f64>, PoseError> {
        let all = self.point.iter().chain(&self.x_axis).chain(&self.z_axis);
        if !all.into_iter().all(|v| v.is_finite()) {
            return Err(PoseError::NotFinite);
        }
        let x = Vector3::from(self.x_axis);
        let z = Vector3::from(self.z_axis);
        for (axis, v) in [("XAxis", &x), ("ZAxis", &z)] {
            if (v.norm() - 1.0).abs() > AXIS_TOLERANCE {
                return Err(PoseError::NotUnit {
                    axis,
                    i: v.x,
                    j: v.y,
                    k: v.z,
                    len: v.norm(),
                });
            }
        }
        let dot = x.dot(&z);
        if dot.abs() > AXIS_TOLERANCE {
            return Err(PoseError::NotOrthogonal { dot });
        }
        // Re-orthonormalise within the tolerance so that the rotation is exact.
        let z = z.normalize();
        let x = (x - z * x.dot(&z)).normalize();
        let y = z.cross(&x);
        let rot = Rotation3::from_basis_unchecked(&[x, y, z]);
        Ok(Isometry3::from_parts(
            Translation3::from(Vector3::from(self.point)),
            UnitQuaternion::from_rotation_matrix(&rot),
        ))
    }
}

/// A trapezoidal (or, when too short to cruise, triangular) velocity profile over a distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    distance: f64,
    speed: f64,
    accel: f64,
    /// Time spent accelerating (and, symmetrically, decelerating).
    ramp: f64,
    /// Total duration.
    duration: f64,
}

impl Trapezoid {
    /// The fastest profile over `distance` under `speed` and `accel`.
    pub fn new(distance: f64, speed: f64, accel: f64) -> Trapezoid {
        let distance = distance.abs();
        if distance < 1e-12 {
            return Trapezoid {
                distance: 0.0,
                speed,
                accel,
                ramp: 0.0,
                duration: 0.0,
            };
        }
        if distance < speed * speed / accel {
            // Triangular: accelerate to the midpoint and decelerate.
            let ramp = (distance / accel).sqrt();
            Trapezoid {
                distance,
                speed: accel * ramp,
                accel,
                ramp,
                duration: 2.0 * ramp,
            }
        } else {
            let ramp = speed / accel;
            Trapezoid {
                distance,
                speed,
                accel,
                ramp,
                duration: distance / speed + ramp,
            }
        }
    }

    /// Duration, seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The fraction of the distance covered at time `t`.
    pub fn fraction(&self, t: f64) -> f64 {
        if self.distance == 0.0 || t >= self.duration {
            return 1.0;
        }
        let t = t.max(0.0);
        let s = if t < self.ramp {
            0.5 * self.accel * t * t
        } else if t < self.duration - self.ramp {
            0.5 * self.accel * self.ramp * self.ramp + self.speed * (t - self.ramp)
        } else {
            let left = self.duration - t;
            self.distance - 0.5 * self.accel * left * left
        };
        (s / self.distance).clamp(0.0, 1.0)
    }
}

/// One profiled segment between two poses.
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    from: Isometry3<f64>,
    to: Isometry3<f64>,
    /// The slower of the translation and rotation profiles.
    profile: Trapezoid,
}

impl Segment {
    fn new(from: Isometry3<f64>, to: Isometry3<f64>, limits: &Limits) -> Segment {
        let dist = (to.translation.vector - from.translation.vector).norm();
        let angle = from.rotation.angle_to(&to.rotation);
        let trans = Trapezoid::new(dist, limits.trans_speed, limits.trans_accel);
        let rot = Trapezoid::new(angle, limits.rot_speed, limits.rot_accel);
        let profile = if rot.duration() > trans.duration() {
            rot
        } else {
            trans
        };
        Segment { from, to, profile }
    }

    fn pose_at(&self, t: f64) -> Isometry3<f64> {
        let f = self.profile.fraction(t);
        let v = self
            .from
            .translation
            .vector
            .lerp(&self.to.translation.vector, f);
        let r = self
            .from
            .rotation
            .try_slerp(&self.to.rotation, f, 1e-9)
            .unwrap_or(if f < 0.5 {
                self.from.rotation
            } else {
                self.to.rotation
            });
        Isometry3::from_parts(Translation3::from(v), r)
    }
}

/// A planned move: segments through every waypoint, each from rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    segments: Vec<Segment>,
}

impl Motion {
    /// Plan a move from `start` through `targets` under `limits`, checking every target against
    /// the work volume.
    pub fn plan(
        start: Isometry3<f64>,
        targets: &[Isometry3<f64>],
        limits: &Limits,
        volume: &WorkVolume,
    ) -> Result<Motion, PoseError> {
        for t in targets {
            let p = Point3::from(t.translation.vector);
            if !volume.contains(&p) {
                return Err(PoseError::Unreachable {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                });
            }
        }
        let limits = limits.clamped();
        let mut from = start;
        let mut segments = Vec::with_capacity(targets.len());
        for to in targets {
            segments.push(Segment::new(from, *to, &limits));
            from = *to;
        }
        Ok(Motion { segments })
    }

    /// Total duration in simulated seconds.
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|s| s.profile.duration()).sum()
    }

    /// The tool pose `t` seconds after the start.
    pub fn pose_at(&self, mut t: f64) -> Isometry3<f64> {
        for s in &self.segments {
            if t < s.profile.duration() {
                return s.pose_at(t);
            }
            t -= s.profile.duration();
        }
        self.end()
    }

    /// The final pose.
    pub fn end(&self) -> Isometry3<f64> {
        self.segments.last().map_or(Isometry3::identity(), |s| s.to)
    }
}

/// The gantry joint positions of a tool pose relative to the robot base: three linear axes in
/// metres, then roll, pitch and yaw in radians.
pub fn joint_positions(base: &Isometry3<f64>, tool: &Isometry3<f64>) -> [f64; 6] {
    let rel = base.inv_mul(tool);
    let v = rel.translation.vector;
    let (roll, pitch, yaw) = rel.rotation.euler_angles();
    [v.x, v.y, v.z, roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Aabb3;

    fn big() -> WorkVolume {
        WorkVolume {
            boxes: vec![Aabb3 {
                min: [-10.0; 3],
                max: [10.0; 3],
            }],
            widened: false,
        }
    }

    #[test]
    fn a_long_move_cruises_and_a_short_one_does_not() {
        let long = Trapezoid::new(2.0, 0.5, 1.0);
        assert!((long.duration() - (2.0 / 0.5 + 0.5)).abs() < 1e-9);
        let short = Trapezoid::new(0.1, 0.5, 1.0);
        assert!((short.duration() - 2.0 * (0.1f64).sqrt()).abs() < 1e-9);
        assert!((long.fraction(long.duration() / 2.0) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_move_ends_at_its_target_and_passes_its_waypoints() {
        let a = Isometry3::translation(1.0, 0.0, 0.0);
        let b = Isometry3::translation(1.0, 1.0, 0.0);
        let m = Motion::plan(Isometry3::identity(), &[a, b], &Limits::DEFAULT, &big())
            .expect("in volume");
        let first = Segment::new(Isometry3::identity(), a, &Limits::DEFAULT);
        let at_a = m.pose_at(first.profile.duration());
        assert!((at_a.translation.vector - a.translation.vector).norm() < 1e-9);
        assert_eq!(m.pose_at(m.duration() + 1.0), b);
    }

    #[test]
    fn skewed_or_long_axes_are_rejected() {
        let skew = PoseSpec {
            point: [0.0; 3],
            x_axis: [1.0, 0.0, 0.1],
            z_axis: [0.0, 0.0, 1.0],
        };
        assert!(matches!(
            skew.to_isometry(),
            Err(PoseError::NotUnit { axis: "XAxis", .. })
        ));
        let oblique = PoseSpec {
            point: [0.0; 3],
            x_axis: [1.0, 0.0, 0.0],
            z_axis: [0.6, 0.0, 0.8],
        };
        assert!(matches!(
            oblique.to_isometry(),
            Err(PoseError::NotOrthogonal { .. })
        ));
    }

    #[test]
    fn a_target_outside_the_volume_is_unreachable() {
        let far = Isometry3::translation(20.0, 0.0, 0.0);
        let err = Motion::plan(Isometry3::identity(), &[far], &Limits::DEFAULT, &big());
        assert!(matches!(err, Err(PoseError::Unreachable { .. })));
    }

    #[test]
    fn joints_follow_the_tool() {
        let base = Isometry3::translation(0.25, 0.0, 2.0);
        let j = joint_positions(&base, &Isometry3::translation(1.25, 0.5, 1.0));
        assert!(
            (j[0] - 1.0).abs() < 1e-9 && (j[1] - 0.5).abs() < 1e-9 && (j[2] + 1.0).abs() < 1e-9
        );
    }
}
