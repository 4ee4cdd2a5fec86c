//! A cell's top-down (x-y) drawing from its workstation document: every drawable object as an
//! axis-aligned box in the workstation frame, and each kit design's slots relative to its
//! kit tray. Pure: the document's XML in, boxes out.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use ontology::workstation::{self, ObjectClass, Workstation};
use wire::msg;

/// Side of the marker drawn for an object without known geometry, metres.
const MARKER: f64 = 0.03;

/// One object seen from above.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Footprint {
    /// The object's name.
    pub name: String,
    /// `work-table`, `parts-tray`, `kit-tray`, `part`, `robot`, `changing-station`,
    /// `effector-holder`, `effector`, `box`.
    pub class: &'static str,
    /// Its SKU, for parts and trays.
    pub sku: Option<String>,
    /// Centre, metres.
    pub x: f64,
    /// Centre, metres.
    pub y: f64,
    /// Half extents along x and y, metres.
    pub hx: f64,
    /// Half extents along y, metres.
    pub hy: f64,
}

/// A slot of a kit design, relative to its kit tray.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SlotPlace {
    /// The design's PartRefAndPose name.
    pub slot: String,
    /// The SKU it wants.
    pub sku: String,
    /// Offset from the kit tray's origin, metres.
    pub dx: f64,
    /// Offset from the kit tray's origin, metres.
    pub dy: f64,
}

/// A workstation as drawn.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Layout {
    /// The document's name and version.
    pub document: String,
    /// Its version.
    pub version: u64,
    /// Drawable objects, big ones first (so that parts are drawn on top).
    pub objects: Vec<Footprint>,
    /// Kit design -> its slots.
    pub designs: BTreeMap<String, Vec<SlotPlace>>,
    /// The SKUs the workstation knows.
    pub skus: Vec<String>,
    /// Bounding box of every object: min x, min y, max x, max y.
    pub bounds: [f64; 4],
}

impl Layout {
    /// Whether the workstation has an object or SKU of this name.
    pub fn knows(&self, name: &str) -> bool {
        self.objects.iter().any(|o| o.name == name) || self.skus.iter().any(|s| s == name)
    }

    /// An object by name.
    pub fn object(&self, name: &str) -> Option<&Footprint> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// The first object of a class.
    pub fn first_of(&self, class: &str) -> Option<&Footprint> {
        self.objects.iter().find(|o| o.class == class)
    }
}

/// The drawing of a workstation document; `None` (logged) when its XML does not load.
pub fn from_document(doc: &msg::OntologyDocument) -> Option<Layout> {
    match workstation::load_str(&doc.name, &doc.xml) {
        Ok(ws) => Some(from_workstation(&ws, &doc.name, doc.version)),
        Err(e) => {
            tracing::warn!(
                "workstation {} v{} does not load: {e}",
                doc.name,
                doc.version
            );
            None
        }
    }
}

/// The drawing of a loaded workstation.
pub fn from_workstation(ws: &Workstation, document: &str, version: u64) -> Layout {
    let mut objects: Vec<Footprint> = ws
        .objects
        .values()
        .filter_map(|o| {
            let class = drawn_class(&o.class)?;
            let (hx, hy) = footprint_half(ws, &o.name, &o.world_pose);
            let t = o.world_pose.translation.vector;
            Some(Footprint {
                name: o.name.clone(),
                class,
                sku: o.sku.clone(),
                x: t.x,
                y: t.y,
                hx,
                hy,
            })
        })
        .collect();
    objects.sort_by(|a, b| {
        (b.hx * b.hy)
            .total_cmp(&(a.hx * a.hy))
            .then_with(|| a.name.cmp(&b.name))
    });
    let designs = ws
        .kit_designs
        .values()
        .map(|d| {
            let slots = d
                .parts
                .iter()
                .map(|p| SlotPlace {
                    slot: p.name.clone(),
                    sku: p.sku.clone(),
                    dx: p.pose.translation.vector.x,
                    dy: p.pose.translation.vector.y,
                })
                .collect();
            (d.name.clone(), slots)
        })
        .collect();
    let bounds = bounds_of(&objects);
    Layout {
        document: document.to_string(),
        version,
        objects,
        designs,
        skus: ws.skus.keys().cloned().collect(),
        bounds,
    }
}

fn drawn_class(class: &ObjectClass) -> Option<&'static str> {
    Some(match class {
        ObjectClass::WorkTable => "work-table",
        ObjectClass::PartsTray | ObjectClass::PartsBin => "parts-tray",
        ObjectClass::KitTray => "kit-tray",
        ObjectClass::Part => "part",
        ObjectClass::Robot => "robot",
        ObjectClass::EndEffectorChangingStation => "changing-station",
        ObjectClass::EndEffectorHolder => "effector-holder",
        ObjectClass::EndEffector(_) => "effector",
        ObjectClass::LargeBoxWithKits
        | ObjectClass::LargeBoxWithEmptyKitTrays
        | ObjectClass::LargeContainer => "box",
        _ => return None,
    })
}

/// Half extents in x and y of an object's box once rotated into the workstation frame.
fn footprint_half(ws: &Workstation, name: &str, pose: &nalgebra::Isometry3<f64>) -> (f64, f64) {
    let Some(half) = ws.shape_of(name).and_then(|s| s.half_extents()) else {
        return (MARKER / 2.0, MARKER / 2.0);
    };
    let r = pose.rotation.to_rotation_matrix();
    let m = r.matrix().abs();
    let world: Vector3<f64> = m * half;
    (world.x.max(0.005), world.y.max(0.005))
}

fn bounds_of(objects: &[Footprint]) -> [f64; 4] {
    let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for o in objects {
        b[0] = b[0].min(o.x - o.hx);
        b[1] = b[1].min(o.y - o.hy);
        b[2] = b[2].max(o.x + o.hx);
        b[3] = b[3].max(o.y + o.hy);
    }
    if objects.is_empty() {
        return [0.0, 0.0, 1.0, 1.0];
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nists_init1_draws_its_table_trays_parts_and_kit_slots() {
        let path =
            test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml");
        let ws = workstation::load_file(&path).expect("NIST's Init1 loads");
        let layout = from_workstation(&ws, "kittingInstancesInit1", 1);
        let count = |class: &str| layout.objects.iter().filter(|o| o.class == class).count();
        assert_eq!(count("work-table"), 1, "{:?}", layout.objects);
        assert!(count("parts-tray") >= 1, "{:?}", layout.objects);
        assert!(count("part") >= 4, "{:?}", layout.objects);
        assert_eq!(count("kit-tray"), 1);
        assert_eq!(layout.designs["kit_design_a2b1c1"].len(), 4);
        assert!(layout.bounds[2] > layout.bounds[0]);
        assert!(
            layout.knows("stock_keeping_unit_part_a"),
            "{:?}",
            layout.skus
        );
    }
}
