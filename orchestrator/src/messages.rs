//! The orchestrator's values as the wire shows them, and cells' wire messages as the
//! schedule's values: conversions only, no state.

use wire::msg;

use crate::attempt::{Attempt, Outcome};
use crate::breaker::Health;
use crate::cell::{CellReport, EndEffector};
use crate::order::{CellId, Kit, KitId, KitState, Order, Priority};

/// The `assignment_id` of a kit's assignment under an epoch: `<order>.<index>@<epoch>`.
pub fn assignment_id(kit: KitId, epoch: u32) -> String {
    format!("{}.{}@{epoch}", kit.order, kit.index)
}

/// A priority as the wire shows it.
pub fn wire_priority(p: Priority) -> msg::Priority {
    match p {
        Priority::Normal => msg::Priority::Normal,
        Priority::High => msg::Priority::High,
    }
}

/// The assignment of `kit` to `cell` under `epoch`, stamped `now_ms`.
pub fn assignment(kit: &Kit, cell: &CellId, epoch: u32, now_ms: i64) -> msg::KitAssignment {
    msg::KitAssignment {
        order_id: kit.id.order.to_string(),
        kit_index: kit.id.index,
        cell: cell.0.clone(),
        assignment_id: assignment_id(kit.id, epoch),
        epoch: u64::from(epoch),
        kit_design: kit.design.clone(),
        priority: wire_priority(kit.priority) as i32,
        revoked: false,
        assigned_at_ms: now_ms,
    }
}

/// A cell's status as the schedule's report of it.
pub fn report_of(
    status: &msg::CellStatus,
    cell: &CellId,
    default_tool_change_secs: f64,
) -> CellReport {
    let caps = status.capabilities.clone().unwrap_or_default();
    let fault = (status.state == msg::CellState::Faulted as i32).then(|| {
        status
            .last_verification
            .as_ref()
            .map(|v| v.reason.clone())
            .filter(|r| !r.is_empty())
            .unwrap_or_else(|| "CELL_STATE_FAULTED".to_string())
    });
    CellReport {
        cell: cell.clone(),
        stock: status.stock.iter().map(|(k, v)| (k.clone(), *v)).collect(),
        effectors: caps
            .effectors
            .iter()
            .map(|e| EndEffector {
                name: e.name.clone(),
                skus: e.skus.iter().cloned().collect(),
            })
            .collect(),
        skills: caps.skills.iter().cloned().collect(),
        speed: if caps.speed > 0.0 { caps.speed } else { 1.0 },
        tool_change_secs: if caps.tool_change_secs > 0.0 {
            caps.tool_change_secs
        } else {
            default_tool_change_secs
        },
        fault,
    }
}

/// An attempt as the wire shows it.
fn attempt_message(attempt: &Attempt) -> msg::KitAttempt {
    let outcome = match attempt.outcome {
        Outcome::Built => msg::KitPhase::Built,
        Outcome::Failed => msg::KitPhase::Failed,
    };
    msg::KitAttempt {
        cell: attempt.cell.0.clone(),
        epoch: u64::from(attempt.epoch),
        outcome: outcome as i32,
        reason: attempt.reason.clone(),
        at_ms: attempt.at_ms,
    }
}

/// A cell's breaker as the wire shows it.
pub fn health_message(cell: &CellId, alive: bool, health: Health) -> msg::CellHealth {
    let mut out = msg::CellHealth {
        cell: cell.0.clone(),
        alive,
        ..Default::default()
    };
    let breaker = match health {
        Health::Healthy { failures } => {
            out.consecutive_failures = failures;
            msg::CellBreaker::Closed
        }
        Health::Quarantined { until_ms } => {
            out.quarantined_until_ms = until_ms;
            msg::CellBreaker::Open
        }
        Health::Probation => msg::CellBreaker::HalfOpen,
    };
    out.breaker = breaker as i32;
    out
}

/// A kit's state and attempts as the wire shows them.
pub fn kit_message(kit: &Kit, attempts: &[Attempt]) -> msg::KitState {
    let mut out = msg::KitState {
        order_id: kit.id.order.to_string(),
        kit_index: kit.id.index,
        epoch: u64::from(kit.epoch),
        kit_design: kit.design.clone(),
        attempts: attempts.iter().map(attempt_message).collect(),
        ..Default::default()
    };
    let phase = match &kit.state {
        KitState::Queued => msg::KitPhase::Queued,
        KitState::Assigned { cell } => {
            out.cell = cell.0.clone();
            msg::KitPhase::Assigned
        }
        KitState::Building { cell, action } => {
            out.cell = cell.0.clone();
            out.current_action = action.clone();
            msg::KitPhase::Building
        }
        KitState::Done { cell, verified } => {
            out.cell = cell.0.clone();
            out.verified = *verified;
            msg::KitPhase::Built
        }
        KitState::Blocked { reason } => {
            out.reason = reason.clone();
            msg::KitPhase::Blocked
        }
        KitState::Failed { reason } => {
            out.reason = reason.clone();
            msg::KitPhase::Failed
        }
    };
    if !out.cell.is_empty() {
        out.assignment_id = assignment_id(kit.id, kit.epoch);
    }
    out.phase = phase as i32;
    out
}

/// An order as the wire shows it.
pub fn order_message(order: &Order) -> msg::KitOrder {
    msg::KitOrder {
        order_id: order.id.to_string(),
        kit_design: order.design.clone(),
        quantity: order.quantity,
        priority: wire_priority(order.priority) as i32,
        due_at_ms: order.due_ms.unwrap_or(0),
        submitted_at_ms: order.submitted_ms,
    }
}

/// A refused submission's reply.
pub fn submit_error(reason: String) -> msg::OrderSubmitReply {
    msg::OrderSubmitReply {
        outcome: Some(msg::order_submit_reply::Outcome::Error(reason)),
    }
}
