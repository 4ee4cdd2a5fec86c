//! The spatial relation of one body to another: RCC-8 on each plane and axis, the cardinal
//! directions, and an exact 3D contact test.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d::query;
use parry3d::shape::{Cuboid, Cylinder, Shape};

use super::band::Bands;
use super::body::{Body, Solid};
use super::rcc8::{Axis, CardinalDirection, Measures, Plane, Rcc8};
use super::region::ConvexRegion;

/// A band for benches and tests of geometry alone: 1 mm. BuildKit never falls back on it;
/// it decides within the skill set's sensing tolerance.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// Everything measured about body `a` relative to body `b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Relation {
    /// RCC-8 of the projections of `a` and `b` onto each world plane, in `Plane::XY_XZ_YZ` order.
    pub per_plane: [(Plane, Rcc8); 3],
    /// RCC-8 of the extents of `a` and `b` along each world axis (SOAP's `X-EC`, ...).
    pub per_axis: [(Axis, Rcc8); 3],
    /// The cardinal directions in which `a` lies from `b`.
    pub cardinal: Vec<CardinalDirection>,
    /// Whether the solids touch in 3D: `|distance|` within the boundary band.
    pub contact: bool,
    /// Signed 3D distance between the solids: the gap, or minus the penetration depth.
    pub distance: f64,
}

impl Relation {
    /// The relation on one plane.
    pub fn plane(&self, plane: Plane) -> Rcc8 {
        self.per_plane[plane as usize].1
    }

    /// The relation along one axis.
    pub fn axis(&self, axis: Axis) -> Rcc8 {
        self.per_axis[axis.index()].1
    }

    /// Whether `a` lies in this direction from `b`.
    pub fn is(&self, direction: CardinalDirection) -> bool {
        self.cardinal.contains(&direction)
    }
}

/// Relates body `a` to body `b` within `bands` (metres; a single `f64` is one band for both).
///
/// Planes: each body is projected exactly onto the plane (its convex hull) and the two
/// regions are classified by `ConvexRegion::classify`. Axes: the bodies' exact extents along
/// each world axis are classified as intervals. Both, and contact, within the boundary band.
/// Cardinal directions: which side of `b`'s centre `a`'s centre lies on, along each axis,
/// beyond the direction band (`cardinal_directions`). Contact: parry3d's distance (or
/// penetration depth) between the true solids.
pub fn relate(a: &Body, b: &Body, bands: impl Into<Bands>) -> Relation {
    let bands = bands.into();
    let (pa, pb) = (Projection::of(a), Projection::of(b));
    let distance = if a.is_world_aligned_box() && b.is_world_aligned_box() {
        aligned_box_distance(&pa.extents, &pb.extents)
    } else {
        signed_distance(a, b).unwrap_or_else(|| extent_separation(&pa.extents, &pb.extents))
    };
    Relation {
        contact: distance.abs() <= bands.boundary,
        distance,
        ..relate_projections(&pa, &pb, bands)
    }
}

/// A body's projections onto the world axes and planes, computed once so that one body can
/// be related to many.
#[derive(Debug, Clone)]
pub(crate) struct Projection {
    /// Extent along each world axis.
    extents: [[f64; 2]; 3],
    /// Region on each plane, in `Plane::XY_XZ_YZ` order.
    regions: [ConvexRegion; 3],
    /// Whether each region is exactly the rectangle of the extents.
    rectangles: [bool; 3],
}

impl Projection {
    /// The projections of a body.
    pub(crate) fn of(body: &Body) -> Projection {
        Projection {
            extents: body.extents(),
            regions: Plane::XY_XZ_YZ.map(|plane| body.region(plane)),
            rectangles: Plane::XY_XZ_YZ.map(|plane| body.is_rectangle_on(plane)),
        }
    }
}

/// The relation of two projected bodies without the 3D measurement: `contact` is false and
/// `distance` NaN. Only the index uses it, for ISRs, which are built from the rest alone.
pub(crate) fn relate_projections(a: &Projection, b: &Projection, bands: Bands) -> Relation {
    let tol = bands.boundary;
    let (ea, eb) = (&a.extents, &b.extents);
    let measures: [Measures; 3] = std::array::from_fn(|i| Measures::of_intervals(ea[i], eb[i]));
    let per_axis = Axis::XYZ.map(|axis| (axis, measures[axis.index()].classify(tol)));
    let per_plane = Plane::XY_XZ_YZ.map(|plane| {
        let [u, v] = plane.axes();
        let k = plane as usize;
        // Extents apart by more than `tol` along an axis of the plane put the regions apart
        // by more than that too; two rectangles are settled by their sides.
        let rel = if per_axis[u].1 == Rcc8::Dc || per_axis[v].1 == Rcc8::Dc {
            Rcc8::Dc
        } else if a.rectangles[k] && b.rectangles[k] {
            Measures::of_rectangles(measures[u], measures[v]).classify(tol)
        } else {
            a.regions[k].classify(&b.regions[k], tol)
        };
        (plane, rel)
    });
    Relation {
        per_plane,
        per_axis,
        cardinal: cardinal_directions(ea, eb, bands.direction),
        contact: false,
        distance: f64::NAN,
    }
}

/// The directions `a` lies in from `b`: along each axis, the side of `b`'s centre that `a`'s
/// centre is on, when they are more than `band` apart (the direction band: centres, which a
/// turn does not move, are off by less than boundaries are).
///
/// Centres, not whole extents, because skill documents combine a direction with overlap:
/// `Partially-In` is `z+` with the x-z shadows partially overlapping, which no pair wholly
/// above one another satisfies. Extent midpoints are the solids' centres (boxes and
/// cylinders are symmetric).
fn cardinal_directions(
    ea: &[[f64; 2]; 3],
    eb: &[[f64; 2]; 3],
    band: f64,
) -> Vec<CardinalDirection> {
    Axis::XYZ
        .into_iter()
        .filter_map(|axis| {
            let i = axis.index();
            let offset = (ea[i][0] + ea[i][1] - eb[i][0] - eb[i][1]) / 2.0;
            (offset.abs() > band).then(|| CardinalDirection::along(axis, offset > 0.0))
        })
        .collect()
}

/// How far apart (metres) a single parry3d contact query still reports the distance.
const NEAR: f32 = 0.05;

/// Signed distance between the solids by parry3d, or `None` if it cannot compute it.
///
/// parry3d works in f32, so the query is posed in `a`'s frame: the relative pose keeps
/// sub-micrometre precision however far the bodies are from the workstation origin.
fn signed_distance(a: &Body, b: &Body) -> Option<f64> {
    let (sa, fa) = parry_solid(a);
    let (sb, fb) = parry_solid(b);
    let relative: Isometry3<f32> = fa.inv_mul(&fb).cast::<f32>();
    let origin = Isometry3::identity();
    // One contact query answers near pairs, touching or not; only far ones need a second.
    let near = query::contact(&origin, sa.as_ref(), &relative, sb.as_ref(), NEAR).ok()?;
    if let Some(contact) = near {
        return Some(f64::from(contact.dist));
    }
    let gap = query::distance(&origin, sa.as_ref(), &relative, sb.as_ref()).ok()?;
    Some(f64::from(gap))
}

/// A body's solid as a parry3d shape, held by value so that a query never allocates.
enum ParrySolid {
    /// A box.
    Cuboid(Cuboid),
    /// A cylinder, standing along parry's y axis.
    Cylinder(Cylinder),
}

impl ParrySolid {
    /// The shape, for parry3d's queries.
    fn as_ref(&self) -> &dyn Shape {
        match self {
            ParrySolid::Cuboid(c) => c,
            ParrySolid::Cylinder(c) => c,
        }
    }
}

/// The parry3d shape of a body and its frame (parry's cylinders stand along y, ours along z).
fn parry_solid(body: &Body) -> (ParrySolid, Isometry3<f64>) {
    match *body.solid() {
        Solid::Cuboid { half_extents } => (
            ParrySolid::Cuboid(Cuboid::new(half_extents.cast::<f32>())),
            *body.centre(),
        ),
        Solid::Cylinder {
            radius,
            half_height,
        } => {
            let z_up =
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            (
                ParrySolid::Cylinder(Cylinder::new(half_height as f32, radius as f32)),
                body.centre() * z_up,
            )
        }
    }
}

/// The exact signed distance between two world-aligned boxes, from their extents: the
/// Euclidean gap, or minus the penetration depth (the shortest translation along an axis
/// that separates them).
fn aligned_box_distance(ea: &[[f64; 2]; 3], eb: &[[f64; 2]; 3]) -> f64 {
    let gaps: [f64; 3] = std::array::from_fn(|i| (eb[i][0] - ea[i][1]).max(ea[i][0] - eb[i][1]));
    if gaps.iter().any(|&g| g > 0.0) {
        gaps.iter().map(|g| g.max(0.0).powi(2)).sum::<f64>().sqrt()
    } else {
        gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A lower bound on the distance from the world extents alone, should parry3d fail.
fn extent_separation(ea: &[[f64; 2]; 3], eb: &[[f64; 2]; 3]) -> f64 {
    (0..3)
        .map(|i| (eb[i][0] - ea[i][1]).max(ea[i][0] - eb[i][1]))
        .fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A band and a step exact in binary, so that "exactly at the edge" is exact.
    const E: f64 = 0.25;
    const D: f64 = 1.0 / 1024.0;

    /// The unit cube's extents raised by `dz`.
    fn raised(dz: f64) -> [[f64; 2]; 3] {
        [[0.0, 1.0], [0.0, 1.0], [dz, 1.0 + dz]]
    }

    #[test]
    fn a_direction_needs_the_centres_more_than_its_band_apart() {
        let level = raised(0.0);
        let above = vec![CardinalDirection::GreaterZ];
        let below = vec![CardinalDirection::SmallerZ];
        assert_eq!(cardinal_directions(&raised(E + D), &level, E), above);
        assert!(cardinal_directions(&raised(E), &level, E).is_empty());
        assert!(cardinal_directions(&raised(-E), &level, E).is_empty());
        assert_eq!(cardinal_directions(&raised(-E - D), &level, E), below);
    }

    #[test]
    fn directions_and_boundaries_are_decided_in_their_own_bands() {
        // A cup standing on a plate it is sunk into, centres 7/32 apart: within a boundary
        // band of 1/4, beyond a direction band of 1/8.
        let cuboid = |x: f64, y: f64, z: f64| Solid::Cuboid {
            half_extents: Vector3::new(x, y, z),
        };
        let at = |z: f64| Isometry3::translation(0.0, 0.0, z);
        let cup = Body::new("cup", at(0.0), cuboid(E, E, E)).expect("cup");
        let plate = Body::new("plate", at(0.0), cuboid(1.0, 1.0, E / 8.0)).expect("plate");
        let bands = Bands {
            boundary: E,
            direction: E / 2.0,
        };
        assert!(relate(&cup, &plate, bands).is(CardinalDirection::GreaterZ));
        assert!(!relate(&cup, &plate, E).is(CardinalDirection::GreaterZ));
        assert_eq!(
            relate(&cup, &plate, bands).per_plane,
            relate(&cup, &plate, E).per_plane
        );
    }

    /// The rectangle shortcut must give what the general polygon test gives.
    #[test]
    fn rectangles_from_sides_agree_with_polygons() {
        let tol = 1e-3;
        let offsets = [
            -1.5, -1.0011, -1.0009, -0.9991, -0.5, 0.0, 0.0004, 0.25, 0.9989, 1.0008,
        ];
        let b = ([0.0, 0.0], [1.0, 1.0]);
        for dx in offsets {
            for dy in offsets {
                for size in [0.5, 1.0, 2.0] {
                    let a = ([dx, dy], [dx + size, dy + size * 0.8]);
                    let by_sides = Measures::of_rectangles(
                        Measures::of_intervals([a.0[0], a.1[0]], [b.0[0], b.1[0]]),
                        Measures::of_intervals([a.0[1], a.1[1]], [b.0[1], b.1[1]]),
                    )
                    .classify(tol);
                    let by_polygons = ConvexRegion::rectangle(a.0, a.1)
                        .classify(&ConvexRegion::rectangle(b.0, b.1), tol);
                    assert_eq!(by_sides, by_polygons, "a = {a:?}");
                }
            }
        }
    }
}
