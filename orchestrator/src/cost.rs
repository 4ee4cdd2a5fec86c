//! Which cells can build a kit, and how long each would take: the assignment's cost function.
//!
//! **Eligibility.** A cell can take a kit of design `k` only when
//! - it has an end effector handling the tray SKU and each part SKU,
//! - it has applied every skill the plan uses,
//! - its stock, less what is reserved for kits already queued on it, holds the tray and every
//!   part in the quantity one kit consumes,
//! - it is alive and not faulted, and has not reported this kit blocked since its last stock change.
//!
//! **Duration model.** The estimated duration of `k` on cell `c` is
//!
//! ```text
//! d(k, c) = (Σ nominal(step) for step in plan(k) + changes(k, c) · tool_change(c)) / speed(c)
//! ```
//!
//! where `changes(k, c)` counts the end-effector attachments `c` needs to handle the tray and the
//! parts in order, choosing at each change the effector that covers the longest run of the SKUs
//! that follow. Plans list tool changes for the workstation they were planned on; the model
//! replaces them with the count for the cell at hand, so one plan prices every cell.
//!
//! **Cost: quickest finish** (Open-RMF's default task allocation). The kit goes to the eligible
//! cell with the least estimated finish time
//!
//! ```text
//! finish(k, c) = ahead(c, priority(k)) + d(k, c)
//! ```
//!
//! `ahead` is the estimated work the cell runs before `k`: every kit already dispatched to it (the
//! one in progress counts in full, which errs towards idle cells), plus the queued kits that the
//! cell runs first: the high-priority ones for a high-priority kit, all of them for a normal one.
//! Ties go to the cell listed first (cells are kept in report order).

use crate::cell::CellReport;
use crate::design::KitDesign;

/// Why a cell cannot take a kit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Ineligible {
    /// No end effector on the rack grasps this SKU.
    #[error("no end effector handles SKU {sku}")]
    NoEffector {
        /// The SKU.
        sku: String,
    },
    /// The plan uses a skill the cell has not applied.
    #[error("lacks skill {skill}")]
    MissingSkill {
        /// The skill's name.
        skill: String,
    },
    /// Not enough of a SKU left after reservations.
    #[error("has {have} of SKU {sku} free, the kit needs {need}")]
    ShortStock {
        /// The SKU.
        sku: String,
        /// Free count.
        have: u32,
        /// Count one kit consumes.
        need: u32,
    },
    /// The cell reported a fault.
    #[error("faulted: {reason}")]
    Faulted {
        /// The cell's reason.
        reason: String,
    },
    /// The cell's liveliness is gone.
    #[error("lost")]
    Lost,
    /// The cell reported this very kit blocked and its stock has not changed since.
    #[error("reported this kit blocked")]
    BlockedHere,
    /// Its kits kept failing: its circuit breaker keeps it out of assignment for a while.
    #[error("quarantined until {}", crate::breaker::clock(*.until_ms))]
    Quarantined {
        /// When the quarantine ends, Unix milliseconds.
        until_ms: i64,
    },
    /// On probation after a quarantine, and building its one probe kit.
    #[error("quarantined (probe)")]
    Probing,
}

/// Whether `cell` has the effectors and skills for `design`, stock aside.
pub fn capable(design: &KitDesign, cell: &CellReport) -> Result<(), Ineligible> {
    if let Some(reason) = &cell.fault {
        return Err(Ineligible::Faulted {
            reason: reason.clone(),
        });
    }
    for sku in design.handling_order() {
        if !cell.effectors.iter().any(|e| e.skus.contains(sku)) {
            return Err(Ineligible::NoEffector {
                sku: sku.to_string(),
            });
        }
    }
    match design.skills.iter().find(|s| !cell.skills.contains(*s)) {
        Some(skill) => Err(Ineligible::MissingSkill {
            skill: skill.clone(),
        }),
        None => Ok(()),
    }
}

/// Whether `cell` has one kit's worth of every SKU once `reserved(sku)` is set aside.
pub fn stocked(
    design: &KitDesign,
    cell: &CellReport,
    reserved: impl Fn(&str) -> u32,
) -> Result<(), Ineligible> {
    for (sku, need) in design.needs() {
        let on_hand = cell.stock.get(sku).copied().unwrap_or(0);
        let have = on_hand.saturating_sub(reserved(sku));
        if have < need {
            return Err(Ineligible::ShortStock {
                sku: sku.to_string(),
                have,
                need,
            });
        }
    }
    Ok(())
}

/// End-effector attachments `cell` needs to handle the design's SKUs in order.
///
/// Greedy: when the current effector cannot grasp the next SKU, attach the one that covers the
/// longest run from there. An SKU no effector handles is skipped (eligibility refuses it anyway).
pub fn tool_changes(design: &KitDesign, cell: &CellReport) -> u32 {
    let skus: Vec<&str> = design.handling_order().collect();
    let mut current: Option<usize> = None;
    let mut changes = 0;
    for (i, sku) in skus.iter().enumerate() {
        let holds = current.is_some_and(|e| cell.effectors[e].skus.contains(*sku));
        if holds {
            continue;
        }
        let run = |e: usize| {
            skus[i..]
                .iter()
                .take_while(|s| cell.effectors[e].skus.contains(**s))
                .count()
        };
        let best = (0..cell.effectors.len())
            .filter(|&e| run(e) > 0)
            .max_by_key(|&e| (run(e), std::cmp::Reverse(e)));
        if best.is_some() {
            current = best;
            changes += 1;
        }
    }
    changes
}

/// Estimated seconds for `cell` to build one kit of `design` (the duration model above).
pub fn estimate_secs(design: &KitDesign, cell: &CellReport) -> f64 {
    let changes = f64::from(tool_changes(design, cell));
    (design.nominal_secs() + changes * cell.tool_change_secs) / cell.speed.max(f64::MIN_POSITIVE)
}
