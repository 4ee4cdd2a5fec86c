//! Kit designs and cells shared by the orchestrator's tests.

#![allow(dead_code)]

use orchestrator::design::PlanStep;
use orchestrator::{CellId, CellReport, EndEffector, Kit, KitDesign, Order, OrderId, Priority};
use std::collections::{BTreeMap, BTreeSet};

pub const TRAY: &str = "sku_kit_m2l1_vessel";
pub const LARGE: &str = "sku_part_large_gear";
pub const MEDIUM: &str = "sku_part_medium_gear";
pub const RING: &str = "sku_part_ring_gear";

fn skills(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// NIST's m2l1 kit: a tray, two medium gears, one large gear.
pub fn m2l1() -> KitDesign {
    KitDesign {
        name: "kit-m2l1".into(),
        tray_sku: TRAY.into(),
        parts: vec![MEDIUM.into(), MEDIUM.into(), LARGE.into()],
        skills: skills(&["take-part", "put-part"]),
        plan: ["take-kit-tray", "put-kit-tray", "take-part", "put-part"]
            .map(PlanStep::of)
            .to_vec(),
    }
}

/// A kit that needs a ring gear.
pub fn ringed() -> KitDesign {
    KitDesign {
        name: "kit-ring".into(),
        tray_sku: TRAY.into(),
        parts: vec![RING.into(), LARGE.into()],
        skills: skills(&["take-part", "put-part"]),
        plan: ["take-kit-tray", "put-kit-tray", "take-part", "put-part"]
            .map(PlanStep::of)
            .to_vec(),
    }
}

/// An m2l1 kit whose plan inspects each part.
pub fn inspected() -> KitDesign {
    KitDesign {
        name: "kit-inspected".into(),
        skills: skills(&["take-part", "put-part", "inspect-part"]),
        ..m2l1()
    }
}

/// A cell holding `per_sku` of every test SKU, with a universal gripper and the base skills.
pub fn cell(name: &str, per_sku: u32) -> CellReport {
    let all: BTreeSet<String> = [TRAY, LARGE, MEDIUM, RING]
        .iter()
        .map(|s| s.to_string())
        .collect();
    CellReport {
        cell: CellId(name.into()),
        stock: all
            .iter()
            .map(|s| (s.clone(), per_sku))
            .collect::<BTreeMap<_, _>>(),
        effectors: vec![EndEffector {
            name: "universal_gripper".into(),
            skus: all,
        }],
        skills: skills(&["take-part", "put-part"]),
        speed: 1.0,
        tool_change_secs: 5.0,
        fault: None,
    }
}

/// The kits of a one-kit order with id `id`.
pub fn order(id: i64, design: &str, priority: Priority) -> Vec<Kit> {
    order_of(id, design, 1, priority)
}

/// The kits of an order with id `id`.
pub fn order_of(id: i64, design: &str, quantity: u32, priority: Priority) -> Vec<Kit> {
    Kit::of_order(&Order {
        id: OrderId(id),
        request_id: format!("req-{id}"),
        design: design.into(),
        quantity,
        priority,
        due_ms: None,
        submitted_ms: 0,
    })
}
