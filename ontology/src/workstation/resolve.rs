//! Checking references and resolving every PrimaryLocation chain to a pose in the workstation frame.

use nalgebra::Isometry3;
use std::collections::BTreeMap;

use super::error::WorkstationError;
use super::model::{SolidObject, Workstation};

/// Every SKU, design and end-effector name an object or SKU uses must name one.
pub fn check_references(ws: &Workstation) -> Result<(), WorkstationError> {
    for obj in ws.objects.values() {
        if let Some(sku) = &obj.sku {
            require(
                ws.skus.contains_key(sku),
                obj,
                "SkuName",
                sku,
                "StockKeepingUnit",
            )?;
        }
        for field in ["DesignName", "KitDesignName"] {
            if let Some(d) = obj.properties.get(field) {
                require(ws.kit_designs.contains_key(d), obj, field, d, "KitDesign")?;
            }
        }
    }
    for sku in ws.skus.values() {
        for e in &sku.end_effectors {
            if !ws.objects.contains_key(e) {
                return Err(WorkstationError::Dangling {
                    loc: sku.loc.clone(),
                    object: sku.name.clone(),
                    field: "EndEffectorName".into(),
                    target: e.clone(),
                    expected: "end effector",
                });
            }
        }
    }
    Ok(())
}

fn require(
    ok: bool,
    obj: &SolidObject,
    field: &str,
    target: &str,
    expected: &'static str,
) -> Result<(), WorkstationError> {
    if ok {
        return Ok(());
    }
    Err(WorkstationError::Dangling {
        loc: obj.loc.clone(),
        object: obj.name.clone(),
        field: field.to_string(),
        target: target.to_string(),
        expected,
    })
}

/// Set every object's `world_pose`: the composition of the primary-location poses up to the
/// workstation (whose own location may name itself).
pub fn world_poses(ws: &mut Workstation) -> Result<(), WorkstationError> {
    let mut done: BTreeMap<String, Isometry3<f64>> = BTreeMap::new();
    done.insert(ws.name.clone(), Isometry3::identity());
    let names: Vec<String> = ws.objects.keys().cloned().collect();
    for name in &names {
        let pose = resolve_one(ws, name, &mut done)?;
        if let Some(o) = ws.objects.get_mut(name) {
            o.world_pose = pose;
        }
    }
    Ok(())
}

/// Walk up from `name` to an already-resolved object, then compose back down.
fn resolve_one(
    ws: &Workstation,
    name: &str,
    done: &mut BTreeMap<String, Isometry3<f64>>,
) -> Result<Isometry3<f64>, WorkstationError> {
    let start = &ws.objects[name];
    let mut chain: Vec<&SolidObject> = Vec::new();
    let mut at = start;
    let base = loop {
        if let Some(p) = done.get(&at.name) {
            break *p;
        }
        if chain.iter().any(|c| c.name == at.name) {
            chain.push(at);
            return Err(WorkstationError::Cycle {
                loc: start.loc.clone(),
                object: start.name.clone(),
                chain: chain_text(&chain),
            });
        }
        chain.push(at);
        let Some(primary) = &at.primary else {
            return Err(WorkstationError::Unrooted {
                loc: start.loc.clone(),
                object: start.name.clone(),
                chain: chain_text(&chain),
                end: at.name.clone(),
            });
        };
        at = ws
            .objects
            .get(&primary.ref_object)
            .ok_or_else(|| WorkstationError::Dangling {
                loc: primary.loc.clone(),
                object: at.name.clone(),
                field: "RefObjectName".into(),
                target: primary.ref_object.clone(),
                expected: "object",
            })?;
    };
    let mut pose = base;
    for obj in chain.iter().rev() {
        let local = obj
            .primary
            .as_ref()
            .map_or(Isometry3::identity(), |p| p.pose);
        pose *= local;
        done.insert(obj.name.clone(), pose);
    }
    Ok(pose)
}

fn chain_text(chain: &[&SolidObject]) -> String {
    chain
        .iter()
        .map(|o| o.name.as_str())
        .collect::<Vec<_>>()
        .join(" -> ")
}
