//! The initial values of a domain's functions in a [`World`], by the rule each NIST name follows.

use super::ast::{Atom, Domain, Signature};
use super::facts::is_a;
use super::world::{PlanObject, World};

/// 0-ary functions whose initial value NIST set to something other than 0. `part-found-flag`
/// starts at 1: `look-for-part` needs it above 0 and decreases it, `place-part` increases it.
pub const NIST_INITIAL_VALUES: &[(&str, f64)] = &[("part-found-flag", 1.0)];

/// Every initial fluent value: counts and capacities from the world; a function the world says
/// nothing about is 0 for every tuple of objects of its parameter types.
pub fn fluents(domain: &Domain, world: &World) -> Vec<(Atom, f64)> {
    let mut out = Vec::new();
    for sig in &domain.functions {
        for (args, value) in values(domain, world, sig) {
            out.push((
                Atom {
                    name: sig.name.clone(),
                    args,
                },
                value,
            ));
        }
    }
    out
}

fn values(domain: &Domain, world: &World, sig: &Signature) -> Vec<(Vec<String>, f64)> {
    let n = sig.name.as_str();
    let types: Vec<&str> = sig.params.iter().map(|p| p.ty.as_str()).collect();
    let objects = |ty: &str| -> Vec<&PlanObject> {
        world
            .objects
            .values()
            .filter(|o| is_a(domain, &o.class, ty))
            .collect()
    };
    match types.as_slice() {
        [] => {
            let v = NIST_INITIAL_VALUES
                .iter()
                .find(|(f, _)| *f == n)
                .map_or(0.0, |(_, v)| *v);
            vec![(vec![], v)]
        }
        [sku, kit] if *sku == "StockKeepingUnit" => objects(kit)
            .into_iter()
            .flat_map(|k| per_sku(world, k, n))
            .collect(),
        [ty] => objects(ty)
            .into_iter()
            .map(|o| (vec![o.name.clone()], single(domain, world, o, n)))
            .collect(),
        _ => zero_everywhere(world, domain, &types),
    }
}

/// `capacity-of-X` is the object's `Capacity`; `final-quantity-of-...` its design's size;
/// `[current-]quantity-of-<things>-in-...` how many things are in it.
fn single(domain: &Domain, world: &World, obj: &PlanObject, name: &str) -> f64 {
    if name.starts_with("capacity-of-") {
        return obj
            .properties
            .get("Capacity")
            .and_then(|c| c.parse().ok())
            .unwrap_or(0.0);
    }
    if name.starts_with("final-quantity-of-") {
        return world.design_of(obj).map_or(0.0, |d| d.parts.len() as f64);
    }
    let counted = name
        .trim_start_matches("current-")
        .strip_prefix("quantity-of-")
        .and_then(|rest| rest.split("-in-").next())
        .and_then(|things| type_of_plural(domain, things));
    match counted {
        Some(ty) => world
            .contents(&obj.name)
            .filter(|c| is_a(domain, &c.class, &ty))
            .count() as f64,
        None => 0.0,
    }
}

/// `kittrays` -> `KitTray`: the declared type whose lower-cased plural the word is.
fn type_of_plural(domain: &Domain, word: &str) -> Option<String> {
    domain
        .types
        .iter()
        .map(|(t, _)| t)
        .find(|t| format!("{}s", t.to_lowercase()) == word)
        .cloned()
}

/// `(f ?sku ?kit)` for each part SKU of the kit's design: `capacity-of-...` counts the design's
/// parts of that SKU, `quantity-of-...` the parts of that SKU already in the kit.
fn per_sku(world: &World, kit: &PlanObject, name: &str) -> Vec<(Vec<String>, f64)> {
    let Some(design) = world.design_of(kit) else {
        return Vec::new();
    };
    let mut skus: Vec<&str> = design.parts.iter().map(|p| p.sku.as_str()).collect();
    skus.dedup();
    skus.sort();
    skus.dedup();
    skus.into_iter()
        .map(|sku| {
            let v = if name.starts_with("capacity-of-") {
                design.parts.iter().filter(|p| p.sku == sku).count()
            } else {
                world
                    .contents(&kit.name)
                    .filter(|p| p.sku.as_deref() == Some(sku))
                    .count()
            };
            (vec![sku.to_string(), kit.name.clone()], v as f64)
        })
        .collect()
}

fn zero_everywhere(world: &World, domain: &Domain, types: &[&str]) -> Vec<(Vec<String>, f64)> {
    let mut tuples: Vec<Vec<String>> = vec![vec![]];
    for ty in types {
        let names: Vec<String> = if *ty == "StockKeepingUnit" {
            world.skus.keys().cloned().collect()
        } else {
            world
                .objects
                .values()
                .filter(|o| is_a(domain, &o.class, ty))
                .map(|o| o.name.clone())
                .collect()
        };
        tuples = tuples
            .into_iter()
            .flat_map(|t| {
                names.iter().map(move |n| {
                    let mut t = t.clone();
                    t.push(n.clone());
                    t
                })
            })
            .collect();
    }
    tuples.into_iter().map(|t| (t, 0.0)).collect()
}
