//! The ontology's workstation files, every version, and which cell runs which workstation.

use std::collections::BTreeMap;

use sqlx::Row;
use sqlx::any::AnyRow;
use wire::msg;

use super::{Result, Store, now_ms, query_err, to_u64};

/// One stored version of one workstation file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StoredOntology {
    /// The document's name (the pushed file's stem).
    pub name: String,
    /// 1, 2, ... per name.
    pub version: u64,
    /// A workstation model or a kit design's goal.
    pub kind: msg::OntologyKind,
    /// Lower-case hex SHA-256 of `xml`.
    pub content_hash: String,
    /// The workstation file's text.
    pub xml: String,
    /// Who or what pushed it.
    pub origin: String,
    /// When it was accepted, Unix milliseconds.
    pub pushed_ms: i64,
    /// The kit designs it is the goal of.
    pub designs: Vec<String>,
}

impl StoredOntology {
    /// The wire message published on `kb/ontology/workstations/<name>`, with its bound cells.
    pub fn to_msg(&self, cells: Vec<String>) -> msg::OntologyDocument {
        msg::OntologyDocument {
            kind: self.kind as i32,
            name: self.name.clone(),
            version: self.version,
            content_hash: self.content_hash.clone(),
            xml: self.xml.clone(),
            origin: self.origin.clone(),
            pushed_at_ms: self.pushed_ms,
            designs: self.designs.clone(),
            cells,
            ..Default::default()
        }
    }
}

/// A workstation file to store as the next version of its name.
#[derive(Clone, Debug)]
pub struct NewOntologyVersion {
    /// The document's name.
    pub name: String,
    /// A workstation model or a goal.
    pub kind: msg::OntologyKind,
    /// SHA-256 of `xml`, hex.
    pub content_hash: String,
    /// The file's text.
    pub xml: String,
    /// The kit designs it is the goal of.
    pub designs: Vec<String>,
}

fn kind_text(kind: msg::OntologyKind) -> &'static str {
    match kind {
        msg::OntologyKind::Goal => "goal",
        _ => "workstation",
    }
}

fn kind_parse(text: &str) -> Result<msg::OntologyKind> {
    match text {
        "goal" => Ok(msg::OntologyKind::Goal),
        "workstation" => Ok(msg::OntologyKind::Workstation),
        other => Err(crate::error::StoreError::Corrupt {
            table: "ontology_versions",
            detail: format!("kind = {other:?}"),
        }),
    }
}

fn ontology_row(row: &AnyRow) -> Result<StoredOntology> {
    let what = "reading an ontology_versions row";
    let get = |c: &str| row.try_get::<String, _>(c).map_err(query_err(what));
    let version: i64 = row.try_get("version").map_err(query_err(what))?;
    Ok(StoredOntology {
        name: get("name")?,
        version: to_u64(version, "ontology_versions", "version")?,
        kind: kind_parse(&get("kind")?)?,
        content_hash: get("content_hash")?,
        xml: get("xml")?,
        origin: get("origin")?,
        pushed_ms: row.try_get("pushed_ms").map_err(query_err(what))?,
        designs: get("designs")?.lines().map(str::to_string).collect(),
    })
}

const COLUMNS: &str = "name, version, kind, content_hash, xml, origin, pushed_ms, designs";

impl Store {
    /// The latest version of every workstation file, by name.
    pub async fn ontology_latest(&self) -> Result<Vec<StoredOntology>> {
        let rows = sqlx::query(
            "SELECT o.name, o.version, o.kind, o.content_hash, o.xml, o.origin, o.pushed_ms, \
             o.designs FROM ontology_versions o JOIN \
             (SELECT name, MAX(version) AS v FROM ontology_versions GROUP BY name) m \
             ON o.name = m.name AND o.version = m.v ORDER BY o.name",
        )
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err("reading the latest ontology versions"))?;
        rows.iter().map(ontology_row).collect()
    }

    /// Every version of one workstation file, oldest first.
    pub async fn ontology_versions(&self, name: &str) -> Result<Vec<StoredOntology>> {
        let sql =
            format!("SELECT {COLUMNS} FROM ontology_versions WHERE name = $1 ORDER BY version");
        let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
            .bind(name)
            .fetch_all(&self.db.pool)
            .await
            .map_err(query_err(format!(
                "reading the versions of workstation {name}"
            )))?;
        rows.iter().map(ontology_row).collect()
    }

    /// One version of one workstation file.
    pub async fn ontology_version(
        &self,
        name: &str,
        version: u64,
    ) -> Result<Option<StoredOntology>> {
        let sql =
            format!("SELECT {COLUMNS} FROM ontology_versions WHERE name = $1 AND version = $2");
        let row = sqlx::query(sqlx::AssertSqlSafe(sql))
            .bind(name)
            .bind(i64::try_from(version).unwrap_or(i64::MAX))
            .fetch_optional(&self.db.pool)
            .await
            .map_err(query_err(format!(
                "reading workstation {name} version {version}"
            )))?;
        row.as_ref().map(ontology_row).transpose()
    }

    /// Which workstation each bound cell runs: cell → document name.
    pub async fn cell_bindings(&self) -> Result<BTreeMap<String, String>> {
        let what = "reading the cells' workstations";
        let rows = sqlx::query("SELECT cell, name FROM ontology_cells ORDER BY cell")
            .fetch_all(&self.db.pool)
            .await
            .map_err(query_err(what))?;
        rows.iter()
            .map(|r| {
                let cell = r.try_get("cell").map_err(query_err(what))?;
                let name = r.try_get("name").map_err(query_err(what))?;
                Ok((cell, name))
            })
            .collect()
    }

    /// Store each file as the next version of its name and bind each (cell, name), in one
    /// transaction: either all of it is stored or none.
    pub async fn insert_ontology(
        &self,
        docs: &[NewOntologyVersion],
        origin: &str,
        bind: &[(String, String)],
    ) -> Result<Vec<StoredOntology>> {
        let what = "storing pushed workstations";
        let mut tx = self.db.pool.begin().await.map_err(query_err(what))?;
        let pushed_ms = now_ms();
        let mut stored = Vec::new();
        for doc in docs {
            let row = sqlx::query(
                "SELECT COALESCE(MAX(version), 0) AS v FROM ontology_versions WHERE name = $1",
            )
            .bind(doc.name.as_str())
            .fetch_one(&mut *tx)
            .await
            .map_err(query_err(what))?;
            let version: i64 = row.try_get::<i64, _>("v").map_err(query_err(what))? + 1;
            sqlx::query(
                "INSERT INTO ontology_versions \
                 (name, version, kind, content_hash, xml, origin, pushed_ms, designs) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
            )
            .bind(doc.name.as_str())
            .bind(version)
            .bind(kind_text(doc.kind))
            .bind(doc.content_hash.as_str())
            .bind(doc.xml.as_str())
            .bind(origin)
            .bind(pushed_ms)
            .bind(doc.designs.join("\n"))
            .execute(&mut *tx)
            .await
            .map_err(query_err(format!("storing {} version {version}", doc.name)))?;
            stored.push(StoredOntology {
                name: doc.name.clone(),
                version: to_u64(version, "ontology_versions", "version")?,
                kind: doc.kind,
                content_hash: doc.content_hash.clone(),
                xml: doc.xml.clone(),
                origin: origin.to_string(),
                pushed_ms,
                designs: doc.designs.clone(),
            });
        }
        for (cell, name) in bind {
            sqlx::query(
                "INSERT INTO ontology_cells (cell, name, bound_ms) VALUES ($1, $2, $3) \
                 ON CONFLICT (cell) DO UPDATE SET name = excluded.name, \
                 bound_ms = excluded.bound_ms",
            )
            .bind(cell.as_str())
            .bind(name.as_str())
            .bind(pushed_ms)
            .execute(&mut *tx)
            .await
            .map_err(query_err(format!("binding cell {cell} to {name}")))?;
        }
        tx.commit().await.map_err(query_err(what))?;
        Ok(stored)
    }
}
