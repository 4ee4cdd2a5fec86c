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

/// A kit occupies the body of its kit tray.
fn kit_bodies(state: &WorldState, bodies: &mut Vec<Body>) {
    for (kit, tray) in &state.occupies {
        let (Some(pose), Some(shape)) = (state.poses.get(tray), state.workstation.shape_of(tray))
        else {
            continue;
        };
        if let Ok(b) = Body::from_shape(kit.clone(), *pose, shape) {
            bodies.push(b);
        }
    }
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
