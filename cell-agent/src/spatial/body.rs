//! Bodies: a named solid at a 6-DOF pose, built from a workstation object or a sensed pose.

use std::f64::consts::PI;
use std::sync::LazyLock;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use ontology::workstation::{Shape, Workstation};

use super::error::SpatialError;
use super::rcc8::Plane;
use super::region::{ConvexRegion, MAX_VERTICES};

/// Sides of the prism that stands in for a cylinder in plane projections; its inscribed
/// polygon is at most `r (1 - cos(pi/16))`, about 2 % of the radius, inside the true circle.
const CYLINDER_SIDES: usize = MAX_VERTICES / 2;

/// The prism's vertex directions, computed once: trigonometry per projection was most of
/// its cost.
static UNIT_CIRCLE: LazyLock<[(f64, f64); CYLINDER_SIDES]> = LazyLock::new(|| {
    std::array::from_fn(|s| {
        let t = std::f64::consts::TAU * s as f64 / CYLINDER_SIDES as f64;
        (t.cos(), t.sin())
    })
});

/// The solid occupied by a body, centred on its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A box with these half extents along its local axes.
    Cuboid {
        /// Half length, half width, half height.
        half_extents: Vector3<f64>,
    },
    /// A cylinder whose axis is its local z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half the height along z.
        half_height: f64,
    },
}

impl Solid {
    /// The solid of an ontology shape (closed or open-topped alike: trays count as solid).
    pub fn from_shape(object: &str, shape: &Shape) -> Result<Solid, SpatialError> {
        let solid = match shape {
            Shape::Boxy {
                length,
                width,
                height,
                ..
            } => Solid::Cuboid {
                half_extents: Vector3::new(length / 2.0, width / 2.0, height / 2.0),
            },
            Shape::Cylindrical {
                diameter, height, ..
            } => Solid::Cylinder {
                radius: diameter / 2.0,
                half_height: height / 2.0,
            },
            Shape::External { model_file, .. } => {
                return Err(SpatialError::NoGeometry {
                    object: object.to_string(),
                    reason: format!("external model `{model_file}` is not loaded"),
                });
            }
        };
        solid.checked(object)
    }

    /// The farthest any point of the solid lies from its centre: how far a turn of the
    /// body carries its boundary, per radian.
    pub fn lever(&self) -> f64 {
        match self {
            Solid::Cuboid { half_extents } => half_extents.norm(),
            Solid::Cylinder {
                radius,
                half_height,
            } => radius.hypot(*half_height),
        }
    }

    /// Half the height along the local z axis.
    pub fn half_height(&self) -> f64 {
        match self {
            Solid::Cuboid { half_extents } => half_extents.z,
            Solid::Cylinder { half_height, .. } => *half_height,
        }
    }

    /// Rejects empty or non-finite solids, which have no interior to relate.
    fn checked(self, object: &str) -> Result<Solid, SpatialError> {
        let dims = match self {
            Solid::Cuboid { half_extents } => [half_extents.x, half_extents.y, half_extents.z],
            Solid::Cylinder {
                radius,
                half_height,
            } => [radius, radius, half_height],
        };
        if dims.iter().all(|d| d.is_finite() && *d > 0.0) {
            Ok(self)
        } else {
            Err(SpatialError::NoGeometry {
                object: object.to_string(),
                reason: format!("extents {dims:?} are not all positive"),
            })
        }
    }
}

/// A named solid at a pose in the workstation frame.
///
/// `pose` follows the ontology: the object's origin is the bottom centre of its shape. The
/// solid's centre, which every computation uses, is half its height up the object's z axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The object's name.
    pub name: String,
    solid: Solid,
    pose: Isometry3<f64>,
    centre: Isometry3<f64>,
}

impl Body {
    /// A body with this solid at this pose (bottom centre).
    pub fn new(
        name: impl Into<String>,
        pose: Isometry3<f64>,
        solid: Solid,
    ) -> Result<Body, SpatialError> {
        let name = name.into();
        let solid = solid.checked(&name)?;
        let mut body = Body {
            name,
            solid,
            pose,
            centre: pose,
        };
        body.set_pose(pose)?;
        Ok(body)
    }

    /// A body from an ontology shape at this pose (bottom centre).
    pub fn from_shape(
        name: impl Into<String>,
        pose: Isometry3<f64>,
        shape: &Shape,
    ) -> Result<Body, SpatialError> {
        let name = name.into();
        let solid = Solid::from_shape(&name, shape)?;
        Body::new(name, pose, solid)
    }

    /// A vacuum cup end effector from the robot's tool-tip pose (CRCL PoseStatus): a cylinder
    /// of the cup's diameter and length lying behind the tip, since CRCL's tool z axis points
    /// out of the tool towards the work.
    pub fn vacuum_cup(
        name: impl Into<String>,
        tool_tip: Isometry3<f64>,
        cup_diameter: f64,
        length: f64,
    ) -> Result<Body, SpatialError> {
        // Flipping z makes the tip the bottom centre of a cup that extends back up the tool.
        let flipped = tool_tip * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        let solid = Solid::Cylinder {
            radius: cup_diameter / 2.0,
            half_height: length / 2.0,
        };
        Body::new(name, flipped, solid)
    }

    /// Moves the body, e.g. to a pose vision has just sensed.
    pub fn set_pose(&mut self, pose: Isometry3<f64>) -> Result<(), SpatialError> {
        let finite = pose.translation.vector.iter().all(|v| v.is_finite())
            && pose.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(SpatialError::NonFinite {
                object: self.name.clone(),
                what: "pose",
            });
        }
        self.pose = pose;
        self.centre = pose * Translation3::new(0.0, 0.0, self.solid.half_height());
        Ok(())
    }

    /// The pose of the object's origin (bottom centre).
    pub fn pose(&self) -> &Isometry3<f64> {
        &self.pose
    }

    /// The pose of the solid's centre.
    pub fn centre(&self) -> &Isometry3<f64> {
        &self.centre
    }

    /// The solid.
    pub fn solid(&self) -> &Solid {
        &self.solid
    }

    /// The solid's lever (`Solid::lever`).
    pub fn lever(&self) -> f64 {
        self.solid.lever()
    }

    /// The exact extent `[min, max]` of the body along each world axis (its world AABB).
    pub fn extents(&self) -> [[f64; 2]; 3] {
        let r = self.centre.rotation.to_rotation_matrix();
        let m = r.matrix();
        let c = self.centre.translation.vector;
        std::array::from_fn(|i| {
            let half = match self.solid {
                Solid::Cuboid { half_extents: h } => {
                    m[(i, 0)].abs() * h.x + m[(i, 1)].abs() * h.y + m[(i, 2)].abs() * h.z
                }
                Solid::Cylinder {
                    radius,
                    half_height,
                } => {
                    // The axis contributes its own projection, the caps a disc's.
                    let a = m[(i, 2)];
                    a.abs() * half_height + radius * (1.0 - a * a).max(0.0).sqrt()
                }
            };
            [c[i] - half, c[i] + half]
        })
    }

    /// The projection of the body onto a world plane.
    pub fn region(&self, plane: Plane) -> ConvexRegion {
        let [u, v] = plane.axes();
        if self.is_world_aligned_box() {
            // Most workstation objects stand square to the world: their shadow is the
            // rectangle of their extents, with no hull to build.
            let e = self.extents();
            return ConvexRegion::rectangle([e[u][0], e[v][0]], [e[u][1], e[v][1]]);
        }
        if let Some(region) = self.aligned_cylinder_region(plane) {
            return region;
        }
        let mut points = [Vector2::zeros(); MAX_VERTICES];
        let n = self.for_each_vertex(|k, p| points[k] = Vector2::new(p[u], p[v]));
        ConvexRegion::hull(&points[..n])
    }

    /// Whether the body is a box whose edges run along the world axes, so that its extents
    /// describe it exactly.
    pub fn is_world_aligned_box(&self) -> bool {
        if !matches!(self.solid, Solid::Cuboid { .. }) {
            return false;
        }
        let r = self.centre.rotation.to_rotation_matrix();
        // Each column of a signed permutation matrix has one entry of magnitude 1.
        r.matrix()
            .column_iter()
            .all(|c| c.iter().any(|x| (x.abs() - 1.0).abs() < 1e-12))
    }

    /// Whether the body's shadow on `plane` is exactly the rectangle of its extents.
    pub fn is_rectangle_on(&self, plane: Plane) -> bool {
        if self.is_world_aligned_box() {
            return true;
        }
        let Solid::Cylinder { .. } = self.solid else {
            return false;
        };
        let r = self.centre.rotation.to_rotation_matrix();
        let axis = r.matrix().column(2);
        plane
            .axes()
            .iter()
            .any(|&i| (axis[i].abs() - 1.0).abs() < 1e-12)
    }

    /// The shadow of a cylinder standing along a world axis, without a hull: the rectangle
    /// of its extents on a plane containing the axis (exact), else the inscribed 16-gon
    /// (its turn about its own axis is ignored, as for a circle).
    fn aligned_cylinder_region(&self, plane: Plane) -> Option<ConvexRegion> {
        let Solid::Cylinder { radius, .. } = self.solid else {
            return None;
        };
        let r = self.centre.rotation.to_rotation_matrix();
        let axis = r.matrix().column(2);
        let along = (0..3).find(|&i| (axis[i].abs() - 1.0).abs() < 1e-12)?;
        let [u, v] = plane.axes();
        if along == u || along == v {
            let e = self.extents();
            return Some(ConvexRegion::rectangle(
                [e[u][0], e[v][0]],
                [e[u][1], e[v][1]],
            ));
        }
        let c = self.centre.translation.vector;
        let mut points = [Vector2::zeros(); CYLINDER_SIDES];
        for (p, (cos, sin)) in points.iter_mut().zip(UNIT_CIRCLE.iter()) {
            *p = Vector2::new(c[u] + radius * cos, c[v] + radius * sin);
        }
        Some(ConvexRegion::from_convex(&points))
    }

    /// Calls `f` with each vertex of the solid (a cylinder's inscribed prism) in world
    /// coordinates; returns how many there were.
    fn for_each_vertex(&self, mut f: impl FnMut(usize, Vector3<f64>)) -> usize {
        match self.solid {
            Solid::Cuboid { half_extents: h } => {
                for k in 0..8 {
                    let sign = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    let local = Vector3::new(sign(1) * h.x, sign(2) * h.y, sign(4) * h.z);
                    f(k, (self.centre * Point3::from(local)).coords);
                }
                8
            }
            Solid::Cylinder {
                radius,
                half_height,
            } => {
                for (s, (cos, sin)) in UNIT_CIRCLE.iter().enumerate() {
                    let (x, y) = (radius * cos, radius * sin);
                    for (cap, z) in [-half_height, half_height].into_iter().enumerate() {
                        let p = self.centre * Point3::new(x, y, z);
                        f(2 * s + cap, p.coords);
                    }
                }
                2 * CYLINDER_SIDES
            }
        }
    }
}

/// The bodies of every workstation object with known geometry, at their resolved world poses;
/// also the names of the objects left out because they have none (the root, robots, kits).
pub fn workstation_bodies(ws: &Workstation) -> (Vec<Body>, Vec<String>) {
    let mut bodies = Vec::new();
    let mut without = Vec::new();
    for (name, object) in &ws.objects {
        let body = ws
            .shape_of(name)
            .map(|shape| Body::from_shape(name.clone(), object.world_pose, shape));
        match body {
            Some(Ok(body)) => bodies.push(body),
            _ => without.push(name.clone()),
        }
    }
    (bodies, without)
}
