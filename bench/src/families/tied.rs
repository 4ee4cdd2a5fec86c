//! The project's own kitting family ([`super::Family::Tied`]): N parts over K kits built one at
//! a time on a work table, with three end effectors (kit trays, vacuum for SKUs a and b, fingers
//! for SKU c) so that every kit forces tool changes. Two variants: STRIPS with negative preconditions, and numeric with
//! NIST's `part-found-flag` / `slot-found-flag` functions and quantity counters.

use std::fmt::Write;

use super::Variant;

/// Parts per kit; the number of kits is `ceil(parts / PARTS_PER_KIT)`.
pub const PARTS_PER_KIT: usize = 4;

const SKUS: [&str; 3] = ["sku_a", "sku_b", "sku_c"];

/// The number of kits for `parts` parts.
pub fn kits(parts: usize) -> usize {
    parts.div_ceil(PARTS_PER_KIT).max(1)
}

/// A domain and problem text of the family with `parts` parts.
pub fn generate(variant: Variant, parts: usize) -> (String, String) {
    (domain(variant), problem(variant, parts))
}

const COMMON_PREDICATES: &str = "
    (robot-no-endeffector ?r - Robot)
    (robot-has-endeffector ?r - Robot ?e - EndEffector)
    (endeffector-in-holder ?e - EndEffector ?h - EndEffectorHolder)
    (holder-empty ?h - EndEffectorHolder)
    (endeffector-holding ?e - EndEffector)
    (endeffector-for-kittrays ?e - EndEffector)
    (endeffector-for-sku ?e - EndEffector ?s - StockKeepingUnit)
    (part-sku ?p - Part ?s - StockKeepingUnit)
    (part-in-tray ?p - Part ?t - PartsTray)
    (part-held ?p - Part ?e - EndEffector)
    (part-for-kit ?p - Part ?k - Kit)
    (part-in-kit ?p - Part ?k - Kit)
    (kittray-in-supply ?kt - KitTray)
    (kittray-held ?kt - KitTray ?e - EndEffector)
    (kittray-on ?kt - KitTray ?w - WorkTable)
    (kit-uses-tray ?k - Kit ?kt - KitTray)
    (worktable-occupied ?w - WorkTable)
    (kit-on ?k - Kit ?w - WorkTable)
    (kit-held ?k - Kit ?e - EndEffector)
    (kit-in-box ?k - Kit ?b - LargeBoxWithKits)";

const COMMON_ACTIONS: &str = "
  (:action attach-endeffector
    :parameters (?r - Robot ?e - EndEffector ?h - EndEffectorHolder)
    :precondition (and (robot-no-endeffector ?r) (endeffector-in-holder ?e ?h))
    :effect (and (robot-has-endeffector ?r ?e) (not (robot-no-endeffector ?r))
                 (not (endeffector-in-holder ?e ?h)) (holder-empty ?h)))
  (:action detach-endeffector
    :parameters (?r - Robot ?e - EndEffector ?h - EndEffectorHolder)
    :precondition (and (robot-has-endeffector ?r ?e) (holder-empty ?h) (not (endeffector-holding ?e)))
    :effect (and (endeffector-in-holder ?e ?h) (robot-no-endeffector ?r)
                 (not (robot-has-endeffector ?r ?e)) (not (holder-empty ?h))))
  (:action take-kittray
    :parameters (?r - Robot ?e - EndEffector ?kt - KitTray ?w - WorkTable)
    :precondition (and (robot-has-endeffector ?r ?e) (endeffector-for-kittrays ?e) (kittray-in-supply ?kt)
                       (not (endeffector-holding ?e)) (not (worktable-occupied ?w)))
    :effect (and (endeffector-holding ?e) (kittray-held ?kt ?e) (not (kittray-in-supply ?kt))))
  (:action place-kittray
    :parameters (?r - Robot ?e - EndEffector ?kt - KitTray ?w - WorkTable)
    :precondition (and (robot-has-endeffector ?r ?e) (kittray-held ?kt ?e) (not (worktable-occupied ?w)))
    :effect (and (not (endeffector-holding ?e)) (not (kittray-held ?kt ?e)) (kittray-on ?kt ?w)
                 (worktable-occupied ?w)))
  (:action create-kit
    :parameters (?k - Kit ?kt - KitTray ?w - WorkTable)
    :precondition (and (kittray-on ?kt ?w) (kit-uses-tray ?k ?kt))
    :effect (and (kit-on ?k ?w) (not (kittray-on ?kt ?w))))
  (:action place-kit
    :parameters (?r - Robot ?e - EndEffector ?k - Kit ?b - LargeBoxWithKits)
    :precondition (and (robot-has-endeffector ?r ?e) (kit-held ?k ?e))
    :effect (and (not (endeffector-holding ?e)) (not (kit-held ?k ?e)) (kit-in-box ?k ?b)))";

const STRIPS_ACTIONS: &str = "
  (:action take-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?s - StockKeepingUnit ?t - PartsTray ?k - Kit ?w - WorkTable)
    :precondition (and (robot-has-endeffector ?r ?e) (endeffector-for-sku ?e ?s) (part-sku ?p ?s)
                       (part-in-tray ?p ?t) (not (endeffector-holding ?e)) (part-for-kit ?p ?k) (kit-on ?k ?w))
    :effect (and (endeffector-holding ?e) (part-held ?p ?e) (not (part-in-tray ?p ?t))))
  (:action put-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?k - Kit ?w - WorkTable)
    :precondition (and (robot-has-endeffector ?r ?e) (part-held ?p ?e) (part-for-kit ?p ?k) (kit-on ?k ?w))
    :effect (and (not (endeffector-holding ?e)) (not (part-held ?p ?e)) (part-in-kit ?p ?k)))
  (:action take-kit
    :parameters (?r - Robot ?e - EndEffector ?k - Kit ?w - WorkTable)
    :precondition (and (robot-has-endeffector ?r ?e) (endeffector-for-kittrays ?e) (kit-on ?k ?w)
                       (not (endeffector-holding ?e)))
    :effect (and (endeffector-holding ?e) (kit-held ?k ?e) (not (kit-on ?k ?w)) (not (worktable-occupied ?w))))";

const NUMERIC_ACTIONS: &str = "
  (:action look-for-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?s - StockKeepingUnit ?t - PartsTray ?k - Kit ?w - WorkTable)
    :precondition (and (> (part-found-flag) 0) (robot-has-endeffector ?r ?e) (endeffector-for-sku ?e ?s)
                       (part-sku ?p ?s) (part-in-tray ?p ?t) (not (endeffector-holding ?e))
                       (part-for-kit ?p ?k) (kit-on ?k ?w))
    :effect (and (decrease (part-found-flag) 1) (part-is-found ?p)))
  (:action take-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?s - StockKeepingUnit ?t - PartsTray ?k - Kit ?w - WorkTable)
    :precondition (and (> (quantity-of-parts-in-partstray ?t) 0) (part-is-found ?p) (robot-has-endeffector ?r ?e)
                       (endeffector-for-sku ?e ?s) (part-sku ?p ?s) (part-in-tray ?p ?t)
                       (not (endeffector-holding ?e)) (part-for-kit ?p ?k) (kit-on ?k ?w))
    :effect (and (decrease (quantity-of-parts-in-partstray ?t) 1) (endeffector-holding ?e) (part-held ?p ?e)
                 (not (part-in-tray ?p ?t)) (not (part-is-found ?p))))
  (:action look-for-slot
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?k - Kit ?w - WorkTable)
    :precondition (and (> (slot-found-flag) 0) (robot-has-endeffector ?r ?e) (part-held ?p ?e)
                       (part-for-kit ?p ?k) (kit-on ?k ?w))
    :effect (and (decrease (slot-found-flag) 1) (slot-is-found ?p ?k)))
  (:action put-part
    :parameters (?r - Robot ?e - EndEffector ?p - Part ?s - StockKeepingUnit ?k - Kit ?w - WorkTable)
    :precondition (and (< (quantity-of-parts-in-kit ?s ?k) (capacity-of-parts-in-kit ?s ?k))
                       (robot-has-endeffector ?r ?e) (part-held ?p ?e) (part-sku ?p ?s) (slot-is-found ?p ?k)
                       (kit-on ?k ?w))
    :effect (and (increase (quantity-of-parts-in-kit ?s ?k) 1) (increase (current-quantity-of-parts-in-kit ?k) 1)
                 (increase (part-found-flag) 1) (increase (slot-found-flag) 1)
                 (not (endeffector-holding ?e)) (not (part-held ?p ?e)) (not (slot-is-found ?p ?k))
                 (part-in-kit ?p ?k)))
  (:action take-kit
    :parameters (?r - Robot ?e - EndEffector ?k - Kit ?w - WorkTable)
    :precondition (and (= (current-quantity-of-parts-in-kit ?k) (final-quantity-of-parts-in-kit ?k))
                       (robot-has-endeffector ?r ?e) (endeffector-for-kittrays ?e) (kit-on ?k ?w)
                       (not (endeffector-holding ?e)))
    :effect (and (endeffector-holding ?e) (kit-held ?k ?e) (not (kit-on ?k ?w)) (not (worktable-occupied ?w))))";

fn domain(variant: Variant) -> String {
    let numeric = variant == Variant::Numeric;
    let mut d = String::new();
    let reqs = if numeric {
        ":strips :typing :negative-preconditions :numeric-fluents"
    } else {
        ":strips :typing :negative-preconditions"
    };
    let _ = write!(
        d,
        "(define (domain kitting-bench)\n  (:requirements {reqs})\n"
    );
    d.push_str("  (:types Robot EndEffector EndEffectorHolder KitTray Kit Part PartsTray StockKeepingUnit WorkTable LargeBoxWithKits)\n");
    d.push_str("  (:predicates");
    d.push_str(COMMON_PREDICATES);
    if numeric {
        d.push_str("\n    (part-is-found ?p - Part)\n    (slot-is-found ?p - Part ?k - Kit)");
    }
    d.push_str(")\n");
    if numeric {
        d.push_str(
            "  (:functions (part-found-flag) (slot-found-flag)
    (quantity-of-parts-in-partstray ?t - PartsTray)
    (quantity-of-parts-in-kit ?s - StockKeepingUnit ?k - Kit)
    (capacity-of-parts-in-kit ?s - StockKeepingUnit ?k - Kit)
    (current-quantity-of-parts-in-kit ?k - Kit)
    (final-quantity-of-parts-in-kit ?k - Kit))\n",
        );
    }
    d.push_str(COMMON_ACTIONS);
    d.push_str(if numeric {
        NUMERIC_ACTIONS
    } else {
        STRIPS_ACTIONS
    });
    d.push_str(")\n");
    d
}

fn problem(variant: Variant, parts: usize) -> String {
    let k = kits(parts);
    let numeric = variant == Variant::Numeric;
    let mut p = String::new();
    let _ = writeln!(
        p,
        "(define (problem kitting-bench-{parts})\n  (:domain kitting-bench)\n  (:objects"
    );
    p.push_str(
        "    robot_1 - Robot\n    tray_gripper vacuum_gripper finger_gripper - EndEffector\n",
    );
    p.push_str(
        "    tray_gripper_holder vacuum_gripper_holder finger_gripper_holder - EndEffectorHolder\n",
    );
    p.push_str("    work_table_1 - WorkTable\n    finished_kit_receiver - LargeBoxWithKits\n");
    p.push_str("    part_a_tray part_b_tray part_c_tray - PartsTray\n    sku_a sku_b sku_c - StockKeepingUnit\n");
    for (prefix, ty) in [("kit_", "Kit"), ("kit_tray_", "KitTray")] {
        p.push_str("   ");
        for i in 1..=k {
            let _ = write!(p, " {prefix}{i}");
        }
        let _ = writeln!(p, " - {ty}");
    }
    p.push_str("   ");
    for i in 1..=parts {
        let _ = write!(p, " part_{i}");
    }
    p.push_str(" - Part\n  )\n  (:init\n");
    p.push_str(
        "    (robot-has-endeffector robot_1 tray_gripper) (holder-empty tray_gripper_holder)\n",
    );
    p.push_str("    (endeffector-in-holder vacuum_gripper vacuum_gripper_holder)\n");
    p.push_str("    (endeffector-in-holder finger_gripper finger_gripper_holder)\n");
    p.push_str("    (endeffector-for-kittrays tray_gripper)\n");
    p.push_str("    (endeffector-for-sku vacuum_gripper sku_a) (endeffector-for-sku vacuum_gripper sku_b)\n");
    p.push_str("    (endeffector-for-sku finger_gripper sku_c)\n");
    for i in 1..=k {
        let _ = writeln!(
            p,
            "    (kittray-in-supply kit_tray_{i}) (kit-uses-tray kit_{i} kit_tray_{i})"
        );
    }
    let mut per_tray = [0usize; 3];
    let mut per_kit_sku = vec![[0usize; 3]; k];
    for i in 1..=parts {
        let s = sku_of(i);
        let kit = (i - 1) / PARTS_PER_KIT;
        per_tray[s] += 1;
        per_kit_sku[kit][s] += 1;
        let tray = ["part_a_tray", "part_b_tray", "part_c_tray"][s];
        let _ = writeln!(
            p,
            "    (part-sku part_{i} {}) (part-in-tray part_{i} {tray}) (part-for-kit part_{i} kit_{})",
            SKUS[s],
            kit + 1
        );
    }
    if numeric {
        p.push_str("    (= (part-found-flag) 1) (= (slot-found-flag) 1)\n");
        for (s, tray) in ["part_a_tray", "part_b_tray", "part_c_tray"]
            .iter()
            .enumerate()
        {
            let _ = writeln!(
                p,
                "    (= (quantity-of-parts-in-partstray {tray}) {})",
                per_tray[s]
            );
        }
        for (kit, counts) in per_kit_sku.iter().enumerate() {
            let n = kit + 1;
            for (s, c) in counts.iter().enumerate() {
                let _ = writeln!(
                    p,
                    "    (= (quantity-of-parts-in-kit {} kit_{n}) 0) (= (capacity-of-parts-in-kit {} kit_{n}) {c})",
                    SKUS[s], SKUS[s]
                );
            }
            let total: usize = counts.iter().sum();
            let _ = writeln!(
                p,
                "    (= (current-quantity-of-parts-in-kit kit_{n}) 0) (= (final-quantity-of-parts-in-kit kit_{n}) {total})"
            );
        }
    }
    p.push_str("  )\n  (:goal (and");
    for i in 1..=k {
        let _ = write!(p, "\n    (kit-in-box kit_{i} finished_kit_receiver)");
    }
    if !numeric {
        for i in 1..=parts {
            let _ = write!(
                p,
                "\n    (part-in-kit part_{i} kit_{})",
                (i - 1) / PARTS_PER_KIT + 1
            );
        }
    }
    p.push_str("))\n)\n");
    p
}

/// SKU index of part `i` (1-based): kits mix vacuum (a, b) and finger (c) parts.
fn sku_of(i: usize) -> usize {
    match (i - 1) % PARTS_PER_KIT {
        0 => 0,
        1 => 2,
        2 => 1,
        _ => 0,
    }
}
