//! The bodies PredicateEvaluation relates: every sensed object with a shape, the attached
//! effector and the robot's flange from CRCL's PoseStatus, and kits in their trays.

use nalgebra::{Isometry3, Translation3, Vector3};
use ontology::workstation::ObjectClass;

use crate::spatial::{Body, Solid, SpatialError, SpatialIndex};
use crate::state::WorldState;

/// Size of the box standing in for the robot's tool flange (the ontology gives the robot no
/// shape); what matters is that it touches the attached effector and nothing else.
const FLANGE: f64 = 0.03;

/// A vacuum cup's diameter and length from its ontology properties.
fn cup_size(state: &WorldState, effector: &str) -> Option<(f64, f64)> {
    let props = &state.workstation.objects.get(effector)?.properties;
    let d = props.get("CupDiameter")?.trim().parse().ok()?;
    let l = props.get("Length")?.trim().parse().ok()?;
    Some((d, l))
}

/// The bodies of the state, indexed.
pub fn index(state: &WorldState) -> Result<SpatialIndex, SpatialError> {
    let mut bodies = Vec::new();
    let attached = state.robot.as_ref().and_then(|r| r.effector.clone());
    for (name, pose) in &state.poses {
        let Some(class) = state.class_of(name) else {
            continue;
        };
        let body = match class {
            ObjectClass::Robot | ObjectClass::KittingWorkstation => None,
            ObjectClass::EndEffector(_) => effector_body(state, name, pose, attached.as_deref()),
            _ => state
                .workstation
                .shape_of(name)
                .and_then(|s| Body::from_shape(name.clone(), *pose, s).ok()),
        };
        bodies.extend(body);
    }
    kit_bodies(state, &mut bodies);
    bodies.extend(flange_body(state, attached.as_deref()));
    SpatialIndex::build(bodies)
}

/// The attached effector hangs from the tool point; one in a holder stands at its pose.
fn effector_body(
    state: &WorldState,
    name: &str,
    pose: &Isometry3<f64>,
    attached: Option<&str>,
) -> Option<Body> {
    let (d, l) = cup_size(state, name)?;
    let tip = match (attached == Some(name), &state.robot) {
        (true, Some(r)) => r.tool,
        _ => *pose,
    };
    Body::vacuum_cup(name, tip, d, l).ok()
}

/// A composite object occupies its container's body, or the box around its parts.
fn kit_bodies(state: &WorldState, bodies: &mut Vec<Body>) {
    for (name, parts) in &state.occupies {
        let shaped: Vec<Body> = parts
            .iter()
            .filter_map(|p| {
                let pose = state.poses.get(p)?;
                Body::from_shape(name.clone(), *pose, state.workstation.shape_of(p)?).ok()
            })
            .collect();
        match &shaped[..] {
            [] => {}
            [one] => bodies.push(one.clone()),
            many => bodies.extend(bounding_body(name, many)),
        }
    }
}

/// A world-aligned box around bodies.
fn bounding_body(name: &str, bodies: &[Body]) -> Option<Body> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for b in bodies {
        let e = b.extents();
        for i in 0..3 {
            lo[i] = lo[i].min(e[i][0]);
            hi[i] = hi[i].max(e[i][1]);
        }
    }
    let half_extents = (hi - lo) / 2.0;
    let bottom = Vector3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z);
    Body::new(
        name,
        Isometry3::translation(bottom.x, bottom.y, bottom.z),
        Solid::Cuboid { half_extents },
    )
    .ok()
}

/// The robot's flange: above the attached effector, else at the tool point.
fn flange_body(state: &WorldState, attached: Option<&str>) -> Option<Body> {
    let robot = state.robot.as_ref()?;
    let name = state
        .workstation
        .objects
        .values()
        .find(|o| o.class == ObjectClass::Robot)?
        .name
        .clone();
    let length = attached
        .and_then(|e| cup_size(state, e))
        .map_or(0.0, |s| s.1);
    // CRCL's tool z axis points out of the tool: the flange lies `length` back along it.
    let at = robot.tool * Translation3::new(0.0, 0.0, -length);
    let pose = Isometry3::translation(
        at.translation.vector.x,
        at.translation.vector.y,
        at.translation.vector.z,
    );
    let half_extents = Vector3::repeat(FLANGE / 2.0);
    Body::new(name, pose, Solid::Cuboid { half_extents }).ok()
}
