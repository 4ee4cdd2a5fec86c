//! How a kit ends: built (complete by construction), blocked, faulted, or failed at a stage of
//! Figure 6.

use std::collections::BTreeMap;
use std::fmt;

use super::{KitReport, Run};
use crate::plan::PlanStep;

/// Where in BuildKit (Figure 6) a kit stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stage {
    /// Making the planning problem or the first plan (line 1).
    Plan,
    /// Sensing the cell for the first plan.
    Sensing,
    /// An action of the plan, by its text (`take-part(part_1, ...)`): a precondition, its
    /// execution or an effect (lines 2-15).
    Action(String),
    /// Sensing the cell again to recover.
    Recovery,
    /// Planning again from the sensed state to recover.
    Replan,
    /// Sensing the cell for the final check.
    FinalCheck,
    /// The final check of the kit against its design, slot by slot.
    KitCheck,
}

impl Stage {
    /// The stage of `step`.
    pub fn action(step: &PlanStep) -> Stage {
        Stage::Action(step.to_string())
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Stage::Plan => "plan",
            Stage::Sensing => "sensing",
            Stage::Action(step) => step,
            Stage::Recovery => "recovery",
            Stage::Replan => "replan",
            Stage::FinalCheck => "final check",
            Stage::KitCheck => "kit check",
        })
    }
}

/// A kit built, every slot holding a part of its SKU: there is no other way to make one.
#[derive(Debug, Clone, PartialEq)]
pub struct Built {
    steps: Vec<PlanStep>,
    report: KitReport,
    recoveries: u32,
}

impl Built {
    /// A built kit if `report` is complete; else everything back.
    pub(super) fn checked(
        steps: Vec<PlanStep>,
        report: KitReport,
        recoveries: u32,
    ) -> Result<Built, (Vec<PlanStep>, KitReport)> {
        if report.complete() {
            Ok(Built {
                steps,
                report,
                recoveries,
            })
        } else {
            Err((steps, report))
        }
    }

    /// The actions executed and verified, recoveries included.
    pub fn steps(&self) -> &[PlanStep] {
        &self.steps
    }

    /// The check against the KitDesign (complete).
    pub fn report(&self) -> &KitReport {
        &self.report
    }

    /// How many recoveries it took.
    pub fn recoveries(&self) -> u32 {
        self.recoveries
    }
}

/// How a kit ended: built, or why not.
pub type KitOutcome = Result<Built, KitFailure>;

/// Why a kit was not built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KitFailure {
    /// The kit cannot be built with what the cell has.
    #[error("blocked: {reason}")]
    Blocked {
        /// SKUs short, with how many more parts each needs.
        missing: BTreeMap<String, usize>,
        /// Why.
        reason: String,
        /// Whether the cell had started the kit: what it did so far is scrapped, and the cell
        /// must be cleared (shipped out and restocked) before its next kit.
        scrapped: bool,
    },
    /// The arm failed; the CRCL StateDescription says how.
    #[error("faulted: {state_description}")]
    Faulted {
        /// The controller's StateDescription.
        state_description: String,
    },
    /// A predicate failed and recovery ran out, or a stage could not go on.
    #[error("{stage}: {predicate}: {reason}")]
    Failed {
        /// Where it stopped.
        stage: Stage,
        /// The predicate that failed, with its arguments (empty when none did).
        predicate: String,
        /// Why.
        reason: String,
    },
}

impl KitFailure {
    /// The failure of a kit that ended after `run`: a block once the cell has moved
    /// anything scraps what it built.
    pub(super) fn after(self, run: &Run) -> KitFailure {
        match self {
            KitFailure::Blocked {
                missing, reason, ..
            } => KitFailure::Blocked {
                missing,
                reason,
                scrapped: !run.done.is_empty(),
            },
            other => other,
        }
    }
}

/// How a kit ends when its recoveries run out: on its first failure, with the last one.
pub(super) fn ran_out(
    first: (Stage, String, String),
    recoveries: u32,
    step: &PlanStep,
    predicate: &str,
    reason: &str,
) -> KitFailure {
    let (stage, first_predicate, first_reason) = first;
    let last = Stage::action(step);
    let reason = if recoveries == 0 || (stage == last && first_predicate == predicate) {
        first_reason
    } else {
        format!(
            "{first_reason}; {recoveries} recoveries did not repair it, the last failing at \
             {last}: {predicate}: {reason}"
        )
    };
    KitFailure::Failed {
        stage,
        predicate: first_predicate,
        reason,
    }
}

/// How a kit ends when recovery from a failed predicate finds no way on. A real shortage
/// (SKUs missing) stays Blocked; otherwise the predicate that failed is what the kit failed
/// on, with why the replan found nothing, rather than a Blocked that names no SKU.
pub(super) fn after_failed_recovery(
    step: &PlanStep,
    predicate: String,
    reason: String,
    outcome: KitFailure,
) -> KitFailure {
    let why = match outcome {
        KitFailure::Blocked {
            missing, reason, ..
        } if missing.is_empty() => reason,
        KitFailure::Failed {
            stage: Stage::Replan,
            reason: r,
            ..
        } => r,
        other => return other,
    };
    KitFailure::Failed {
        stage: Stage::action(step),
        predicate,
        reason: format!("{reason}; recovery found no plan from the sensed state: {why}"),
    }
}
