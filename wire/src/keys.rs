//! The fleet's key-expression scheme, in one place: every service builds and parses keys here.
//!
//! Everything lives under `kitfleet/<fleet>/`:
//!
//! | key | what |
//! | --- | --- |
//! | `kb/skills/<name>` | a skill document (`SkillDocument`), current version |
//! | `kb/ontology/workstations/<name>` | a workstation model or kit design's goal (`OntologyDocument`), current version; queryable too (`?version=N`) |
//! | `kb/ontology/push` | queryable: `OntologyPush` -> `OntologyPushReply` |
//! | `kb/ontology/<path>` | other ontology items (reserved) |
//! | `kb/plans/<kit-design>` | queryable: `PlanRequest` -> `PlanReply` |
//! | `kb/push` | queryable: `SkillPush` -> `SkillPushReply` |
//! | `cells/<cell>/status` | `CellStatus` |
//! | `cells/<cell>/events` | `BuildKitEvent` |
//! | `cells/<cell>/orders` | `KitAssignment` from the orchestrator |
//! | `cells/<cell>/acks` | `SkillApplied` |
//! | `cells/<cell>/vision` | queryable: `VisionQuery` -> `VisionReply` |
//! | `orchestrator/orders` | queryable: `OrderSubmit` -> `OrderSubmitReply` |
//! | `orchestrator/kits` | queryable: `OrderQuery` -> `OrderListing` |
//! | `orchestrator/cells` | queryable: -> `CellHealthListing` |
//! | `orchestrator/cells/<cell>/reset` | queryable: -> `CellResetReply` (close the cell's breaker) |
//! | `alive/cell/<cell>`, `alive/kb`, `alive/orchestrator` | liveliness tokens |

use std::fmt;

/// The first chunk of every kitfleet key.
pub const ROOT: &str = "kitfleet";

/// A name that cannot be used as a key chunk, or a key that is not one of the fleet's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// A fleet, cell, skill or design name that would not be a single literal key chunk.
    #[error("invalid {kind} name {name:?}: {why}")]
    InvalidName {
        /// What the name names ("fleet", "cell", "skill", ...).
        kind: &'static str,
        /// The rejected name.
        name: String,
        /// Which rule it broke.
        why: &'static str,
    },
    /// A received key that is not under this fleet or has no known shape.
    #[error("key {key:?} is not a kitfleet key of fleet {fleet:?}")]
    Unrecognized {
        /// The received key.
        key: String,
        /// The fleet the parser expected.
        fleet: String,
    },
}

/// Check that `name` is one literal key chunk, so that a key built from it matches exactly
/// what was meant and wildcard subscriptions (`cells/*/status`) see it.
pub fn validate_name(kind: &'static str, name: &str) -> Result<(), KeyError> {
    let why = if name.is_empty() {
        Some("it is empty")
    } else if name.contains('/') {
        Some("it contains '/'")
    } else if name.contains(['*', '$', '#', '?']) {
        Some("it contains one of '*', '$', '#', '?'")
    } else if name.starts_with('@') {
        // Zenoh treats chunks starting with '@' as verbatim: `*` and `**` never match them.
        Some("it starts with '@'")
    } else if name.chars().any(char::is_whitespace) {
        Some("it contains whitespace")
    } else {
        None
    };
    match why {
        Some(why) => Err(KeyError::InvalidName {
            kind,
            name: name.to_string(),
            why,
        }),
        None => Ok(()),
    }
}

/// A key received from Zenoh, parsed into what it addresses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FleetKey {
    /// `kb/skills/<name>`.
    Skill(String),
    /// `kb/ontology/workstations/<name>`.
    OntologyWorkstation(String),
    /// `kb/ontology/push`.
    OntologyPush,
    /// `kb/ontology/<path>`, the path after `kb/ontology/` (any other path).
    Ontology(String),
    /// `kb/plans/<kit-design>`.
    Plan(String),
    /// `kb/push`.
    Push,
    /// `cells/<cell>/status`.
    CellStatus(String),
    /// `cells/<cell>/events`.
    CellEvents(String),
    /// `cells/<cell>/orders`.
    CellOrders(String),
    /// `cells/<cell>/acks`.
    CellAcks(String),
    /// `cells/<cell>/vision`.
    CellVision(String),
    /// `cells/<cell>/kits`.
    CellKits(String),
    /// `cells/<cell>/supply`.
    CellSupply(String),
    /// `orchestrator/orders`.
    OrchestratorOrders,
    /// `orchestrator/kits`.
    OrchestratorKits,
    /// `orchestrator/cells`.
    OrchestratorCells,
    /// `orchestrator/cells/<cell>/reset`.
    OrchestratorCellReset(String),
    /// `alive/cell/<cell>`.
    AliveCell(String),
    /// `alive/kb`.
    AliveKb,
    /// `alive/orchestrator`.
    AliveOrchestrator,
}

impl FleetKey {
    /// The cell this key belongs to, for the per-cell keys and cell liveliness tokens.
    pub fn cell(&self) -> Option<&str> {
        match self {
            FleetKey::CellStatus(c)
            | FleetKey::CellEvents(c)
            | FleetKey::CellOrders(c)
            | FleetKey::CellAcks(c)
            | FleetKey::CellVision(c)
            | FleetKey::CellKits(c)
            | FleetKey::CellSupply(c)
            | FleetKey::OrchestratorCellReset(c)
            | FleetKey::AliveCell(c) => Some(c),
            _ => None,
        }
    }
}

/// Builds and parses the keys of one fleet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FleetKeys {
    fleet: String,
    prefix: String,
}

impl fmt::Display for FleetKeys {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.prefix)
    }
}

impl FleetKeys {
    /// The keys of fleet `fleet`; the name must be a single literal chunk.
    pub fn new(fleet: &str) -> Result<Self, KeyError> {
        validate_name("fleet", fleet)?;
        Ok(FleetKeys {
            fleet: fleet.to_string(),
            prefix: format!("{ROOT}/{fleet}"),
        })
    }

    /// The fleet's name.
    pub fn fleet(&self) -> &str {
        &self.fleet
    }

    /// `kitfleet/<fleet>`: every key of the fleet starts with it.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    fn key(&self, rest: &str) -> String {
        format!("{}/{rest}", self.prefix)
    }

    /// `kitfleet/<fleet>/**`: everything the fleet says, for `kitfleet watch`-style listeners.
    pub fn all(&self) -> String {
        self.key("**")
    }

    /// `kb/skills/<name>`: one skill's current document.
    pub fn skill(&self, name: &str) -> Result<String, KeyError> {
        validate_name("skill", name)?;
        Ok(self.key(&format!("kb/skills/{name}")))
    }

    /// `kb/skills/**`: every skill, for subscribers and the late-joiner query.
    pub fn skills_all(&self) -> String {
        self.key("kb/skills/**")
    }

    /// `kb/ontology/<path>`: one ontology item; `path` may have several `/`-separated chunks,
    /// each a valid name (e.g. `designs/kit-a`).
    pub fn ontology(&self, path: &str) -> Result<String, KeyError> {
        for chunk in path.split('/') {
            validate_name("ontology path", chunk)?;
        }
        Ok(self.key(&format!("kb/ontology/{path}")))
    }

    /// `kb/ontology/**`: the whole ontology.
    pub fn ontology_all(&self) -> String {
        self.key("kb/ontology/**")
    }

    /// `kb/ontology/workstations/<name>`: one workstation document's current version.
    pub fn ontology_workstation(&self, name: &str) -> Result<String, KeyError> {
        validate_name("workstation", name)?;
        Ok(self.key(&format!("kb/ontology/workstations/{name}")))
    }

    /// `kb/ontology/workstations/*`: every workstation document, for the feed and its query.
    pub fn ontology_workstations(&self) -> String {
        self.key("kb/ontology/workstations/*")
    }

    /// `kb/ontology/push`: the queryable operators push workstation files to.
    pub fn ontology_push(&self) -> String {
        self.key("kb/ontology/push")
    }

    /// `kb/plans/<kit-design>`: the planning queryable for one design.
    pub fn plan(&self, kit_design: &str) -> Result<String, KeyError> {
        validate_name("kit design", kit_design)?;
        Ok(self.key(&format!("kb/plans/{kit_design}")))
    }

    /// `kb/plans/*`: what kb-store declares its planning queryable on.
    pub fn plans_all(&self) -> String {
        self.key("kb/plans/*")
    }

    /// `kb/push`: the queryable operators push skills to, so the reply carries the verdict.
    pub fn push(&self) -> String {
        self.key("kb/push")
    }

    fn cell_key(&self, cell: &str, leaf: &str) -> Result<String, KeyError> {
        validate_name("cell", cell)?;
        Ok(self.key(&format!("cells/{cell}/{leaf}")))
    }

    fn cells_all(&self, leaf: &str) -> String {
        self.key(&format!("cells/*/{leaf}"))
    }

    /// `cells/<cell>/status`.
    pub fn cell_status(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "status")
    }

    /// `cells/*/status`: every cell's status.
    pub fn cells_status(&self) -> String {
        self.cells_all("status")
    }

    /// `cells/<cell>/events`.
    pub fn cell_events(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "events")
    }

    /// `cells/*/events`: every cell's BuildKit events.
    pub fn cells_events(&self) -> String {
        self.cells_all("events")
    }

    /// `cells/<cell>/orders`: kit assignments for one cell.
    pub fn cell_orders(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "orders")
    }

    /// `cells/*/orders`: every assignment, for observers.
    pub fn cells_orders(&self) -> String {
        self.cells_all("orders")
    }

    /// `cells/<cell>/acks`: skill-applied acknowledgements of one cell.
    pub fn cell_acks(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "acks")
    }

    /// `cells/*/acks`: every cell's acknowledgements, for `skill push` and the rollout bench.
    pub fn cells_acks(&self) -> String {
        self.cells_all("acks")
    }

    /// `cells/<cell>/vision`: the queryable of the cell's vision system.
    pub fn cell_vision(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "vision")
    }

    /// `cells/<cell>/kits`: the cell's reports on the kits it was assigned (`KitState`).
    pub fn cell_kits(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "kits")
    }

    /// `cells/*/kits`: every cell's kit reports, for the orchestrator.
    pub fn cells_kits(&self) -> String {
        self.cells_all("kits")
    }

    /// `cells/<cell>/supply`: the queryable of the cell's material flow (ship a finished kit,
    /// restock, count stock).
    pub fn cell_supply(&self, cell: &str) -> Result<String, KeyError> {
        self.cell_key(cell, "supply")
    }

    /// `orchestrator/orders`: the queryable that takes an order and answers its id.
    pub fn orchestrator_orders(&self) -> String {
        self.key("orchestrator/orders")
    }

    /// `orchestrator/kits`: the queryable that lists orders and the state of each kit.
    pub fn orchestrator_kits(&self) -> String {
        self.key("orchestrator/kits")
    }

    /// `orchestrator/cells`: the queryable that lists the cells with their circuit breakers.
    pub fn orchestrator_cells(&self) -> String {
        self.key("orchestrator/cells")
    }

    /// `orchestrator/cells/<cell>/reset`: the queryable that closes one cell's breaker.
    pub fn orchestrator_cell_reset(&self, cell: &str) -> Result<String, KeyError> {
        validate_name("cell", cell)?;
        Ok(self.key(&format!("orchestrator/cells/{cell}/reset")))
    }

    /// `orchestrator/cells/*/reset`: what the orchestrator declares its reset queryable on.
    pub fn orchestrator_cell_resets(&self) -> String {
        self.key("orchestrator/cells/*/reset")
    }

    /// `alive/cell/<cell>`: a cell agent's liveliness token.
    pub fn alive_cell(&self, cell: &str) -> Result<String, KeyError> {
        validate_name("cell", cell)?;
        Ok(self.key(&format!("alive/cell/{cell}")))
    }

    /// `alive/cell/*`: every cell agent's token.
    pub fn alive_cells(&self) -> String {
        self.key("alive/cell/*")
    }

    /// `alive/kb`: kb-store's liveliness token.
    pub fn alive_kb(&self) -> String {
        self.key("alive/kb")
    }

    /// `alive/orchestrator`: the orchestrator's liveliness token.
    pub fn alive_orchestrator(&self) -> String {
        self.key("alive/orchestrator")
    }

    /// `alive/**`: every liveliness token of the fleet.
    pub fn alive_all(&self) -> String {
        self.key("alive/**")
    }

    /// Parse a key received from Zenoh (a sample's or query's key expression).
    pub fn parse(&self, key: &str) -> Result<FleetKey, KeyError> {
        self.try_parse(key).ok_or_else(|| KeyError::Unrecognized {
            key: key.to_string(),
            fleet: self.fleet.clone(),
        })
    }

    fn try_parse(&self, key: &str) -> Option<FleetKey> {
        let rest = key.strip_prefix(self.prefix.as_str())?.strip_prefix('/')?;
        let chunks: Vec<&str> = rest.split('/').collect();
        let named = |name: &str, f: fn(String) -> FleetKey| {
            validate_name("", name).ok().map(|()| f(name.to_string()))
        };
        match chunks.as_slice() {
            ["kb", "skills", name] => named(name, FleetKey::Skill),
            ["kb", "ontology", "workstations", name] => named(name, FleetKey::OntologyWorkstation),
            ["kb", "ontology", "push"] => Some(FleetKey::OntologyPush),
            ["kb", "ontology", path @ ..] if !path.is_empty() => {
                let ok = path.iter().all(|c| validate_name("", c).is_ok());
                ok.then(|| FleetKey::Ontology(path.join("/")))
            }
            ["kb", "plans", design] => named(design, FleetKey::Plan),
            ["kb", "push"] => Some(FleetKey::Push),
            ["cells", cell, "status"] => named(cell, FleetKey::CellStatus),
            ["cells", cell, "events"] => named(cell, FleetKey::CellEvents),
            ["cells", cell, "orders"] => named(cell, FleetKey::CellOrders),
            ["cells", cell, "acks"] => named(cell, FleetKey::CellAcks),
            ["cells", cell, "vision"] => named(cell, FleetKey::CellVision),
            ["cells", cell, "kits"] => named(cell, FleetKey::CellKits),
            ["cells", cell, "supply"] => named(cell, FleetKey::CellSupply),
            ["orchestrator", "orders"] => Some(FleetKey::OrchestratorOrders),
            ["orchestrator", "kits"] => Some(FleetKey::OrchestratorKits),
            ["orchestrator", "cells"] => Some(FleetKey::OrchestratorCells),
            ["orchestrator", "cells", cell, "reset"] => {
                named(cell, FleetKey::OrchestratorCellReset)
            }
            ["alive", "cell", cell] => named(cell, FleetKey::AliveCell),
            ["alive", "kb"] => Some(FleetKey::AliveKb),
            ["alive", "orchestrator"] => Some(FleetKey::AliveOrchestrator),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys() -> FleetKeys {
        FleetKeys::new("f1").unwrap()
    }

    #[test]
    fn builds_every_key_under_the_fleet() {
        let k = keys();
        assert_eq!(
            k.skill("place-part").unwrap(),
            "kitfleet/f1/kb/skills/place-part"
        );
        assert_eq!(k.skills_all(), "kitfleet/f1/kb/skills/**");
        assert_eq!(k.ontology_all(), "kitfleet/f1/kb/ontology/**");
        assert_eq!(
            k.ontology("designs/kit-a").unwrap(),
            "kitfleet/f1/kb/ontology/designs/kit-a"
        );
        assert_eq!(k.plan("kit-a").unwrap(), "kitfleet/f1/kb/plans/kit-a");
        assert_eq!(k.push(), "kitfleet/f1/kb/push");
        assert_eq!(
            k.ontology_workstation("init1").unwrap(),
            "kitfleet/f1/kb/ontology/workstations/init1"
        );
        assert_eq!(
            k.ontology_workstations(),
            "kitfleet/f1/kb/ontology/workstations/*"
        );
        assert_eq!(k.ontology_push(), "kitfleet/f1/kb/ontology/push");
        assert_eq!(k.cell_status("c1").unwrap(), "kitfleet/f1/cells/c1/status");
        assert_eq!(k.cell_events("c1").unwrap(), "kitfleet/f1/cells/c1/events");
        assert_eq!(k.cell_orders("c1").unwrap(), "kitfleet/f1/cells/c1/orders");
        assert_eq!(k.cell_acks("c1").unwrap(), "kitfleet/f1/cells/c1/acks");
        assert_eq!(k.cell_vision("c1").unwrap(), "kitfleet/f1/cells/c1/vision");
        assert_eq!(k.cells_status(), "kitfleet/f1/cells/*/status");
        assert_eq!(k.orchestrator_orders(), "kitfleet/f1/orchestrator/orders");
        assert_eq!(k.alive_cell("c1").unwrap(), "kitfleet/f1/alive/cell/c1");
        assert_eq!(k.alive_kb(), "kitfleet/f1/alive/kb");
        assert_eq!(k.alive_orchestrator(), "kitfleet/f1/alive/orchestrator");
    }

    #[test]
    fn every_built_key_is_a_zenoh_key_expression() {
        let k = keys();
        let built = [
            k.skill("s").unwrap(),
            k.skills_all(),
            k.ontology_all(),
            k.ontology_workstations(),
            k.ontology_push(),
            k.plans_all(),
            k.cells_status(),
            k.cells_acks(),
            k.orchestrator_cells(),
            k.orchestrator_cell_resets(),
            k.alive_all(),
            k.all(),
        ];
        for key in built {
            zenoh::key_expr::KeyExpr::try_from(key.clone())
                .unwrap_or_else(|e| panic!("{key} is not a key expression: {e}"));
        }
    }

    #[test]
    fn parses_what_it_builds() {
        let k = keys();
        let cases = [
            (
                k.skill("place-part").unwrap(),
                FleetKey::Skill("place-part".into()),
            ),
            (
                k.ontology("skus/a").unwrap(),
                FleetKey::Ontology("skus/a".into()),
            ),
            (
                k.ontology_workstation("init1").unwrap(),
                FleetKey::OntologyWorkstation("init1".into()),
            ),
            (k.ontology_push(), FleetKey::OntologyPush),
            (k.plan("kit-a").unwrap(), FleetKey::Plan("kit-a".into())),
            (k.push(), FleetKey::Push),
            (
                k.cell_status("c1").unwrap(),
                FleetKey::CellStatus("c1".into()),
            ),
            (
                k.cell_events("c1").unwrap(),
                FleetKey::CellEvents("c1".into()),
            ),
            (
                k.cell_orders("c1").unwrap(),
                FleetKey::CellOrders("c1".into()),
            ),
            (k.cell_acks("c1").unwrap(), FleetKey::CellAcks("c1".into())),
            (
                k.cell_vision("c1").unwrap(),
                FleetKey::CellVision("c1".into()),
            ),
            (k.cell_kits("c1").unwrap(), FleetKey::CellKits("c1".into())),
            (
                k.cell_supply("c1").unwrap(),
                FleetKey::CellSupply("c1".into()),
            ),
            (k.orchestrator_orders(), FleetKey::OrchestratorOrders),
            (k.orchestrator_kits(), FleetKey::OrchestratorKits),
            (k.orchestrator_cells(), FleetKey::OrchestratorCells),
            (
                k.orchestrator_cell_reset("c1").unwrap(),
                FleetKey::OrchestratorCellReset("c1".into()),
            ),
            (
                k.alive_cell("c1").unwrap(),
                FleetKey::AliveCell("c1".into()),
            ),
            (k.alive_kb(), FleetKey::AliveKb),
            (k.alive_orchestrator(), FleetKey::AliveOrchestrator),
        ];
        for (key, want) in cases {
            assert_eq!(k.parse(&key).unwrap(), want, "{key}");
        }
        assert_eq!(
            k.parse("kitfleet/f1/alive/cell/c7").unwrap().cell(),
            Some("c7")
        );
    }

    #[test]
    fn rejects_foreign_and_malformed_keys() {
        let k = keys();
        for key in [
            "kitfleet/f2/kb/push",
            "kitfleet/f1",
            "kitfleet/f1/cells/c1",
            "kitfleet/f1/cells/c1/status/extra",
            "kitfleet/f1/kb/ontology",
            "kitfleet/f1/kb/ontology/workstations/a*",
            "kitfleet/f1x/kb/push",
            "other/f1/kb/push",
        ] {
            let err = k.parse(key).unwrap_err();
            assert!(matches!(err, KeyError::Unrecognized { .. }), "{key}: {err}");
        }
    }

    #[test]
    fn rejects_names_that_are_not_one_literal_chunk() {
        for bad in ["", "a/b", "a*", "**", "$*", "a#", "a?b", "@x", "a b"] {
            let err = FleetKeys::new(bad).unwrap_err();
            assert!(
                err.to_string().contains("invalid fleet name"),
                "{bad}: {err}"
            );
            assert!(keys().cell_status(bad).is_err(), "{bad}");
            assert!(keys().skill(bad).is_err(), "{bad}");
        }
        let err = keys().alive_cell("c/1").unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid cell name \"c/1\": it contains '/'"
        );
    }
}
