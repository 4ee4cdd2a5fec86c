//! The spatial relation of one body to another: RCC-8 on each plane and axis, the cardinal
//! directions, and an exact 3D contact test.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d::query;
use parry3d::shape::{Cuboid, Cylinder, Shape};

use super::body::{Body, Solid};
use super::rcc8::{Axis, CardinalDirection, Plane, Rcc8, classify_intervals};

/// The contact tolerance used unless a skill says otherwise: 1 mm. A gap or an overlap of at
/// most this much counts as touching (EC), and boundaries this close count as tangential.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// Everything measured about body `a` relative to body `b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Relation {
    /// RCC-8 of the projections of `a` and `b` onto each world plane, in `Plane::ALL` order.
    pub per_plane: [(Plane, Rcc8); 3],
    /// RCC-8 of the extents of `a` and `b` along each world axis (SOAP's `X-EC`, ...).
    pub per_axis: [(Axis, Rcc8); 3],
    /// The cardinal directions in which `a` lies from `b`.
    pub cardinal: Vec<CardinalDirection>,
    /// Whether the solids touch in 3D: `|distance| <= tol`.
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

/// Relates body `a` to body `b` with contact tolerance `tol` (metres).
///
/// Planes: each body is projected exactly onto the plane (its convex hull) and the two
/// regions are classified by `ConvexRegion::classify`. Axes: the bodies' exact extents along
/// each world axis are classified as intervals. Cardinal directions: which side of `b`'s
/// centre `a`'s centre lies on, along each axis (`cardinal_directions`). Contact: parry3d's
/// distance (or penetration depth) between the true solids.
pub fn relate(a: &Body, b: &Body, tol: f64) -> Relation {
    let (ea, eb) = (a.extents(), b.extents());
    let per_axis = Axis::ALL.map(|axis| {
        let i = axis.index();
        (axis, classify_intervals(ea[i], eb[i], tol))
    });
    let per_plane =
        Plane::ALL.map(|plane| (plane, a.region(plane).classify(&b.region(plane), tol)));
    let cardinal = cardinal_directions(&ea, &eb, tol);
    let distance = signed_distance(a, b).unwrap_or_else(|| extent_separation(&ea, &eb));
    Relation {
        per_plane,
        per_axis,
        cardinal,
        contact: distance.abs() <= tol,
        distance,
    }
}

/// The directions `a` lies in from `b`: along each axis, the side of `b`'s centre that `a`'s
/// centre is on, when they are more than `tol` apart.
///
/// Centres, not whole extents, because skill documents combine a direction with overlap:
/// `Partially-In` is `z+` with the x-z shadows partially overlapping, which no pair wholly
/// above one another satisfies. Extent midpoints are the solids' centres (boxes and
/// cylinders are symmetric).
fn cardinal_directions(ea: &[[f64; 2]; 3], eb: &[[f64; 2]; 3], tol: f64) -> Vec<CardinalDirection> {
    Axis::ALL
        .into_iter()
        .filter_map(|axis| {
            let i = axis.index();
            let offset = (ea[i][0] + ea[i][1] - eb[i][0] - eb[i][1]) / 2.0;
            (offset.abs() > tol).then(|| CardinalDirection::along(axis, offset > 0.0))
        })
        .collect()
}

/// Signed distance between the solids by parry3d, or `None` if it cannot compute it.
///
/// parry3d works in f32, so the query is posed in `a`'s frame: the relative pose keeps
/// sub-micrometre precision however far the bodies are from the workstation origin.
fn signed_distance(a: &Body, b: &Body) -> Option<f64> {
    let (sa, fa) = parry_solid(a);
    let (sb, fb) = parry_solid(b);
    let relative: Isometry3<f32> = fa.inv_mul(&fb).cast::<f32>();
    let origin = Isometry3::identity();
    let gap = query::distance(&origin, sa.as_ref(), &relative, sb.as_ref()).ok()?;
    if gap > 0.0 {
        return Some(f64::from(gap));
    }
    let contact = query::contact(&origin, sa.as_ref(), &relative, sb.as_ref(), 0.0).ok()?;
    Some(contact.map_or(0.0, |c| f64::from(c.dist.min(0.0))))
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

/// A lower bound on the distance from the world extents alone, should parry3d fail.
fn extent_separation(ea: &[[f64; 2]; 3], eb: &[[f64; 2]; 3]) -> f64 {
    (0..3)
        .map(|i| (eb[i][0] - ea[i][1]).max(ea[i][0] - eb[i][1]))
        .fold(f64::NEG_INFINITY, f64::max)
}
