//! The planning view of a workstation: each object with its PDDL type and what it is located in.
//!
//! NIST evaluated predicates on the PrimaryLocation references of the instance files (see
//! `sql2pddl/mapping.txt`), not on geometry: the files' poses do not satisfy the RCC-8 sets.
//! The problem generator does the same.

use std::collections::BTreeMap;

use crate::workstation::{KitDesign, ObjectClass, StockKeepingUnit, Workstation};

/// One object as the planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanObject {
    /// Name.
    pub name: String,
    /// Ontology class.
    pub class: ObjectClass,
    /// The object its primary location refers to; `None` for objects not placed yet.
    pub located_in: Option<String>,
    /// SKU name.
    pub sku: Option<String>,
    /// Scalar properties (`Capacity`, `DesignName`, ...).
    pub properties: BTreeMap<String, String>,
}

/// Objects, SKUs and kit designs to evaluate predicates and functions on.
#[derive(Debug, Clone, Default)]
pub struct World {
    /// Objects by name.
    pub objects: BTreeMap<String, PlanObject>,
    /// SKUs by name.
    pub skus: BTreeMap<String, StockKeepingUnit>,
    /// Kit designs by name.
    pub designs: BTreeMap<String, KitDesign>,
}

impl World {
    /// The world of one workstation, its root excluded (it is no planning object).
    pub fn of(ws: &Workstation) -> World {
        let objects = ws
            .objects
            .values()
            .filter(|o| o.name != ws.name)
            .map(|o| {
                let obj = PlanObject {
                    name: o.name.clone(),
                    class: o.class.clone(),
                    located_in: o.primary.as_ref().map(|p| p.ref_object.clone()),
                    sku: o.sku.clone(),
                    properties: o.properties.clone(),
                };
                (o.name.clone(), obj)
            })
            .collect();
        World {
            objects,
            skus: ws.skus.clone(),
            designs: ws.kit_designs.clone(),
        }
    }

    /// Objects located directly in `container`.
    pub fn contents<'a>(&'a self, container: &'a str) -> impl Iterator<Item = &'a PlanObject> + 'a {
        self.objects
            .values()
            .filter(move |o| o.located_in.as_deref() == Some(container))
    }

    /// The class of an object by name.
    pub fn class(&self, name: &str) -> Option<&ObjectClass> {
        self.objects.get(name).map(|o| &o.class)
    }

    /// The kit design an object (a kit, or a box of kits) is built to.
    pub fn design_of(&self, obj: &PlanObject) -> Option<&KitDesign> {
        ["DesignName", "KitDesignName"]
            .iter()
            .find_map(|k| obj.properties.get(*k))
            .and_then(|d| self.designs.get(d))
    }
}
