//! A plain, serialisable picture of the world for tests and monitoring.

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use crate::arm::PoseSpec;
use crate::world::{Mount, World};

/// Where everything is, what is held, and what is in each kit slot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSnapshot {
    /// Sim time, seconds.
    pub sim_time: f64,
    /// The controlled point, workstation frame.
    pub tool: PoseSpec,
    /// The effector on the tool changer.
    pub effector: Option<String>,
    /// The object the effector holds.
    pub held: Option<String>,
    /// Every object by name.
    pub objects: BTreeMap<String, ObjectSnapshot>,
    /// Every kit slot, in tray then design order.
    pub slots: Vec<SlotSnapshot>,
    /// Whether the arm has failed (fault injection).
    pub arm_failed: bool,
}

/// One object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSnapshot {
    /// Ontology class name.
    pub class: String,
    /// SKU, if any.
    pub sku: Option<String>,
    /// What it rests on or is held by: an object name, the workstation name, or `tool`.
    pub on: String,
    /// World pose.
    pub pose: PoseSpec,
    /// Quality sensor verdict.
    pub faulty: bool,
}

/// One kit slot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SlotSnapshot {
    /// The kit tray.
    pub tray: String,
    /// The design's PartRefAndPose name.
    pub slot: String,
    /// The SKU the slot wants.
    pub sku: String,
    /// The part in it.
    pub part: Option<String>,
}

impl WorldSnapshot {
    /// Capture a world.
    pub fn capture(world: &World, sim_time: f64, arm_failed: bool) -> WorldSnapshot {
        let objects = world
            .objects
            .values()
            .map(|o| {
                let on = match &o.mount {
                    Mount::Root => world.name.clone(),
                    Mount::Tool => "tool".to_string(),
                    Mount::Object(p) => p.clone(),
                };
                let pose = world.pose(&o.name).unwrap_or(Isometry3::identity());
                let snap = ObjectSnapshot {
                    class: o.class.type_name().to_string(),
                    sku: o.sku.clone(),
                    on,
                    pose: PoseSpec::from_isometry(&pose),
                    faulty: o.faulty,
                };
                (o.name.clone(), snap)
            })
            .collect();
        let slots = world
            .slots()
            .into_iter()
            .map(|s| SlotSnapshot {
                part: world
                    .slot_fill
                    .get(&(s.tray.clone(), s.part.name.clone()))
                    .cloned(),
                tray: s.tray,
                slot: s.part.name,
                sku: s.part.sku,
            })
            .collect();
        WorldSnapshot {
            sim_time,
            tool: PoseSpec::from_isometry(&world.tool),
            effector: world.attached_effector().map(|e| e.name.clone()),
            held: world.held().map(|h| h.name.clone()),
            objects,
            slots,
            arm_failed,
        }
    }

    /// The part in a slot of a tray, if any.
    pub fn slot(&self, tray: &str, slot: &str) -> Option<&str> {
        self.slots
            .iter()
            .find(|s| s.tray == tray && s.slot == slot)
            .and_then(|s| s.part.as_deref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::little_world;

    #[test]
    fn a_snapshot_round_trips_through_json() {
        let snap = WorldSnapshot::capture(&little_world(), 1.5, false);
        assert_eq!(snap.effector.as_deref(), Some("tray_gripper"));
        assert_eq!(snap.objects["part_a_1"].on, "part_a_tray");
        assert_eq!(snap.slot("kit_tray_1", "slot_a_1"), None);
        let text = serde_json::to_string(&snap).expect("serialises");
        let back: WorldSnapshot = serde_json::from_str(&text).expect("parses");
        assert_eq!(back, snap);
    }
}
