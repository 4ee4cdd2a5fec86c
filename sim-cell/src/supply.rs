//! The cell's material flow: the stock room behind it and the count of what it can still use.
//!
//! A kitting cell does not build from one file's parts forever: finished kits leave on a
//! conveyor and the parts trays and the empty-tray supply are refilled. [`SimCell::ship_and_restock`]
//! does that, drawing from a finite supply per SKU, so that a fleet's cells run out of stock
//! the way real ones do. On the network it is the queryable `cells/<cell>/supply`
//! ([`crate::net::supply`]).
//!
//! [`SimCell::ship_and_restock`]: crate::SimCell::ship_and_restock

use std::collections::BTreeMap;

use ontology::workstation::ObjectClass;

use crate::world::{Mount, World};

/// What a supply that never runs out adds to each SKU's count: more than any fleet asks of
/// one cell, and still a plain number for eligibility checks.
pub const UNLIMITED: u32 = 10_000;

/// What a cell can still use.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stock {
    /// SKU -> unused parts and bare kit trays in the cell plus the supply behind it.
    pub by_sku: BTreeMap<String, u32>,
    /// Finished kits shipped out so far.
    pub kits_shipped: u64,
}

/// Whether an object is one the next kit can use: a part not in a kit tray, or a bare tray.
fn usable(world: &World, name: &str, class: &ObjectClass) -> bool {
    match class {
        ObjectClass::Part => world.slot_of(name).is_none() && !in_kit_tray(world, name),
        ObjectClass::KitTray => !world.subtree(name).iter().any(|n| {
            n != name
                && world
                    .objects
                    .get(n)
                    .is_some_and(|o| o.class == ObjectClass::Part)
        }),
        _ => false,
    }
}

/// Whether an object stands, directly or through others, on a kit tray.
fn in_kit_tray(world: &World, name: &str) -> bool {
    let mut at = name;
    // The mount chain is a tree rooted at the workstation; the bound only guards a cycle.
    for _ in 0..world.objects.len() {
        let Some(Mount::Object(parent)) = world.objects.get(at).map(|o| &o.mount) else {
            return false;
        };
        if world
            .objects
            .get(parent)
            .is_some_and(|o| o.class == ObjectClass::KitTray)
        {
            return true;
        }
        at = parent;
    }
    false
}

/// Count what the cell can use, adding the supply (or [`UNLIMITED`]).
pub fn count(world: &World, supply: Option<&BTreeMap<String, u32>>, kits_shipped: u64) -> Stock {
    let mut by_sku = BTreeMap::new();
    for o in world.objects.values() {
        if let Some(sku) = &o.sku
            && usable(world, &o.name, &o.class)
        {
            *by_sku.entry(sku.clone()).or_insert(0u32) += 1;
        }
    }
    for (sku, n) in by_sku.iter_mut() {
        *n += supply.map_or(UNLIMITED, |s| s.get(sku).copied().unwrap_or(0));
    }
    if let Some(s) = supply {
        for (sku, n) in s {
            by_sku.entry(sku.clone()).or_insert(*n);
        }
    }
    Stock {
        by_sku,
        kits_shipped,
    }
}

/// Restock a freshly laid-out world from `supply`: of each SKU the layout has, keep as many
/// as the supply still holds (taking them out of it) and remove the rest.
pub fn draw(world: &mut World, supply: &mut BTreeMap<String, u32>) {
    let mut of_sku: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for o in world.objects.values() {
        if let Some(sku) = &o.sku
            && matches!(o.class, ObjectClass::Part | ObjectClass::KitTray)
        {
            of_sku.entry(sku.clone()).or_default().push(o.name.clone());
        }
    }
    for (sku, mut names) in of_sku {
        let left = supply.entry(sku).or_insert(0);
        let keep = (*left as usize).min(names.len());
        *left -= keep as u32;
        // The last by name go first, so the parts the file lists first stay where they were.
        names.sort();
        for name in names.split_off(keep) {
            world.remove(&name);
        }
    }
}
