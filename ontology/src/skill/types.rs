//! The ontology classes a skill parameter may name, and the rule of section 2: every parameter
//! type derives from `SolidObject` or `SystemConstant`.

use super::NameMap;
use std::sync::OnceLock;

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
///
/// Each type's chain up to its root is resolved once, on the first query after the last
/// `declare`, so `is_a` and `is_parameter_type` are a hash lookup and a short scan.
#[derive(Debug, Clone, Default)]
pub struct TypeTree {
    /// Name to index into `names` and `parents`.
    ids: NameMap<String, usize>,
    names: Vec<String>,
    /// Each type's declared parent, which need not be known.
    parents: Vec<Option<String>>,
    /// Cleared by `declare`.
    resolved: OnceLock<Resolved>,
}

/// Every type's chain up to its root.
#[derive(Debug, Clone)]
struct Resolved {
    /// `name` first, then its ancestors; `None` when a link is unknown or the chain loops.
    chains: Vec<Option<Box<[usize]>>>,
    /// Whether the chain ends at SolidObject or SystemConstant.
    parameter: Vec<bool>,
}

impl TypeTree {
    /// The ontology classes and the two roots.
    pub fn ontology() -> Self {
        // Every set a cell builds starts from it: built once, then copied.
        static BASE: std::sync::LazyLock<TypeTree> =
            std::sync::LazyLock::new(TypeTree::build_ontology);
        BASE.clone()
    }

    fn build_ontology() -> Self {
        let mut tree = TypeTree::default();
        for (c, p) in ONTOLOGY_CLASSES {
            tree.insert(c, Some(p));
        }
        for c in DATA_THING_CLASSES {
            tree.insert(c, Some(DATA_THING));
        }
        tree.insert(DATA_THING, None);
        tree.insert(SOLID_OBJECT, None);
        tree.insert(SYSTEM_CONSTANT, None);
        tree
    }

    /// Set a type's parent, adding the type if it is new.
    fn insert(&mut self, name: &str, parent: Option<&str>) {
        self.resolved = OnceLock::new();
        let parent = parent.map(str::to_string);
        match self.ids.get(name) {
            Some(&id) => self.parents[id] = parent,
            None => {
                self.ids.insert(name.to_string(), self.names.len());
                self.names.push(name.to_string());
                self.parents.push(parent);
            }
        }
    }

    /// Add a declared type; its parent is checked by `root`.
    pub fn declare(&mut self, name: &str, parent: &str) {
        self.insert(name, Some(parent));
    }

    /// Whether the name is a known type.
    pub fn contains(&self, name: &str) -> bool {
        self.ids.contains_key(name)
    }

    /// The parent of a type, if it has one.
    pub fn parent(&self, name: &str) -> Option<&str> {
        self.parents[*self.ids.get(name)?].as_deref()
    }

    fn resolved(&self) -> &Resolved {
        self.resolved.get_or_init(|| {
            let chains: Vec<Option<Box<[usize]>>> =
                (0..self.names.len()).map(|id| self.chain(id)).collect();
            let parameter = chains
                .iter()
                .map(|c| {
                    c.as_ref().and_then(|c| c.last()).is_some_and(|&root| {
                        let root = self.names[root].as_str();
                        root == SOLID_OBJECT || root == SYSTEM_CONSTANT
                    })
                })
                .collect();
            Resolved { chains, parameter }
        })
    }

    /// The chain from `id` up to its root, `id` first; `None` when a link is unknown or the
    /// chain loops.
    fn chain(&self, id: usize) -> Option<Box<[usize]>> {
        let mut chain = vec![id];
        while let Some(p) = self.parents[chain[chain.len() - 1]].as_deref() {
            let p = *self.ids.get(p)?;
            if chain.contains(&p) {
                return None;
            }
            chain.push(p);
        }
        Some(chain.into_boxed_slice())
    }

    /// The chain from `name` up to its root, `name` first; `None` when a link is unknown or
    /// the chain loops.
    pub fn ancestry(&self, name: &str) -> Option<Vec<&str>> {
        let id = *self.ids.get(name)?;
        let chain = self.resolved().chains[id].as_deref()?;
        Some(chain.iter().map(|&a| self.names[a].as_str()).collect())
    }

    /// Whether `name` derives from SolidObject or SystemConstant (or is one of them).
    pub fn is_parameter_type(&self, name: &str) -> bool {
        self.ids
            .get(name)
            .is_some_and(|&id| self.resolved().parameter[id])
    }

    /// Whether `sub` is `sup` or derives from it.
    pub fn is_a(&self, sub: &str, sup: &str) -> bool {
        let (Some(&sub), Some(&sup)) = (self.ids.get(sub), self.ids.get(sup)) else {
            return false;
        };
        self.resolved().chains[sub]
            .as_deref()
            .is_some_and(|c| c.contains(&sup))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walk `TypeTree` did before chains were resolved once.
    fn walk<'t>(t: &'t TypeTree, name: &str) -> Option<Vec<&'t str>> {
        let key = |n: &str| t.ids.get_key_value(n).map(|(k, _)| k.as_str());
        let mut chain = vec![key(name)?];
        while let Some(p) = t.parent(chain[chain.len() - 1]) {
            let p = key(p)?;
            if chain.contains(&p) {
                return None;
            }
            chain.push(p);
        }
        Some(chain)
    }

    #[test]
    fn resolved_chains_match_a_fresh_walk() {
        let mut t = TypeTree::ontology();
        let probe = |t: &TypeTree| {
            let mut names: Vec<&str> = t.names.iter().map(String::as_str).collect();
            names.extend(["Nowhere", "", "DataThing"]);
            for a in &names {
                let chain = walk(t, a);
                assert_eq!(t.ancestry(a), chain, "{a}");
                let root = chain.as_ref().and_then(|c| c.last().copied());
                assert_eq!(
                    t.is_parameter_type(a),
                    root.is_some_and(|r| r == SOLID_OBJECT || r == SYSTEM_CONSTANT),
                    "{a}"
                );
                for b in &names {
                    let want = chain.as_ref().is_some_and(|c| c.contains(b));
                    assert_eq!(t.is_a(a, b), want, "{a} {b}");
                }
            }
        };
        probe(&t);
        t.declare("Gizmo", "Part");
        t.declare("Widget", "Gizmo");
        t.declare("Orphan", "Missing");
        t.declare("OrphanChild", "Orphan");
        t.declare("Selfish", "Selfish");
        t.declare("LoopA", "LoopB");
        t.declare("LoopB", "LoopA");
        t.declare("IntoLoop", "LoopA");
        t.declare("Flag", SYSTEM_CONSTANT);
        t.declare("Datum", "Point");
        probe(&t);
        assert!(t.is_a("Widget", SOLID_OBJECT) && !t.is_a("Gizmo", "Widget"));
        // A later declaration is seen by queries after it.
        t.declare("Missing", "Kit");
        t.declare("Gizmo", "KitTray");
        probe(&t);
        assert!(t.is_parameter_type("OrphanChild"));
        assert!(t.is_a("Widget", "KitTray") && !t.is_a("Widget", "Part"));
    }
}
