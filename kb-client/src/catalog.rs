//! [`Catalog`]: the ontology's current documents, parsed and indexed.
//!
//! A workstation holding a finished `Kit` of a design is that design's goal (as NIST's
//! `kittingInstancesGoal1.xml` is for `kit_design_a2b1c1`); any other workstation is a model a
//! cell starts from, found by the cell ids bound to it.

use std::collections::BTreeMap;
use std::sync::Arc;

use ontology::workstation::{self, ObjectClass, Workstation};
use wire::msg;

/// Why a set of documents is not a catalog.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CatalogError {
    /// A document's XML does not load as a workstation.
    #[error("workstation {name} does not load: {reason}")]
    Load {
        /// The document's name.
        name: String,
        /// The loader's error.
        reason: String,
    },
    /// One cell is bound to two documents.
    #[error("cell {cell} is bound to both {first} and {second}")]
    CellTwice {
        /// The cell.
        cell: String,
        /// One document.
        first: String,
        /// The other.
        second: String,
    },
}

/// The current ontology documents, parsed; see the module doc.
#[derive(Debug, Clone, Default)]
pub struct Catalog {
    /// Every document by name, as kb-store serves it (with its XML).
    pub documents: BTreeMap<String, Arc<msg::OntologyDocument>>,
    /// Every document's workstation, by document name.
    pub workstations: BTreeMap<String, Arc<Workstation>>,
    /// Kit design → the name of its goal document (the first by name when goals of several
    /// stations define it).
    pub designs: BTreeMap<String, String>,
    /// Kit design → every goal document defining it, one per station.
    pub design_goals: BTreeMap<String, Vec<String>>,
    /// Cell id → the name of the workstation document it runs.
    pub cells: BTreeMap<String, String>,
}

/// The kit designs `ws` is the goal of: those it holds a finished kit of.
pub fn defined_designs(ws: &Workstation) -> Vec<String> {
    ws.kit_designs
        .keys()
        .filter(|d| has_kit_of(ws, d))
        .cloned()
        .collect()
}

/// Whether `ws` holds a finished kit of `design`.
pub fn has_kit_of(ws: &Workstation, design: &str) -> bool {
    ws.objects_of(&ObjectClass::Kit)
        .any(|k| k.properties.get("DesignName").is_some_and(|d| d == design))
}

/// A cell's model: its workstation document and the workstation parsed.
#[derive(Debug, Clone)]
pub struct CellModel {
    /// The document (its `xml` is the cell's workstation file).
    pub document: Arc<msg::OntologyDocument>,
    /// The workstation.
    pub workstation: Arc<Workstation>,
}

impl Catalog {
    /// Index `docs`; workstations already parsed in `previous` (same name and content hash)
    /// are shared, not parsed again.
    pub fn build(
        docs: impl IntoIterator<Item = Arc<msg::OntologyDocument>>,
        previous: Option<&Catalog>,
    ) -> Result<Catalog, CatalogError> {
        let parsed = |doc: &msg::OntologyDocument| {
            previous
                .and_then(|p| {
                    let same = p.documents.get(&doc.name)?.content_hash == doc.content_hash;
                    same.then(|| p.workstations.get(&doc.name).cloned())?
                })
                .map_or_else(|| load(doc).map(Arc::new), Ok)
        };
        let mut catalog = Catalog::default();
        for doc in docs {
            let ws = parsed(&doc)?;
            catalog.add(doc, ws)?;
        }
        Ok(catalog)
    }

    /// Add one document, parsed, refusing a cell bound twice.
    pub fn add(
        &mut self,
        doc: Arc<msg::OntologyDocument>,
        ws: Arc<Workstation>,
    ) -> Result<(), CatalogError> {
        // Several goals may define one design (NIST's Goal2 and Grasp both hold a3b6c4): the
        // first by name serves, as the plan library always chose.
        for design in defined_designs(&ws) {
            let goals = self.design_goals.entry(design.clone()).or_default();
            goals.push(doc.name.clone());
            self.designs
                .entry(design)
                .or_insert_with(|| doc.name.clone());
        }
        for cell in &doc.cells {
            if let Some(first) = self.cells.insert(cell.clone(), doc.name.clone()) {
                return Err(CatalogError::CellTwice {
                    cell: cell.clone(),
                    first,
                    second: doc.name.clone(),
                });
            }
        }
        self.workstations.insert(doc.name.clone(), ws);
        self.documents.insert(doc.name.clone(), doc);
        Ok(())
    }

    /// The goal workstation of `design`.
    pub fn goal(&self, design: &str) -> Option<&Arc<Workstation>> {
        self.workstations.get(self.designs.get(design)?)
    }

    /// The goal of `design` at `station` (the workstation's name), else its first goal.
    pub fn goal_at(&self, design: &str, station: &str) -> Option<&Arc<Workstation>> {
        self.design_goals
            .get(design)?
            .iter()
            .filter_map(|g| self.workstations.get(g))
            .find(|w| w.name == station)
            .or_else(|| self.goal(design))
    }

    /// Every kit design with its goal workstation at `station` where there is one (what a
    /// cell of that station builds against).
    pub fn goals_at(&self, station: &str) -> BTreeMap<String, Workstation> {
        self.designs
            .keys()
            .filter_map(|d| Some((d.clone(), (**self.goal_at(d, station)?).clone())))
            .collect()
    }

    /// The workstation bound to `cell`.
    pub fn cell_model(&self, cell: &str) -> Option<CellModel> {
        let name = self.cells.get(cell)?;
        Some(CellModel {
            document: Arc::clone(self.documents.get(name)?),
            workstation: Arc::clone(self.workstations.get(name)?),
        })
    }
}

/// Parse one document's workstation.
fn load(doc: &msg::OntologyDocument) -> Result<Workstation, CatalogError> {
    workstation::load_str(&doc.name, &doc.xml).map_err(|e| CatalogError::Load {
        name: doc.name.clone(),
        reason: e.to_string(),
    })
}
