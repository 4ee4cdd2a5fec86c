//! What only the 2017 APRS format has: slots of a vessel, placed by the vessel's design.

use super::error::WorkstationError;
use super::load::PendingSlot;
use super::model::{LocationKind, PhysicalLocation, Workstation};

/// The `xsi_type` recorded on a slot's synthesized location: the file gives a slot no
/// PrimaryLocation, only the PartRefAndPose of its vessel's design that it stands for.
pub const SLOT_LOCATION_TYPE: &str = "PartRefAndPose";

/// Give every slot the primary location its design implies: the PartRefAndPose's pose,
/// relative to the vessel that holds the slot.
pub fn place_slots(ws: &mut Workstation, slots: Vec<PendingSlot>) -> Result<(), WorkstationError> {
    for slot in slots {
        let location = slot_location(ws, &slot)?;
        if let Some(obj) = ws.objects.get_mut(&slot.name) {
            obj.primary = Some(location);
        }
    }
    Ok(())
}

fn slot_location(
    ws: &Workstation,
    slot: &PendingSlot,
) -> Result<PhysicalLocation, WorkstationError> {
    let dangling = |field: &str, target: &str, expected| WorkstationError::Dangling {
        loc: slot.loc.clone(),
        object: slot.name.clone(),
        field: field.to_string(),
        target: target.to_string(),
        expected,
    };
    let vessel = ws
        .objects
        .get(&slot.vessel)
        .ok_or_else(|| dangling("vessel", &slot.vessel, "object"))?;
    let design_name = vessel
        .properties
        .get("DesignName")
        .ok_or_else(|| dangling("DesignName of its vessel", "", "kit design"))?;
    let design = ws
        .kit_designs
        .get(design_name)
        .ok_or_else(|| dangling("DesignName of its vessel", design_name, "kit design"))?;
    let part = design
        .parts
        .iter()
        .find(|p| p.name == slot.part_ref)
        .ok_or_else(|| {
            dangling(
                "PartRefAndPoseName",
                &slot.part_ref,
                "PartRefAndPose of the vessel's design",
            )
        })?;
    Ok(PhysicalLocation {
        name: part.name.clone(),
        xsi_type: SLOT_LOCATION_TYPE.to_string(),
        kind: LocationKind::Pose,
        ref_object: slot.vessel.clone(),
        pose: part.pose,
        loc: slot.loc.clone(),
    })
}
