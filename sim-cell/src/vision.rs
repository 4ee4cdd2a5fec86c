//! The cell's vision system: locating objects, contacts, quality and orientation checks.
//!
//! Vision sees the true simulated world (so it sees offsets, drops and missing parts that the
//! ontology does not), adds seeded Gaussian noise to the poses it reports, stamps each answer
//! with the sim clock, and answers nothing during a blackout. The Rust API is
//! [`crate::SimCell::vision`]; the network face is the Zenoh queryable in [`crate::net::vision`].

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

use crate::arm::PoseSpec;
use crate::effector;
use crate::faults::VisionNoise;
use crate::volume::Aabb3;
use crate::world::{Mount, World};

/// Bodies closer than this are in contact, metres.
pub const CONTACT_DISTANCE: f64 = 0.002;

/// What to look for. Every given criterion must match.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LocateQuery {
    /// An object name.
    pub name: Option<String>,
    /// A SKU name.
    pub sku: Option<String>,
    /// An ontology class name (`Part`, `KitTray`, `EndEffector`, ...).
    pub class: Option<String>,
    /// Only objects whose origin lies in this workstation-frame box.
    pub region: Option<Aabb3>,
}

/// One object seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sighting {
    /// Object name.
    pub name: String,
    /// Ontology class name.
    pub class: String,
    /// SKU, if any.
    pub sku: Option<String>,
    /// Measured pose (with noise), workstation frame.
    pub pose: PoseSpec,
    /// Sim time of the measurement, seconds.
    pub timestamp: f64,
}

impl Sighting {
    /// The measured pose as an isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        // A PoseSpec made from an isometry always has unit, orthogonal axes.
        self.pose.to_isometry().unwrap_or(Isometry3::identity())
    }
}

/// Why vision gave no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VisionError {
    /// A blackout is in force.
    #[error("vision blackout at sim time {at:.3} s")]
    Blackout {
        /// Sim time of the query.
        at: f64,
    },
    /// The object is not in the world (removed, or never there).
    #[error("vision sees no object named {0}")]
    NotSeen(String),
    /// The object is not a part.
    #[error("{0} is not a part")]
    NotAPart(String),
}

/// Locate objects matching a query, in name order.
pub fn locate(
    world: &World,
    q: &LocateQuery,
    noise: &VisionNoise,
    rng: &mut StdRng,
    now: f64,
) -> Vec<Sighting> {
    let mut out = Vec::new();
    for o in world.objects.values() {
        let matches = q.name.as_ref().is_none_or(|n| n == &o.name)
            && q.sku.as_ref().is_none_or(|s| o.sku.as_ref() == Some(s))
            && q.class.as_ref().is_none_or(|c| c == o.class.type_name());
        let Some(pose) = world.pose(&o.name).filter(|_| matches) else {
            continue;
        };
        let inside = q
            .region
            .is_none_or(|r| r.contains(&Point3::from(pose.translation.vector)));
        if inside {
            out.push(Sighting {
                name: o.name.clone(),
                class: o.class.type_name().to_string(),
                sku: o.sku.clone(),
                pose: PoseSpec::from_isometry(&noisy(pose, noise, rng)),
                timestamp: now,
            });
        }
    }
    out
}

/// Objects in contact with `name`, in name order: bodies within [`CONTACT_DISTANCE`], plus the
/// effector holding it or the object it holds.
pub fn contacts(world: &World, name: &str) -> Result<Vec<String>, VisionError> {
    let o = world
        .objects
        .get(name)
        .ok_or_else(|| VisionError::NotSeen(name.to_string()))?;
    let mut out: Vec<String> = Vec::new();
    if let (Some(body), Some(pose)) = (&o.body, world.pose(name)) {
        for other in world.objects.values().filter(|x| x.name != name) {
            let (Some(ob), Some(op)) = (&other.body, world.pose(&other.name)) else {
                continue;
            };
            if body.distance(&pose, ob, &op) <= CONTACT_DISTANCE {
                out.push(other.name.clone());
            }
        }
    }
    let grip = |a: &str, b: &str| {
        world
            .objects
            .get(a)
            .is_some_and(|x| x.mount == Mount::Object(b.to_string()))
            && world.objects.get(b).is_some_and(|y| y.mount == Mount::Tool)
    };
    for other in world.objects.keys() {
        if (grip(name, other) || grip(other, name)) && !out.contains(other) {
            out.push(other.clone());
        }
    }
    out.sort();
    Ok(out)
}

/// Quality check: whether a part is faulty.
pub fn is_faulty(world: &World, part: &str) -> Result<bool, VisionError> {
    Ok(a_part(world, part)?.faulty)
}

/// Orientation check: whether a part is upside down.
pub fn is_flipped(world: &World, part: &str) -> Result<bool, VisionError> {
    a_part(world, part)?;
    Ok(effector::is_flipped(world, part))
}

/// The true z axis of a part (the orientation check compares it with an expected axis).
pub fn z_axis(world: &World, part: &str) -> Result<Vector3<f64>, VisionError> {
    a_part(world, part)?;
    let p = world
        .pose(part)
        .ok_or_else(|| VisionError::NotSeen(part.to_string()))?;
    Ok(p.rotation * Vector3::z())
}

fn a_part<'a>(world: &'a World, part: &str) -> Result<&'a crate::world::SimObject, VisionError> {
    let o = world
        .objects
        .get(part)
        .ok_or_else(|| VisionError::NotSeen(part.to_string()))?;
    if o.class != ontology::workstation::ObjectClass::Part {
        return Err(VisionError::NotAPart(part.to_string()));
    }
    Ok(o)
}

/// A standard normal draw (Box-Muller), so that no distribution crate is needed.
fn gaussian(rng: &mut StdRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A pose as vision reports it: Gaussian noise of `position_sigma` on each axis, and a turn
/// of `angle_sigma` about a random axis (public so that tests of verification perturb
/// sensed poses with the model the sim uses).
pub fn noisy(pose: Isometry3<f64>, noise: &VisionNoise, rng: &mut StdRng) -> Isometry3<f64> {
    if noise.position_sigma <= 0.0 && noise.angle_sigma <= 0.0 {
        return pose;
    }
    let d = Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * noise.position_sigma;
    let axis = Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng));
    let angle = gaussian(rng) * noise.angle_sigma;
    let turn = Unit::try_new(axis, 1e-12).map_or(UnitQuaternion::identity(), |a| {
        UnitQuaternion::from_axis_angle(&a, angle)
    });
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + d),
        turn * pose.rotation,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::little_world;
    use rand::SeedableRng;

    #[test]
    fn locate_by_sku_in_a_region() {
        let w = little_world();
        let mut rng = StdRng::seed_from_u64(1);
        let q = LocateQuery {
            sku: Some("sku_a".into()),
            region: Some(Aabb3 {
                min: [2.0, 0.0, -1.0],
                max: [3.0, 1.0, 1.0],
            }),
            ..LocateQuery::default()
        };
        let seen = locate(&w, &q, &VisionNoise::default(), &mut rng, 4.0);
        let names: Vec<&str> = seen.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["part_a_1"]);
        assert_eq!(seen[0].timestamp, 4.0);
        assert_eq!(
            seen[0].pose,
            PoseSpec::from_isometry(&w.pose("part_a_1").expect("pose"))
        );
    }

    #[test]
    fn noise_is_seeded_and_bounded() {
        let w = little_world();
        let noise = VisionNoise {
            position_sigma: 0.001,
            angle_sigma: 0.001,
        };
        let q = LocateQuery {
            class: Some("Part".into()),
            ..LocateQuery::default()
        };
        let a = locate(&w, &q, &noise, &mut StdRng::seed_from_u64(9), 0.0);
        let b = locate(&w, &q, &noise, &mut StdRng::seed_from_u64(9), 0.0);
        assert_eq!(a, b);
        let truth = w.pose(&a[0].name).expect("pose");
        let err = (a[0].isometry().translation.vector - truth.translation.vector).norm();
        assert!(err > 0.0 && err < 0.01, "error {err}");
    }

    #[test]
    fn a_part_in_a_tray_touches_the_tray() {
        let w = little_world();
        let c = contacts(&w, "part_a_1").expect("seen");
        assert_eq!(c, ["part_a_tray"]);
        let t = contacts(&w, "kit_tray_1").expect("seen");
        assert_eq!(t, ["work_table_1"]);
    }

    #[test]
    fn checks_need_a_part() {
        let w = little_world();
        assert_eq!(is_faulty(&w, "part_a_1"), Ok(false));
        assert_eq!(is_flipped(&w, "part_a_1"), Ok(false));
        assert!(matches!(
            is_faulty(&w, "kit_tray_1"),
            Err(VisionError::NotAPart(_))
        ));
        assert!(matches!(
            is_flipped(&w, "nope"),
            Err(VisionError::NotSeen(_))
        ));
    }
}
