//! Kitting with interchangeable parts and slots as objects: any part of a SKU may fill any slot
//! of that SKU (`slot-of-kit`, `slot-sku`, `part-in-slot`), kits come to one work table one at
//! a time, and each SKU is picked by one of several end effectors. Two variants: STRIPS with
//! negative preconditions (the goal names every slot), and numeric (tray and kit counters; a
//! kit ships when full and the goal names only kits).

use super::Variant;
use super::rng::Rng;
use std::fmt::Write;

/// The sizes of one instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Slots to fill, over all kits (one part per slot).
    pub slots: usize,
    /// Kits.
    pub kits: usize,
    /// SKUs.
    pub skus: usize,
    /// End effectors; SKU `s` is picked by effector `s % effectors`.
    pub effectors: usize,
    /// Parts beyond one per slot, of random SKUs.
    pub spares: usize,
    /// Whether slot SKUs are drawn at random (else kit `k` gets SKUs in turn).
    pub random_skus: bool,
}

impl Shape {
    /// Issue 16's family: √N kits and √N SKUs, two effectors alternating by SKU.
    pub fn interchangeable(parts: usize) -> Shape {
        let k = (parts as f64).sqrt().round().max(1.0) as usize;
        Shape {
            slots: parts,
            kits: k,
            skus: k,
            effectors: 2,
            spares: 0,
            random_skus: false,
        }
    }

    /// Many SKUs and effectors: √N kits, 2√N SKUs drawn at random, six effectors, N/8 spares.
    pub fn many(parts: usize) -> Shape {
        let k = (parts as f64).sqrt().round().max(1.0) as usize;
        let spares = parts / 8;
        Shape {
            slots: parts - spares,
            kits: k,
            skus: 2 * k,
            effectors: 6.min(2 * k),
            spares,
            random_skus: true,
        }
    }

    /// The optimal plan length when every kit needs both of two effectors (the
    /// interchangeable family with at least two SKUs per kit): take and put per part, load and
    /// ship per kit, one attach, and one tool change (detach, attach) per kit.
    pub fn optimal_length(&self) -> Option<usize> {
        let two_per_kit = self.effectors == 2
            && !self.random_skus
            && self.spares == 0
            && self.skus >= 2
            && self.slots >= 2 * self.kits;
        two_per_kit.then(|| 2 * self.slots + 4 * self.kits + 1)
    }
}

fn domain(variant: Variant) -> String {
    let numeric = variant == Variant::Numeric;
    let reqs = if numeric {
        ":strips :typing :negative-preconditions :numeric-fluents"
    } else {
        ":strips :typing :negative-preconditions"
    };
    let mut d = format!(
        "(define (domain kitting-slots)
  (:requirements {reqs})
  (:types Robot EndEffector Holder Part Sku PartsTray Kit Slot)
  (:predicates
    (robot-empty ?r - Robot) (robot-has ?r - Robot ?e - EndEffector)
    (effector-in-holder ?e - EndEffector ?h - Holder) (holder-empty ?h - Holder)
    (effector-for-sku ?e - EndEffector ?s - Sku) (holding ?e - EndEffector)
    (part-sku ?p - Part ?s - Sku) (part-in-tray ?p - Part ?t - PartsTray) (part-held ?p - Part ?e - EndEffector)
    (slot-of-kit ?sl - Slot ?k - Kit) (slot-sku ?sl - Slot ?s - Sku)
    (part-in-slot ?p - Part ?sl - Slot) (slot-filled ?sl - Slot)
    (kit-in-supply ?k - Kit) (kit-on-table ?k - Kit) (table-free) (kit-in-box ?k - Kit))\n"
    );
    if numeric {
        d.push_str("  (:functions (parts-in-tray ?t - PartsTray) (kit-filled ?k - Kit) (kit-capacity ?k - Kit))\n");
    }
    let (tray_pre, tray_eff) = if numeric {
        (
            "(> (parts-in-tray ?t) 0)",
            "(decrease (parts-in-tray ?t) 1)",
        )
    } else {
        ("", "")
    };
    let (ship_pre, put_eff) = if numeric {
        (
            "(>= (kit-filled ?k) (kit-capacity ?k))",
            "(increase (kit-filled ?k) 1)",
        )
    } else {
        ("", "")
    };
    let _ = write!(
        d,
        "  (:action attach-effector
    :parameters (?r - Robot ?e - EndEffector ?h - Holder)
    :precondition (and (robot-empty ?r) (effector-in-holder ?e ?h))
    :effect (and (robot-has ?r ?e) (not (robot-empty ?r)) (not (effector-in-holder ?e ?h)) (holder-empty ?h)))
  (:action detach-effector
    :parameters (?r - Robot ?e - EndEffector ?h - Holder)
    :precondition (and (robot-has ?r ?e) (holder-empty ?h) (not (holding ?e)))
    :effect (and (effector-in-holder ?e ?h) (robot-empty ?r) (not (robot-has ?r ?e)) (not (holder-empty ?h))))
  (:action load-kit
    :parameters (?k - Kit)
    :precondition (and (kit-in-supply ?k) (table-free))
    :effect (and (kit-on-table ?k) (not (kit-in-supply ?k)) (not (table-free))))
  (:action take-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?s - Sku ?t - PartsTray)
    :precondition (and (robot-has ?r ?e) (effector-for-sku ?e ?s) (part-sku ?p ?s) (part-in-tray ?p ?t)
                       (not (holding ?e)) {tray_pre})
    :effect (and (holding ?e) (part-held ?p ?e) (not (part-in-tray ?p ?t)) {tray_eff}))
  (:action put-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?s - Sku ?sl - Slot ?k - Kit)
    :precondition (and (robot-has ?r ?e) (part-held ?p ?e) (part-sku ?p ?s) (slot-sku ?sl ?s)
                       (slot-of-kit ?sl ?k) (kit-on-table ?k) (not (slot-filled ?sl)))
    :effect (and (not (holding ?e)) (not (part-held ?p ?e)) (part-in-slot ?p ?sl) (slot-filled ?sl) {put_eff}))
  (:action ship-kit
    :parameters (?k - Kit)
    :precondition (and (kit-on-table ?k) {ship_pre})
    :effect (and (kit-in-box ?k) (not (kit-on-table ?k)) (table-free))))\n"
    );
    d
}

/// SKU of each slot and the kit it belongs to.
fn layout(shape: &Shape, rng: &mut Rng) -> Vec<(usize, usize)> {
    (0..shape.slots)
        .map(|i| {
            let kit = i % shape.kits;
            let sku = if shape.random_skus {
                rng.below(shape.skus)
            } else {
                (i / shape.kits) % shape.skus
            };
            (kit, sku)
        })
        .collect()
}

/// Domain and problem of one instance; `seed` draws random SKUs and spare parts.
pub fn generate(variant: Variant, shape: Shape, seed: u64) -> (String, String) {
    let mut rng = Rng::new(seed);
    let slots = layout(&shape, &mut rng);
    let mut part_sku: Vec<usize> = slots.iter().map(|&(_, s)| s).collect();
    part_sku.extend((0..shape.spares).map(|_| rng.below(shape.skus)));
    (domain(variant), problem(variant, &shape, &slots, &part_sku))
}

fn problem(
    variant: Variant,
    shape: &Shape,
    slots: &[(usize, usize)],
    part_sku: &[usize],
) -> String {
    let numeric = variant == Variant::Numeric;
    let mut p = format!(
        "(define (problem kitting-slots-{})\n  (:domain kitting-slots)\n  (:objects robot1 - Robot",
        part_sku.len()
    );
    let lists: [(&str, usize, &str); 7] = [
        ("effector", shape.effectors, "EndEffector"),
        ("holder", shape.effectors, "Holder"),
        ("sku", shape.skus, "Sku"),
        ("tray", shape.skus, "PartsTray"),
        ("kit", shape.kits, "Kit"),
        ("slot", slots.len(), "Slot"),
        ("part", part_sku.len(), "Part"),
    ];
    for (prefix, n, ty) in lists {
        p.push_str("\n   ");
        for i in 1..=n {
            let _ = write!(p, " {prefix}{i}");
        }
        let _ = write!(p, " - {ty}");
    }
    p.push_str(")\n  (:init (robot-empty robot1) (table-free)");
    for e in 1..=shape.effectors {
        let _ = write!(p, "\n    (effector-in-holder effector{e} holder{e})");
    }
    for s in 0..shape.skus {
        let _ = write!(
            p,
            " (effector-for-sku effector{} sku{})",
            s % shape.effectors + 1,
            s + 1
        );
    }
    for k in 1..=shape.kits {
        let _ = write!(p, " (kit-in-supply kit{k})");
    }
    for (i, &(kit, sku)) in slots.iter().enumerate() {
        let _ = write!(
            p,
            "\n    (slot-of-kit slot{} kit{}) (slot-sku slot{} sku{})",
            i + 1,
            kit + 1,
            i + 1,
            sku + 1
        );
    }
    for (i, &sku) in part_sku.iter().enumerate() {
        let _ = write!(
            p,
            "\n    (part-sku part{} sku{}) (part-in-tray part{} tray{})",
            i + 1,
            sku + 1,
            i + 1,
            sku + 1
        );
    }
    if numeric {
        for s in 0..shape.skus {
            let n = part_sku.iter().filter(|&&x| x == s).count();
            let _ = write!(p, "\n    (= (parts-in-tray tray{}) {n})", s + 1);
        }
        for k in 0..shape.kits {
            let n = slots.iter().filter(|&&(x, _)| x == k).count();
            let _ = write!(
                p,
                "\n    (= (kit-filled kit{}) 0) (= (kit-capacity kit{}) {n})",
                k + 1,
                k + 1
            );
        }
    }
    p.push_str(")\n  (:goal (and");
    for k in 1..=shape.kits {
        let _ = write!(p, " (kit-in-box kit{k})");
    }
    if !numeric {
        for i in 1..=slots.len() {
            let _ = write!(p, " (slot-filled slot{i})");
        }
    }
    p.push_str(")))\n");
    p
}
