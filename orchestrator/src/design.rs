//! What the orchestrator needs to know of a kit design: the SKUs it consumes, the skills its plan
//! uses, and the plan's actions with their nominal durations.

use std::collections::{BTreeMap, BTreeSet};

/// One action of a design's plan with its nominal duration on a cell of speed 1.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanStep {
    /// The PDDL action's name, e.g. `take-part`.
    pub action: String,
    /// Seconds on a cell of speed factor 1.
    pub nominal_secs: f64,
}

impl PlanStep {
    /// A step with the default nominal duration of `action` (see [`nominal_secs`]).
    pub fn of(action: &str) -> PlanStep {
        PlanStep {
            action: action.to_string(),
            nominal_secs: nominal_secs(action),
        }
    }
}

/// Default nominal duration of a plan action, in seconds on a cell of speed 1.
///
/// These are the simulated cell's timings for the NIST kitting actions; vision is fast, arm moves
/// are slow, and an action the table does not know costs as much as a part move so that an unknown
/// skill is never assumed free.
pub fn nominal_secs(action: &str) -> f64 {
    match action {
        "look-for-part" | "look-for-kit-tray" | "look-for-slot" | "inspect-part" => 1.0,
        "take-kit-tray" | "put-kit-tray" => 6.0,
        "take-part" | "put-part" => 4.0,
        "create-kit" => 0.5,
        // Tool changes are counted per cell by the duration model, not taken from the plan.
        "attach-endeffector" | "remove-endeffector" => 0.0,
        _ => 4.0,
    }
}

/// A kit design as the orchestrator schedules it.
#[derive(Clone, Debug, PartialEq)]
pub struct KitDesign {
    /// The design's name in the ontology.
    pub name: String,
    /// SKU of the kit tray.
    pub tray_sku: String,
    /// SKU of each part, one entry per part in the kit (a SKU can repeat).
    pub parts: Vec<String>,
    /// Skill names the plan uses.
    pub skills: BTreeSet<String>,
    /// The plan's actions in order, without tool changes (the duration model adds those per cell).
    pub plan: Vec<PlanStep>,
}

impl KitDesign {
    /// SKU → how many one kit consumes, tray included.
    pub fn needs(&self) -> BTreeMap<&str, u32> {
        let mut needs = BTreeMap::new();
        for sku in std::iter::once(&self.tray_sku).chain(&self.parts) {
            *needs.entry(sku.as_str()).or_insert(0) += 1;
        }
        needs
    }

    /// Sum of the plan's nominal durations.
    pub fn nominal_secs(&self) -> f64 {
        self.plan.iter().map(|s| s.nominal_secs).sum()
    }

    /// The SKUs in the order the arm handles them: tray first, then parts as listed.
    pub fn handling_order(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.tray_sku.as_str()).chain(self.parts.iter().map(String::as_str))
    }
}
