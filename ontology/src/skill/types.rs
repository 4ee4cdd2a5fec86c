//! The ontology classes a skill parameter may name, and the rule of section 2: every parameter
//! type derives from `SolidObject` or `SystemConstant`.

use std::collections::HashMap;

/// The root of every physical object.
pub const SOLID_OBJECT: &str = "SolidObject";
/// The root of every named system memory location.
pub const SYSTEM_CONSTANT: &str = "SystemConstant";

/// The SolidObject classes of kittingWorkstation.xsd, each with its parent.
///
/// `StockKeepingUnit` and `Slot` are DataThings in that schema. kitfleet roots them under
/// SolidObject because the paper (Figures 8 and 10) and NIST's PDDL use them as parameter types:
/// a SKU stands for the class of solid objects it describes, a slot for the region of a kit
/// tray that a part fills.
pub const ONTOLOGY_CLASSES: &[(&str, &str)] = &[
    ("NoSkuObject", SOLID_OBJECT),
    ("SkuObject", SOLID_OBJECT),
    ("KittingWorkstation", "NoSkuObject"),
    ("WorkTable", "NoSkuObject"),
    ("Robot", "NoSkuObject"),
    ("Human", "NoSkuObject"),
    ("EndEffector", "NoSkuObject"),
    ("GripperEffector", "EndEffector"),
    ("VacuumEffector", "EndEffector"),
    ("VacuumEffectorSingleCup", "VacuumEffector"),
    ("VacuumEffectorMultiCup", "VacuumEffector"),
    ("EndEffectorHolder", "NoSkuObject"),
    ("EndEffectorChangingStation", "NoSkuObject"),
    ("Kit", "NoSkuObject"),
    ("LargeBoxWithKits", "NoSkuObject"),
    ("LargeBoxWithEmptyKitTrays", "NoSkuObject"),
    ("MechanicalComponent", "NoSkuObject"),
    ("Part", "SkuObject"),
    ("KitTray", "SkuObject"),
    ("LargeContainer", "SkuObject"),
    ("PartsVessel", "SkuObject"),
    ("PartsTray", "PartsVessel"),
    ("PartsBin", "PartsVessel"),
    ("StockKeepingUnit", SOLID_OBJECT),
    ("Slot", SOLID_OBJECT),
];

/// The DataThing classes of kittingWorkstation.xsd that skills might reach for: known, so that
/// naming one as a parameter type is reported as "not a SolidObject", not as "undefined".
pub const DATA_THING_CLASSES: &[&str] = &[
    "KitDesign",
    "PartRefAndPose",
    "Point",
    "Vector",
    "PhysicalLocation",
    "PoseLocation",
    "ShapeDesign",
];

/// The root of NIST's non-physical classes; not a parameter type.
pub const DATA_THING: &str = "DataThing";

/// Types by name with their parents: the ontology classes plus those documents declare.
#[derive(Debug, Clone, Default)]
pub struct TypeTree {
    parents: HashMap<String, Option<String>>,
}

impl TypeTree {
    /// The ontology classes and the two roots.
    pub fn ontology() -> Self {
        let mut parents: HashMap<String, Option<String>> = ONTOLOGY_CLASSES
            .iter()
            .map(|(c, p)| (c.to_string(), Some(p.to_string())))
            .collect();
        for c in DATA_THING_CLASSES {
            parents.insert(c.to_string(), Some(DATA_THING.into()));
        }
        parents.insert(DATA_THING.into(), None);
        parents.insert(SOLID_OBJECT.into(), None);
        parents.insert(SYSTEM_CONSTANT.into(), None);
        TypeTree { parents }
    }

    /// Add a declared type; its parent is checked by `root`.
    pub fn declare(&mut self, name: &str, parent: &str) {
        self.parents.insert(name.into(), Some(parent.into()));
    }

    /// Whether the name is a known type.
    pub fn contains(&self, name: &str) -> bool {
        self.parents.contains_key(name)
    }

    /// The parent of a type, if it has one.
    pub fn parent(&self, name: &str) -> Option<&str> {
        self.parents.get(name).and_then(|p| p.as_deref())
    }

    /// The chain from `name` up to its root, `name` first; `None` when a link is unknown or
    /// the chain loops.
    pub fn ancestry(&self, name: &str) -> Option<Vec<&str>> {
        let mut chain = vec![self.parents.get_key_value(name)?.0.as_str()];
        while let Some(p) = self.parent(chain[chain.len() - 1]) {
            let (p, _) = self.parents.get_key_value(p)?;
            if chain.contains(&p.as_str()) {
                return None;
            }
            chain.push(p);
        }
        Some(chain)
    }

    /// Whether `name` derives from SolidObject or SystemConstant (or is one of them).
    pub fn is_parameter_type(&self, name: &str) -> bool {
        self.ancestry(name)
            .and_then(|c| c.last().copied())
            .is_some_and(|root| root == SOLID_OBJECT || root == SYSTEM_CONSTANT)
    }

    /// Whether `sub` is `sup` or derives from it.
    pub fn is_a(&self, sub: &str, sup: &str) -> bool {
        self.ancestry(sub).is_some_and(|c| c.contains(&sup))
    }
}
