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
///
/// Both spellings are known: the NIST PDDL plans' (`take-kit-tray`, `put-part`) and the shipped
/// skill set's (`take-kitTray`, `place-part`, see [`NIST_PLAN_SKILLS`]).
pub fn nominal_secs(action: &str) -> f64 {
    match action {
        "look-for-part" | "look-for-kit-tray" | "look-for-slot" | "inspect-part" => 1.0,
        a if a.starts_with("look-for-") => 1.0,
        "take-kit-tray" | "put-kit-tray" | "take-kitTray" | "place-kitTray" => 6.0,
        "take-kit" | "put-kit" | "place-kit" => 6.0,
        "take-part" | "put-part" | "place-part" => 4.0,
        "create-kit" => 0.5,
        "init-robot" => 2.0,
        // Tool changes are counted per cell by the duration model, not taken from the plan.
        "attach-endeffector" | "remove-endeffector" | "attach-endEffector"
        | "detach-endEffector" => 0.0,
        _ => 4.0,
    }
}

/// The shipped NIST core actions a kit's plan uses (`ontology/skills/robot-actions.xml` and
/// `vision-actions.xml`): what the planner puts in a plan for a NIST goal workstation, e.g.
/// a2b1c1's 35 actions use exactly these. Pushed extras such as `inspect-part` are not needed.
pub const NIST_PLAN_SKILLS: [&str; 17] = [
    "init-robot",
    "look-for-workTable",
    "look-for-kitTray-holder",
    "look-for-kitTray",
    "look-for-endEffector-holder",
    "look-for-endEffector",
    "attach-endEffector",
    "detach-endEffector",
    "take-kitTray",
    "place-kitTray",
    "create-kit",
    "look-for-slot",
    "look-for-part",
    "take-part",
    "place-part",
    "take-kit",
    "place-kit",
];

/// A workstation file's kit design that cannot be turned into a [`KitDesign`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// The workstation has no design of that name.
    #[error("workstation {workstation} has no kit design {design:?}; it has: {}", known.join(", "))]
    UnknownDesign {
        /// The workstation's name (or file).
        workstation: String,
        /// The name asked for.
        design: String,
        /// The designs it has.
        known: Vec<String>,
    },
    /// A workstation file that does not load.
    #[error("{file}: {reason}")]
    Workstation {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// The same design name in two files.
    #[error("kit design {design:?} is defined in both {first} and {second}")]
    Duplicate {
        /// The design.
        design: String,
        /// The first file.
        first: String,
        /// The second file.
        second: String,
    },
    /// A file without any kit design.
    #[error(
        "{file}: no kit design in it (give a goal workstation, e.g. kittingInstancesGoal1.xml)"
    )]
    NoDesign {
        /// The file.
        file: String,
    },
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
    /// The design `design` of a NIST workstation (a goal file names its kit designs): the tray
    /// SKU is its `KitTraySkuName`, the parts the `SkuName` of each `PartRefAndPose`, the skills
    /// [`NIST_PLAN_SKILLS`], and the plan the canonical sequence the shipped skills run for it:
    /// find the table and a tray, take and place the tray, create the kit, then for each part
    /// look for its slot and the part, take it and place it, and finally take and place the kit.
    /// Tool changes are left to the duration model.
    pub fn from_workstation(
        ws: &ontology::workstation::Workstation,
        design: &str,
    ) -> Result<KitDesign, DesignError> {
        let Some(d) = ws.kit_designs.get(design) else {
            return Err(DesignError::UnknownDesign {
                workstation: ws.name.clone(),
                design: design.to_string(),
                known: ws.kit_designs.keys().cloned().collect(),
            });
        };
        let parts: Vec<String> = d.parts.iter().map(|p| p.sku.clone()).collect();
        let mut plan: Vec<PlanStep> = [
            "init-robot",
            "look-for-workTable",
            "look-for-kitTray-holder",
            "look-for-kitTray",
            "take-kitTray",
            "place-kitTray",
            "create-kit",
        ]
        .map(PlanStep::of)
        .to_vec();
        for _ in &parts {
            for a in ["look-for-slot", "look-for-part", "take-part", "place-part"] {
                plan.push(PlanStep::of(a));
            }
        }
        plan.push(PlanStep::of("take-kit"));
        plan.push(PlanStep::of("place-kit"));
        Ok(KitDesign {
            name: d.name.clone(),
            tray_sku: d.kit_tray_sku.clone(),
            parts,
            skills: NIST_PLAN_SKILLS.iter().map(|s| s.to_string()).collect(),
            plan,
        })
    }

    /// Every kit design of a workstation, in name order.
    pub fn all_from_workstation(ws: &ontology::workstation::Workstation) -> Vec<KitDesign> {
        ws.kit_designs
            .keys()
            .filter_map(|name| KitDesign::from_workstation(ws, name).ok())
            .collect()
    }

    /// Every kit design of the workstation files (NIST goal files), refusing a file with none
    /// and a design defined twice.
    pub fn from_files(
        files: &[impl AsRef<std::path::Path>],
    ) -> Result<Vec<KitDesign>, DesignError> {
        let mut out: Vec<(KitDesign, String)> = Vec::new();
        for file in files {
            let path = file.as_ref();
            let label = path.display().to_string();
            let ws =
                ontology::workstation::load_file(path).map_err(|e| DesignError::Workstation {
                    file: label.clone(),
                    reason: e.to_string(),
                })?;
            let designs = KitDesign::all_from_workstation(&ws);
            if designs.is_empty() {
                return Err(DesignError::NoDesign { file: label });
            }
            for design in designs {
                if let Some((_, first)) = out.iter().find(|(d, _)| d.name == design.name) {
                    return Err(DesignError::Duplicate {
                        design: design.name,
                        first: first.clone(),
                        second: label,
                    });
                }
                out.push((design, label.clone()));
            }
        }
        Ok(out.into_iter().map(|(d, _)| d).collect())
    }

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
