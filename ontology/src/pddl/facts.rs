//! Which facts of a domain's predicates and functions hold in a [`World`].
//!
//! A predicate is evaluated by the rule its NIST name follows (as `sql2pddl/mapping.txt` lists
//! them); a predicate that follows none (e.g. `part-is-found`) holds of nothing in a file.

use super::ast::{Atom, Domain, Signature};
use super::world::{PlanObject, World};
use crate::workstation::ObjectClass;

/// How one predicate is evaluated.
#[derive(Debug, Clone, PartialEq)]
enum Rule {
    /// `a-has-physicalLocation-refObject-b (a, b)`: a's primary location refers to b.
    LocatedIn,
    /// `x-has-skuObject-sku (x, sku)`.
    HasSku,
    /// `endEffector-is-for-<class>SKU (e, sku)`: e handles sku, the SKU of some object of class.
    HandlesSku(String),
    /// `endEffector-has-no-heldObject (e)`: e is on a robot and holds nothing. An effector
    /// resting in its holder is not: the holder is under it with contact, which the predicate's
    /// `NotUnderWithContact(SolidObject, EndEffector)` group excludes.
    HoldsNothing,
    /// `x-has-no-... (x)` or `x-is-empty (x)`: nothing is located in x.
    Empty,
    /// `x-exists (x)`: x is in the workstation.
    Exists,
    /// `x-is-upright (x)`: x is placed; a file states nominal poses, in which nothing is
    /// flipped (only a sensed world has a flipped part).
    Upright,
    /// Any other binary `a-has-... (a, b)`: b is located in a.
    Contains,
    /// Nothing a file says makes it true.
    Never,
}

fn rule(sig: &Signature) -> Rule {
    let n = sig.name.as_str();
    match sig.params.len() {
        2 if n.contains("-has-physicalLocation-refObject-") => Rule::LocatedIn,
        2 if n.ends_with("-has-skuObject-sku") => Rule::HasSku,
        2 if n.starts_with("endEffector-is-for-") && n.ends_with("SKU") => {
            let class = &n["endEffector-is-for-".len()..n.len() - "SKU".len()];
            Rule::HandlesSku(upper_first(class))
        }
        1 if n == "endEffector-has-no-heldObject" => Rule::HoldsNothing,
        1 if n.contains("-has-no-") || n.ends_with("-is-empty") => Rule::Empty,
        1 if n.ends_with("-exists") => Rule::Exists,
        1 if n.ends_with("-is-upright") => Rule::Upright,
        2 if n.contains("-has-") => Rule::Contains,
        _ => Rule::Never,
    }
}

fn upper_first(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// Whether an object's type is `ty` or derives from it in the domain's type hierarchy.
pub fn is_a(domain: &Domain, class: &ObjectClass, ty: &str) -> bool {
    let mut at = Some(class.type_name().to_string());
    let mut steps = 0;
    while let Some(t) = at {
        if t == ty {
            return true;
        }
        at = domain
            .types
            .iter()
            .find(|(n, _)| *n == t)
            .and_then(|(_, p)| p.clone());
        steps += 1;
        if steps > 32 {
            return false;
        }
    }
    false
}

/// Every fact of every predicate the domain declares that holds in the world.
pub fn facts(domain: &Domain, world: &World) -> Vec<Atom> {
    let mut out = Vec::new();
    for sig in &domain.predicates {
        for args in holds(domain, world, sig) {
            let atom = Atom {
                name: sig.name.clone(),
                args,
            };
            if !out.contains(&atom) {
                out.push(atom);
            }
        }
    }
    out
}

fn typed<'a>(
    domain: &'a Domain,
    world: &'a World,
    ty: &'a str,
) -> impl Iterator<Item = &'a PlanObject> + 'a {
    world
        .objects
        .values()
        .filter(move |o| is_a(domain, &o.class, ty))
}

fn holds(domain: &Domain, world: &World, sig: &Signature) -> Vec<Vec<String>> {
    let ty = |i: usize| sig.params[i].ty.as_str();
    let of_type = |name: &str, t: &str| world.class(name).is_some_and(|c| is_a(domain, c, t));
    match rule(sig) {
        Rule::LocatedIn => typed(domain, world, ty(0))
            .filter_map(|o| Some((o, o.located_in.as_ref()?)))
            .filter(|(_, r)| of_type(r, ty(1)))
            .map(|(o, r)| vec![o.name.clone(), r.clone()])
            .collect(),
        Rule::Contains => typed(domain, world, ty(1))
            .filter_map(|o| Some((o, o.located_in.as_ref()?)))
            .filter(|(_, r)| of_type(r, ty(0)))
            .map(|(o, r)| vec![r.clone(), o.name.clone()])
            .collect(),
        Rule::HasSku => typed(domain, world, ty(0))
            .filter_map(|o| Some(vec![o.name.clone(), o.sku.clone()?]))
            .collect(),
        Rule::HandlesSku(class) => handles_sku(domain, world, ty(0), &class),
        Rule::HoldsNothing => typed(domain, world, ty(0))
            .filter(|o| world.contents(&o.name).next().is_none())
            .filter(|o| {
                o.located_in
                    .as_ref()
                    .is_some_and(|r| world.class(r) == Some(&ObjectClass::Robot))
            })
            .map(|o| vec![o.name.clone()])
            .collect(),
        Rule::Empty => typed(domain, world, ty(0))
            .filter(|o| world.contents(&o.name).next().is_none())
            .map(|o| vec![o.name.clone()])
            .collect(),
        Rule::Exists | Rule::Upright => typed(domain, world, ty(0))
            .filter(|o| o.located_in.is_some())
            .map(|o| vec![o.name.clone()])
            .collect(),
        Rule::Never => Vec::new(),
    }
}

fn handles_sku(domain: &Domain, world: &World, effector_ty: &str, class: &str) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = Vec::new();
    for obj in world
        .objects
        .values()
        .filter(|o| o.class.type_name() == class)
    {
        let Some(sku) = obj.sku.as_ref().and_then(|s| world.skus.get(s)) else {
            continue;
        };
        for e in &sku.end_effectors {
            let fact = vec![e.clone(), sku.name.clone()];
            let is_effector = world.class(e).is_some_and(|c| is_a(domain, c, effector_ty));
            if is_effector && !out.contains(&fact) {
                out.push(fact);
            }
        }
    }
    out
}
