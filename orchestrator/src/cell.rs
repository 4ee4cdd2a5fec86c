//! What a cell reports about itself: stock, end effectors, skills, speed, health.

use crate::order::CellId;
use std::collections::{BTreeMap, BTreeSet};

/// An end effector and the SKUs it can grasp.
#[derive(Clone, Debug, PartialEq)]
pub struct EndEffector {
    /// The effector's name in the workstation file.
    pub name: String,
    /// SKUs it handles.
    pub skus: BTreeSet<String>,
}

/// A cell's capabilities and state, as last reported.
///
/// `stock` counts parts and trays not yet taken by a started kit: the orchestrator reserves stock
/// for the kits it has queued on the cell but not for the kit in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct CellReport {
    /// Which cell.
    pub cell: CellId,
    /// SKU → count on hand.
    pub stock: BTreeMap<String, u32>,
    /// End effectors on the tool rack.
    pub effectors: Vec<EndEffector>,
    /// Skill names the cell's agent has applied.
    pub skills: BTreeSet<String>,
    /// How fast the cell runs a plan relative to nominal; 2.0 halves every duration.
    pub speed: f64,
    /// Nominal seconds for one end-effector change (remove + attach).
    pub tool_change_secs: f64,
    /// `Some(reason)` when the cell reports a fault: it gets no kits until a report without one.
    pub fault: Option<String>,
}

impl CellReport {
    /// Whether the cell has a kit's capabilities apart from stock: the same report with the same
    /// capabilities but different stock compares `true`.
    pub fn same_capabilities(&self, other: &CellReport) -> bool {
        self.effectors == other.effectors
            && self.skills == other.skills
            && self.speed == other.speed
            && self.tool_change_secs == other.tool_change_secs
            && self.fault == other.fault
    }
}
