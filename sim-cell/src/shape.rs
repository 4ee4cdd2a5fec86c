//! Object geometry as parry3d shapes: what the sim uses for contact, support and tops.
//!
//! parry3d 0.25 is the last line built on nalgebra, so poses stay `Isometry3<f64>` everywhere and
//! are cast to parry's `f32` only here, at this one boundary. The NIST shapes put the origin at
//! the bottom centre; parry's shapes are centred (and its cylinder runs along y), so each body
//! keeps the offset from the object origin to the parry shape.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ontology::workstation::Shape;
use parry3d::bounding_volume::Aabb;
use parry3d::query::Ray;
use parry3d::shape::SharedShape;

/// Thickness of the floor plate that stands in for an open-topped container when something lands.
const FLOOR_PLATE: f64 = 0.001;

/// The parry3d geometry of one object.
#[derive(Clone)]
pub struct Body {
    /// The whole solid, for contact and bounding boxes.
    solid: SharedShape,
    /// From the object origin to the solid's centre.
    solid_offset: Isometry3<f64>,
    /// What a falling object lands on: the solid, or the floor plate of an open container.
    support: SharedShape,
    /// From the object origin to the support's centre.
    support_offset: Isometry3<f64>,
}

impl std::fmt::Debug for Body {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Body")
            .field("solid_offset", &self.solid_offset)
            .finish_non_exhaustive()
    }
}

impl Body {
    /// The body of a NIST shape; `None` for external shapes, whose geometry is not loaded.
    pub fn from_shape(shape: &Shape) -> Option<Body> {
        match *shape {
            Shape::Boxy {
                length,
                width,
                height,
                has_top,
            } => {
                let (hx, hy, hz) = (length / 2.0, width / 2.0, height / 2.0);
                let solid = SharedShape::cuboid(hx as f32, hy as f32, hz as f32);
                let plate = SharedShape::cuboid(hx as f32, hy as f32, (FLOOR_PLATE / 2.0) as f32);
                Some(Body::new(
                    solid,
                    plate,
                    height,
                    has_top,
                    Isometry3::identity(),
                ))
            }
            Shape::Cylindrical {
                diameter,
                height,
                has_top,
            } => {
                let r = (diameter / 2.0) as f32;
                let solid = SharedShape::cylinder((height / 2.0) as f32, r);
                let plate = SharedShape::cylinder((FLOOR_PLATE / 2.0) as f32, r);
                // parry's cylinder axis is y; the NIST axis is z.
                let turn = Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    ),
                );
                Some(Body::new(solid, plate, height, has_top, turn))
            }
            Shape::External { .. } => None,
        }
    }

    fn new(
        solid: SharedShape,
        plate: SharedShape,
        height: f64,
        has_top: bool,
        turn: Isometry3<f64>,
    ) -> Body {
        let solid_offset = Isometry3::translation(0.0, 0.0, height / 2.0) * turn;
        let (support, support_offset) = if has_top {
            (solid.clone(), solid_offset)
        } else {
            (
                plate,
                Isometry3::translation(0.0, 0.0, FLOOR_PLATE / 2.0) * turn,
            )
        };
        Body {
            solid,
            solid_offset,
            support,
            support_offset,
        }
    }

    /// The world-frame bounding box of the solid at an object pose.
    pub fn aabb(&self, pose: &Isometry3<f64>) -> Aabb {
        self.solid
            .compute_aabb(&to_f32(&(pose * self.solid_offset)))
    }

    /// The centre of the top of the bounding box: where a gripper or suction cup meets the object.
    pub fn top_centre(&self, pose: &Isometry3<f64>) -> Point3<f64> {
        let b = self.aabb(pose);
        let c = b.center();
        Point3::new(c.x as f64, c.y as f64, b.maxs.z as f64)
    }

    /// The lowest point of the bounding box below its centre.
    pub fn bottom_centre(&self, pose: &Isometry3<f64>) -> Point3<f64> {
        let b = self.aabb(pose);
        let c = b.center();
        Point3::new(c.x as f64, c.y as f64, b.mins.z as f64)
    }

    /// How far a point falls straight down before meeting this body's support, within `max_drop`.
    pub fn drop_onto(
        &self,
        pose: &Isometry3<f64>,
        from: &Point3<f64>,
        max_drop: f64,
    ) -> Option<f64> {
        let ray = Ray::new(from.cast::<f32>(), -Vector3::<f32>::z());
        let at = to_f32(&(pose * self.support_offset));
        self.support
            .cast_ray(&at, &ray, max_drop as f32, true)
            .map(f64::from)
    }

    /// The gap between this body and another (0 when they touch or overlap).
    pub fn distance(
        &self,
        pose: &Isometry3<f64>,
        other: &Body,
        other_pose: &Isometry3<f64>,
    ) -> f64 {
        let a = to_f32(&(pose * self.solid_offset));
        let b = to_f32(&(other_pose * other.solid_offset));
        // Cuboids and cylinders are convex: the dispatcher supports every pair.
        parry3d::query::distance(&a, &*self.solid.0, &b, &*other.solid.0)
            .map_or(f64::INFINITY, f64::from)
    }
}

/// The one cast from the model's `f64` poses to parry's `f32`.
fn to_f32(pose: &Isometry3<f64>) -> Isometry3<f32> {
    pose.cast::<f32>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part() -> Body {
        Body::from_shape(&Shape::Boxy {
            length: 0.1,
            width: 0.08,
            height: 0.15,
            has_top: true,
        })
        .expect("boxy shapes have geometry")
    }

    #[test]
    fn top_of_a_box_sits_its_height_above_the_origin() {
        let top = part().top_centre(&Isometry3::translation(1.0, 2.0, 0.5));
        assert!((top - Point3::new(1.0, 2.0, 0.65)).norm() < 1e-6);
    }

    #[test]
    fn an_open_tray_is_landed_on_at_its_floor() {
        let tray = Body::from_shape(&Shape::Boxy {
            length: 0.6,
            width: 0.3,
            height: 0.2,
            has_top: false,
        })
        .expect("geometry");
        let fall = tray
            .drop_onto(&Isometry3::identity(), &Point3::new(0.1, 0.0, 0.5), 10.0)
            .expect("the ray meets the floor plate");
        assert!((fall - (0.5 - FLOOR_PLATE)).abs() < 1e-5);
    }

    #[test]
    fn a_cylinder_stands_on_its_base() {
        let can = Body::from_shape(&Shape::Cylindrical {
            diameter: 0.1,
            height: 0.3,
            has_top: true,
        })
        .expect("geometry");
        let b = can.aabb(&Isometry3::identity());
        assert!((b.mins.z).abs() < 1e-6 && (b.maxs.z - 0.3).abs() < 1e-6);
    }

    #[test]
    fn stacked_boxes_touch() {
        let p = part();
        let d = p.distance(
            &Isometry3::identity(),
            &p,
            &Isometry3::translation(0.0, 0.0, 0.15),
        );
        assert!(d < 1e-5);
    }
}
