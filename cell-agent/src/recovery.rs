//! Recovery per fault: what went wrong in the world, told apart from the sensed state after a
//! failed step, and the waits a blacked-out camera gets.
//!
//! BuildKit's recovery is always "re-sense and replan from what is there" (Figure 6); the
//! diagnosis decides what has to happen to the world first. A flipped or faulty part is set
//! aside by the skill set's [`SET_ASIDE_ACTION`] and never planned with again. A dropped part
//! needs nothing first: the replan picks it up where it fell (the shipped `retrieve-part`).

use std::collections::BTreeMap;

use nalgebra::Isometry3;
use ontology::workstation::ObjectClass;
use wire::msg::{self, VisionQuery, vision_query::Query};

use crate::execute;
use crate::plan::PlanStep;
use crate::state::WorldState;
use crate::vision::{VisionSource, checked};

pub use wire::msg::RecoveryCause as Cause;

/// The robot action a skill set names for putting a part aside at its `REJECT_LOCATION`;
/// a set without it leaves a rejected part where it lies (and never plans with it).
pub const SET_ASIDE_ACTION: &str = "set-aside-part";

/// How far a part must have moved during a step, not into the gripper or a slot, to count
/// as dropped, metres: far beyond sensing noise (a few mm) and below any real fall.
pub const DROPPED_MOVE: f64 = 0.02;

/// What a step's parts looked like before it ran.
#[derive(Debug, Clone, Default)]
pub struct Before {
    /// The part the gripper held, if any.
    pub held: Option<String>,
    /// Every part's pose.
    pub poses: BTreeMap<String, Isometry3<f64>>,
}

impl Before {
    /// Remember the parts of `state` before a step.
    pub fn of(state: &WorldState) -> Before {
        let poses = state
            .poses
            .iter()
            .filter(|(n, _)| state.class_of(n) == Some(&ObjectClass::Part))
            .map(|(n, p)| (n.clone(), *p))
            .collect();
        Before {
            held: execute::held_object(state),
            poses,
        }
    }
}

/// What BuildKit found wrong, and with which part.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnosis {
    /// The fault.
    pub cause: Cause,
    /// The part it is about.
    pub part: Option<String>,
    /// What the sensed state showed, in a line.
    pub detail: String,
}

impl Diagnosis {
    /// A failure no fault explains.
    pub fn predicate() -> Diagnosis {
        Diagnosis {
            cause: Cause::Predicate,
            part: None,
            detail: String::new(),
        }
    }

    /// Whether the part must be set aside before the replan.
    pub fn rejects_part(&self) -> bool {
        matches!(self.cause, Cause::FlippedPart | Cause::FaultyPart)
    }
}

/// The parts a failed step is about: its Part arguments and the part held before it, each
/// once, in that order.
pub fn parts_of(state: &WorldState, step: &PlanStep, before: &Before) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let named = step.args.iter().chain(before.held.iter());
    for a in named {
        if state.class_of(a) == Some(&ObjectClass::Part) && !out.contains(a) {
            out.push(a.clone());
        }
    }
    out
}

/// Tell the fault apart from a freshly sensed `state`: a flipped or faulty part first (vision's
/// checks), then a part that moved during the step but is neither held nor in a slot.
pub async fn diagnose(
    vision: &dyn VisionSource,
    state: &WorldState,
    step: &PlanStep,
    before: &Before,
) -> Diagnosis {
    let parts = parts_of(state, step, before);
    for p in parts.iter().filter(|p| state.detected.contains(*p)) {
        if let Some(d) = unfit(vision, p).await {
            return d;
        }
    }
    let held = execute::held_object(state);
    for p in &parts {
        let (Some(was), Some(now)) = (before.poses.get(p), state.poses.get(p)) else {
            continue;
        };
        let moved = (now.translation.vector - was.translation.vector).norm();
        if moved > DROPPED_MOVE && held.as_deref() != Some(p) && !execute::in_a_slot(state, p) {
            return Diagnosis {
                cause: Cause::DroppedPart,
                part: Some(p.clone()),
                detail: format!(
                    "{p} moved {moved:.3} m during the step and is neither held nor in a slot: \
                     the gripper let go of it"
                ),
            };
        }
    }
    Diagnosis::predicate()
}

/// Vision's orientation and quality checks of one part: a flipped or faulty part's diagnosis,
/// `None` when both pass (or vision cannot say, which is no evidence of a bad part).
pub async fn unfit(vision: &dyn VisionSource, part: &str) -> Option<Diagnosis> {
    let orientation = Query::OrientationCheck(msg::OrientationCheck {
        object: part.to_string(),
        ..Default::default()
    });
    if let Some(why) = failed_check(vision, orientation).await {
        return Some(Diagnosis {
            cause: Cause::FlippedPart,
            part: Some(part.to_string()),
            detail: format!("{part} is upside down ({why})"),
        });
    }
    let quality = Query::QualityCheck(msg::QualityCheck {
        object: part.to_string(),
    });
    failed_check(vision, quality).await.map(|why| Diagnosis {
        cause: Cause::FaultyPart,
        part: Some(part.to_string()),
        detail: format!("{part} failed its quality check ({why})"),
    })
}

/// The detail of a check vision answered as failed.
async fn failed_check(vision: &dyn VisionSource, q: Query) -> Option<String> {
    let reply = vision
        .query(VisionQuery { query: Some(q) })
        .await
        .and_then(checked)
        .ok()?;
    let c = reply.check.unwrap_or_default();
    (!c.passed).then(|| {
        if c.detail.is_empty() {
            "vision's check failed".to_string()
        } else {
            c.detail
        }
    })
}

/// The waits between vision attempts while the camera is blacked out: doubling from
/// `first`, each at most `longest`, until they add up to `bound` seconds.
pub fn blackout_waits(first: f64, longest: f64, bound: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let (mut next, mut total) = (first.max(1e-3), 0.0);
    while total < bound {
        let wait = next.min(longest).min(bound - total);
        out.push(wait);
        total += wait;
        next *= 2.0;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blackout_waits_double_up_to_the_longest_and_stop_at_the_bound() {
        assert_eq!(
            blackout_waits(0.5, 4.0, 15.0),
            vec![0.5, 1.0, 2.0, 4.0, 4.0, 3.5]
        );
        assert_eq!(blackout_waits(1.0, 8.0, 0.0), Vec::<f64>::new());
        let total: f64 = blackout_waits(0.25, 2.0, 30.0).iter().sum();
        assert!((total - 30.0).abs() < 1e-9);
    }
}
