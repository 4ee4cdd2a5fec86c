//! End effectors, the tool changer, gripping and releasing.
//!
//! The tool point is the controlled point that CRCL moves. Effectors are modelled with zero
//! length: the tool point is at the tip of whatever effector is on the changer, and at the
//! flange when there is none. So:
//!
//! - CloseToolChanger picks up the effector whose pose is within [`TOOL_CHANGER_TOLERANCE`] of
//!   the tool point and sits in a holder; OpenToolChanger leaves the attached effector in the
//!   empty holder within that tolerance.
//! - Gripping takes the movable object whose top centre (top of its bounding box) is within
//!   [`GRASP_LATERAL_TOLERANCE`] sideways and [`GRASP_VERTICAL_TOLERANCE`] up or down of the tool
//!   point; the nearest top wins.
//! - Releasing puts a part into a kit slot of its SKU when the part's bottom centre is within
//!   [`SLOT_LATERAL_TOLERANCE`] sideways and [`SLOT_VERTICAL_TOLERANCE`] above the slot; it is
//!   then snapped to the slot pose. Anything else falls straight down onto the first support
//!   below it (the top of a closed shape, the floor of an open tray or box, else the floor).
//!
//! Settings follow CRCL's SetEndEffector rule for two-state effectors: a vacuum effector is
//! powered (grips) at any positive setting; a gripper's setting is its openness, so it grips
//! when the setting drops below 0.5 and releases when it rises above.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ontology::workstation::ObjectClass;

use crate::world::{KitSlot, Mount, World};

/// How close the tool point must be to an effector or a holder for the tool changer, metres.
pub const TOOL_CHANGER_TOLERANCE: f64 = 0.02;
/// How far sideways the tool point may be from an object's top centre to grip it, metres.
pub const GRASP_LATERAL_TOLERANCE: f64 = 0.015;
/// How far above or below an object's top the tool point may be to grip it, metres.
pub const GRASP_VERTICAL_TOLERANCE: f64 = 0.01;
/// How far sideways a released part may be from a slot to land in it, metres.
pub const SLOT_LATERAL_TOLERANCE: f64 = 0.02;
/// How far above a slot a released part's bottom may be to land in it, metres.
pub const SLOT_VERTICAL_TOLERANCE: f64 = 0.05;

/// Why an effector command failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EffectorError {
    /// CloseToolChanger while an effector is already attached.
    #[error("tool changer already holds {0}")]
    AlreadyAttached(String),
    /// CloseToolChanger with no effector in a holder at the tool point.
    #[error("no end effector in a holder within {tol} m of the tool point {at}")]
    NothingToAttach {
        /// The tool point.
        at: String,
        /// The tolerance.
        tol: f64,
    },
    /// OpenToolChanger with nothing attached.
    #[error("tool changer is empty: nothing to release")]
    NothingAttached,
    /// OpenToolChanger with no empty holder under the tool point.
    #[error("no empty end effector holder within {tol} m of the tool point {at}")]
    NoHolderHere {
        /// The tool point.
        at: String,
        /// The tolerance.
        tol: f64,
    },
    /// OpenToolChanger while the effector holds something.
    #[error("{effector} still holds {object}; release it before opening the tool changer")]
    StillHolding {
        /// The effector.
        effector: String,
        /// What it holds.
        object: String,
    },
    /// SetEndEffector with nothing on the tool changer.
    #[error("no end effector is attached")]
    NoEffector,
    /// The object in contact is not one the effector can handle.
    #[error("{effector} cannot handle {object} (SKU {sku}; it lists {allowed})")]
    WrongEffector {
        /// The effector.
        effector: String,
        /// The object.
        object: String,
        /// Its SKU.
        sku: String,
        /// The SKU's effectors.
        allowed: String,
    },
}

/// What a SetEndEffector did to the world.
#[derive(Debug, Clone, PartialEq)]
pub enum GripEvent {
    /// The effector now holds this object.
    Picked(String),
    /// The effector gripped but nothing was in contact.
    GrippedNothing,
    /// The held object landed.
    Released(Landing),
    /// The setting changed without gripping or releasing.
    Unchanged,
}

/// Where a released object came to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Landing {
    /// The object.
    pub object: String,
    /// What it rests on (the workstation name for the floor).
    pub on: String,
    /// The kit slot it fills: (tray, slot).
    pub slot: Option<(String, String)>,
}

/// The effector state the tool changer does not show: the last setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectorState {
    /// The last SetEndEffector setting (fraction).
    pub setting: f64,
}

impl Default for EffectorState {
    fn default() -> Self {
        // Vacuum off / gripper open.
        EffectorState { setting: 0.0 }
    }
}

fn tool_point(world: &World) -> Point3<f64> {
    Point3::from(world.tool.translation.vector)
}

fn fmt_point(p: &Point3<f64>) -> String {
    format!("({:.4}, {:.4}, {:.4})", p.x, p.y, p.z)
}

fn holder_of(world: &World, effector: &str) -> Option<String> {
    match &world.objects.get(effector)?.mount {
        Mount::Object(h)
            if world.objects.get(h).map(|o| &o.class) == Some(&ObjectClass::EndEffectorHolder) =>
        {
            Some(h.clone())
        }
        _ => None,
    }
}

fn distance_to(world: &World, name: &str, p: &Point3<f64>) -> f64 {
    world
        .pose(name)
        .map_or(f64::INFINITY, |q| (q.translation.vector - p.coords).norm())
}

/// CloseToolChanger: attach the effector waiting in a holder at the tool point.
pub fn close_tool_changer(world: &mut World) -> Result<String, EffectorError> {
    if let Some(e) = world.attached_effector() {
        return Err(EffectorError::AlreadyAttached(e.name.clone()));
    }
    let at = tool_point(world);
    let found = world
        .objects
        .values()
        .filter(|o| matches!(o.class, ObjectClass::EndEffector(_)))
        .filter(|o| holder_of(world, &o.name).is_some())
        .map(|o| (distance_to(world, &o.name, &at), o.name.clone()))
        .filter(|(d, _)| *d <= TOOL_CHANGER_TOLERANCE)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let (_, name) = found.ok_or(EffectorError::NothingToAttach {
        at: fmt_point(&at),
        tol: TOOL_CHANGER_TOLERANCE,
    })?;
    world.remount(&name, Mount::Tool);
    Ok(name)
}

/// OpenToolChanger: leave the attached effector in the empty holder under the arm.
pub fn open_tool_changer(world: &mut World) -> Result<(String, String), EffectorError> {
    let eff = world
        .attached_effector()
        .ok_or(EffectorError::NothingAttached)?
        .name
        .clone();
    if let Some(h) = world.held() {
        return Err(EffectorError::StillHolding {
            effector: eff,
            object: h.name.clone(),
        });
    }
    let at = tool_point(world);
    let occupied = |h: &str| {
        world
            .children(h)
            .any(|c| matches!(c.class, ObjectClass::EndEffector(_)))
    };
    let holder = world
        .objects
        .values()
        .filter(|o| o.class == ObjectClass::EndEffectorHolder && !occupied(&o.name))
        .map(|o| (distance_to(world, &o.name, &at), o.name.clone()))
        .filter(|(d, _)| *d <= TOOL_CHANGER_TOLERANCE)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n)
        .ok_or(EffectorError::NoHolderHere {
            at: fmt_point(&at),
            tol: TOOL_CHANGER_TOLERANCE,
        })?;
    // The effector sits in the holder at the holder's origin, keeping its orientation.
    let hp = world.pose(&holder).unwrap_or(Isometry3::identity());
    let ep = world.pose(&eff).unwrap_or(hp);
    world.place(
        &eff,
        Mount::Object(holder.clone()),
        Isometry3::from_parts(hp.translation, ep.rotation),
    );
    Ok((eff, holder))
}

fn is_vacuum(class: &ObjectClass) -> bool {
    matches!(class, ObjectClass::EndEffector(kind) if kind.starts_with("Vacuum"))
}

/// Whether a setting grips, for an effector class.
pub fn grips(class: &ObjectClass, setting: f64) -> bool {
    if is_vacuum(class) {
        setting > 0.0
    } else {
        setting < 0.5
    }
}

/// SetEndEffector: grip or release according to the effector kind and the setting change.
pub fn set_end_effector(
    world: &mut World,
    state: &mut EffectorState,
    setting: f64,
) -> Result<GripEvent, EffectorError> {
    let eff = world.attached_effector().ok_or(EffectorError::NoEffector)?;
    let (eff_name, class) = (eff.name.clone(), eff.class.clone());
    let was = grips(&class, state.setting);
    let now = grips(&class, setting);
    state.setting = setting;
    match (was, now) {
        (false, true) => pick(world, &eff_name),
        (true, false) => Ok(match release(world) {
            Some(l) => GripEvent::Released(l),
            None => GripEvent::Unchanged,
        }),
        _ => Ok(GripEvent::Unchanged),
    }
}

/// The movable object whose top meets the tool point, if any.
pub fn in_contact_at_tool(world: &World) -> Option<String> {
    let at = tool_point(world);
    let held: Option<String> = world.held().map(|h| h.name.clone());
    world
        .objects
        .values()
        .filter(|o| o.is_movable() && Some(&o.name) != held.as_ref())
        .filter_map(|o| {
            let top = o.body.as_ref()?.top_centre(&world.pose(&o.name)?);
            let side = ((top.x - at.x).powi(2) + (top.y - at.y).powi(2)).sqrt();
            let up = (top.z - at.z).abs();
            (side <= GRASP_LATERAL_TOLERANCE && up <= GRASP_VERTICAL_TOLERANCE)
                .then(|| (up + side, o.name.clone()))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n)
}

fn pick(world: &mut World, effector: &str) -> Result<GripEvent, EffectorError> {
    let Some(name) = in_contact_at_tool(world) else {
        return Ok(GripEvent::GrippedNothing);
    };
    if let Some(sku) = world.objects.get(&name).and_then(|o| o.sku.clone()) {
        let allowed = world.effectors_for(&sku);
        if !allowed.is_empty() && !allowed.iter().any(|e| e == effector) {
            return Err(EffectorError::WrongEffector {
                effector: effector.to_string(),
                object: name,
                sku,
                allowed: allowed.join(", "),
            });
        }
    }
    world.slot_fill.retain(|_, p| p != &name);
    world.remount(&name, Mount::Object(effector.to_string()));
    Ok(GripEvent::Picked(name))
}

/// Let go of the held object: it lands in a slot or on the support below. `None` if nothing is held.
pub fn release(world: &mut World) -> Option<Landing> {
    let name = world.held()?.name.clone();
    if let Some(slot) = slot_for(world, &name) {
        return Some(land_in_slot(world, &name, &slot));
    }
    Some(fall(world, &name))
}

fn slot_for(world: &World, part: &str) -> Option<KitSlot> {
    let o = world.objects.get(part)?;
    if o.class != ObjectClass::Part {
        return None;
    }
    let bottom = o.body.as_ref()?.bottom_centre(&world.pose(part)?);
    world
        .slots()
        .into_iter()
        .filter(|s| Some(&s.part.sku) == o.sku.as_ref())
        .filter(|s| {
            !world
                .slot_fill
                .contains_key(&(s.tray.clone(), s.part.name.clone()))
        })
        .filter_map(|s| {
            let at = world.slot_pose(&s)?.translation.vector;
            let side = ((bottom.x - at.x).powi(2) + (bottom.y - at.y).powi(2)).sqrt();
            let above = bottom.z - at.z;
            let fits = side <= SLOT_LATERAL_TOLERANCE
                && (-GRASP_VERTICAL_TOLERANCE..=SLOT_VERTICAL_TOLERANCE).contains(&above);
            fits.then_some((side, s))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, s)| s)
}

fn land_in_slot(world: &mut World, part: &str, slot: &KitSlot) -> Landing {
    let slot_pose = world.slot_pose(slot).unwrap_or(Isometry3::identity());
    let pose = if is_flipped(world, part) {
        slot_pose * flip(part_height(world, part))
    } else {
        slot_pose
    };
    world.place(part, Mount::Object(slot.tray.clone()), pose);
    let key = (slot.tray.clone(), slot.part.name.clone());
    world.slot_fill.insert(key.clone(), part.to_string());
    Landing {
        object: part.to_string(),
        on: slot.tray.clone(),
        slot: Some(key),
    }
}

fn fall(world: &mut World, name: &str) -> Landing {
    let pose = world.pose(name).unwrap_or(Isometry3::identity());
    let falling = world.subtree(name);
    let bottom = world
        .objects
        .get(name)
        .and_then(|o| o.body.as_ref())
        .map_or(Point3::from(pose.translation.vector), |b| {
            b.bottom_centre(&pose)
        });
    // Start the ray a hair above the bottom so that a support it already touches is found.
    let from = bottom + Vector3::new(0.0, 0.0, 1e-4);
    let support = world
        .objects
        .values()
        .filter(|o| !falling.contains(&o.name) && o.mount != Mount::Tool)
        .filter_map(|o| {
            let d =
                o.body
                    .as_ref()?
                    .drop_onto(&world.pose(&o.name)?, &from, from.z.max(0.0) + 1.0)?;
            Some((d, o.name.clone()))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let (drop, on) = match support {
        Some((d, n)) if from.z - d >= 0.0 => (d - 1e-4, Some(n)),
        _ => (bottom.z, None),
    };
    let landed = Translation3::new(0.0, 0.0, -drop) * pose;
    let mount = on.clone().map_or(Mount::Root, Mount::Object);
    world.place(name, mount, landed);
    Landing {
        object: name.to_string(),
        on: on.unwrap_or_else(|| world.name.clone()),
        slot: None,
    }
}

/// A half turn about x that keeps an object of height `h` resting on the same plane.
pub fn flip(h: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, h),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn part_height(world: &World, part: &str) -> f64 {
    world
        .objects
        .get(part)
        .and_then(|o| o.body.as_ref())
        .map_or(0.0, |b| {
            let a = b.aabb(&Isometry3::identity());
            f64::from(a.maxs.z - a.mins.z)
        })
}

/// Whether a part is upside down: its z axis points below the horizon.
pub fn is_flipped(world: &World, part: &str) -> bool {
    world
        .pose(part)
        .is_some_and(|p| (p.rotation * Vector3::z()).z < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::little_world;

    fn tool_at(world: &mut World, p: Point3<f64>) {
        world.tool = Isometry3::from_parts(Translation3::from(p.coords), world.tool.rotation);
    }

    fn top_of(world: &World, name: &str) -> Point3<f64> {
        let o = &world.objects[name];
        o.body
            .as_ref()
            .expect("body")
            .top_centre(&world.pose(name).expect("pose"))
    }

    fn swap_to_part_gripper(w: &mut World) {
        tool_at(w, Point3::new(2.75, 1.0, 0.5));
        assert!(matches!(
            close_tool_changer(w),
            Err(EffectorError::AlreadyAttached(_))
        ));
        tool_at(w, Point3::new(3.0 - 0.25, 1.0, 0.5));
        open_tool_changer(w).expect("tray gripper goes into the empty holder");
        tool_at(w, Point3::new(3.25, 1.0, 0.5));
        assert_eq!(close_tool_changer(w).as_deref(), Ok("part_gripper"));
    }

    #[test]
    fn tool_changer_swaps_effectors_at_holders() {
        let mut w = little_world();
        tool_at(&mut w, Point3::new(0.0, 0.0, 1.0));
        assert!(matches!(
            open_tool_changer(&mut w),
            Err(EffectorError::NoHolderHere { .. })
        ));
        swap_to_part_gripper(&mut w);
        assert_eq!(
            w.objects["tray_gripper"].mount,
            Mount::Object("tray_gripper_holder".into())
        );
        tool_at(&mut w, Point3::new(0.0, 0.0, 1.0));
        assert!(matches!(
            close_tool_changer(&mut w),
            Err(EffectorError::AlreadyAttached(_))
        ));
    }

    #[test]
    fn a_part_picked_and_released_over_a_slot_fills_it() {
        let mut w = little_world();
        swap_to_part_gripper(&mut w);
        let mut st = EffectorState::default();
        let top = top_of(&w, "part_a_2");
        tool_at(&mut w, top + Vector3::new(0.005, 0.0, 0.003));
        assert_eq!(
            set_end_effector(&mut w, &mut st, 1.0),
            Ok(GripEvent::Picked("part_a_2".into()))
        );
        let slot = w
            .slots()
            .into_iter()
            .find(|s| s.part.name == "slot_a_1")
            .expect("slot");
        let at = w.slot_pose(&slot).expect("pose").translation.vector;
        tool_at(
            &mut w,
            Point3::from(at) + Vector3::new(0.003, -0.004, 0.15 + 0.01),
        );
        let ev = set_end_effector(&mut w, &mut st, 0.0).expect("release");
        let GripEvent::Released(l) = ev else {
            panic!("expected a release, got {ev:?}")
        };
        assert_eq!(l.slot, Some(("kit_tray_1".into(), "slot_a_1".into())));
        let p = w.pose("part_a_2").expect("pose").translation.vector;
        assert!((p - at).norm() < 1e-9, "snapped to the slot");
    }

    #[test]
    fn a_part_released_elsewhere_falls_onto_the_table() {
        let mut w = little_world();
        swap_to_part_gripper(&mut w);
        let mut st = EffectorState::default();
        let top = top_of(&w, "part_b_1");
        tool_at(&mut w, top);
        set_end_effector(&mut w, &mut st, 1.0).expect("pick");
        tool_at(&mut w, Point3::new(0.5, 1.2, 1.2));
        let ev = set_end_effector(&mut w, &mut st, 0.0).expect("release");
        let GripEvent::Released(l) = ev else {
            panic!("{ev:?}")
        };
        assert_eq!(l.on, "work_table_1");
        let z = w.pose("part_b_1").expect("pose").translation.z;
        assert!((z - 0.5).abs() < 1e-4, "rests on the table top, z = {z}");
    }

    #[test]
    fn gripping_air_holds_nothing_and_wrong_effectors_refuse() {
        let mut w = little_world();
        let mut st = EffectorState::default();
        tool_at(&mut w, Point3::new(0.0, 0.0, 1.5));
        assert_eq!(
            set_end_effector(&mut w, &mut st, 1.0),
            Ok(GripEvent::GrippedNothing)
        );
        set_end_effector(&mut w, &mut st, 0.0).expect("release nothing");
        let top = top_of(&w, "part_a_1");
        tool_at(&mut w, top);
        assert!(matches!(
            set_end_effector(&mut w, &mut st, 1.0),
            Err(EffectorError::WrongEffector { .. })
        ));
    }
}
