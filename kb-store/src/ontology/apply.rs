//! Storing a checked ontology push and the catalog after it.
//!
//! The catalog a push would make is built (and so validated whole) before anything is stored;
//! then the new versions and bindings go into the store in one transaction, and the catalog
//! is built again from the stored rows, sharing the workstations already parsed. Pushes are
//! serialised by the caller, so the store's latest versions are the current catalog's.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use wire::msg;

use super::check::{self, Checked};
use crate::error::{ServeError, StoreError};
use crate::store::{Store, StoredOntology};
use kb_client::Catalog;

/// The origin of the files `kb serve --ontology DIR` pushes at start.
pub const DIR_ORIGIN: &str = "kb serve --ontology";

/// What an accepted push did.
#[derive(Debug, Clone)]
pub struct Applied {
    /// The catalog now current.
    pub catalog: Arc<Catalog>,
    /// Documents whose version or cells changed: to put on their keys.
    pub changed: Vec<Arc<msg::OntologyDocument>>,
    /// The reply for the pusher.
    pub reply: msg::OntologyPushAccepted,
}

/// Why a push was not applied.
#[derive(Debug)]
pub enum Refused {
    /// The push is invalid: nothing was stored.
    Invalid(Vec<msg::ValidationError>),
    /// The store failed: nothing was stored (one transaction).
    Store(StoreError),
}

impl Refused {
    /// The errors as the pusher gets them.
    pub fn errors(self) -> Vec<msg::ValidationError> {
        match self {
            Refused::Invalid(errors) => errors,
            Refused::Store(e) => vec![msg::ValidationError {
                message: format!("kb-store could not store the push: {e}"),
                ..Default::default()
            }],
        }
    }
}

/// Each document with the cells bound to it in `bindings` (cell → name).
fn with_cells(
    rows: Vec<StoredOntology>,
    bindings: &BTreeMap<String, String>,
) -> Vec<Arc<msg::OntologyDocument>> {
    rows.into_iter()
        .map(|row| {
            let cells = bindings
                .iter()
                .filter(|(_, n)| **n == row.name)
                .map(|(c, _)| c.clone())
                .collect();
            Arc::new(row.to_msg(cells))
        })
        .collect()
}

/// The catalog the store holds now (at start: SQL is the source of truth).
pub async fn load(store: &Store) -> Result<Catalog, ServeError> {
    let rows = store.ontology_latest().await?;
    let bindings = store.cell_bindings().await?;
    Catalog::build(with_cells(rows, &bindings), None)
        .map_err(|e| ServeError::InvalidStoredOntology(e.to_string()))
}

/// The documents of `current` with `checked` applied; versions of new files are provisional
/// (the next number), as the store will give them.
fn candidate(current: &Catalog, checked: &Checked) -> Vec<msg::OntologyDocument> {
    let mut docs: BTreeMap<String, msg::OntologyDocument> = current
        .documents
        .iter()
        .map(|(n, d)| (n.clone(), (**d).clone()))
        .collect();
    for new in &checked.new {
        let version = docs.get(&new.name).map_or(1, |d| d.version + 1);
        let row = StoredOntology {
            name: new.name.clone(),
            version,
            kind: new.kind,
            content_hash: new.content_hash.clone(),
            xml: new.xml.clone(),
            origin: String::new(),
            pushed_ms: 0,
            designs: new.designs.clone(),
        };
        let cells = docs
            .get(&new.name)
            .map(|d| d.cells.clone())
            .unwrap_or_default();
        docs.insert(new.name.clone(), row.to_msg(cells));
    }
    for (cell, name) in &checked.bind {
        for doc in docs.values_mut() {
            doc.cells.retain(|c| c != cell);
        }
        if let Some(doc) = docs.get_mut(name) {
            doc.cells.push(cell.clone());
            doc.cells.sort();
        }
    }
    docs.into_values().collect()
}

/// Build the catalog of `docs`, sharing the workstations of `current` and of the push.
fn build(
    docs: Vec<msg::OntologyDocument>,
    current: &Catalog,
    checked: &Checked,
) -> Result<Catalog, Refused> {
    let mut catalog = Catalog::default();
    for doc in docs {
        let ws = checked
            .parsed
            .get(&doc.name)
            .or_else(|| current.workstations.get(&doc.name))
            .cloned();
        let Some(ws) = ws else {
            return Err(Refused::Invalid(vec![msg::ValidationError {
                message: format!("workstation {} has no parsed model", doc.name),
                ..Default::default()
            }]));
        };
        catalog.add(Arc::new(doc), ws).map_err(|e| {
            Refused::Invalid(vec![msg::ValidationError {
                message: e.to_string(),
                ..Default::default()
            }])
        })?;
    }
    Ok(catalog)
}

/// Check `push` against `current`, store it and return the catalog after it.
pub async fn apply(
    store: &Store,
    current: &Catalog,
    push: &msg::OntologyPush,
) -> Result<Applied, Refused> {
    let checked = check::check(current, push).map_err(Refused::Invalid)?;
    build(candidate(current, &checked), current, &checked)?;
    let origin = if push.origin.is_empty() {
        "unknown"
    } else {
        push.origin.as_str()
    };
    let stored = if checked.new.is_empty() && checked.bind.is_empty() {
        Vec::new()
    } else {
        store
            .insert_ontology(&checked.new, origin, &checked.bind)
            .await
            .map_err(Refused::Store)?
    };
    let mut docs: BTreeMap<String, msg::OntologyDocument> = candidate(current, &checked)
        .into_iter()
        .map(|d| (d.name.clone(), d))
        .collect();
    for row in &stored {
        let cells = docs
            .get(&row.name)
            .map(|d| d.cells.clone())
            .unwrap_or_default();
        docs.insert(row.name.clone(), row.to_msg(cells));
    }
    let catalog = Arc::new(build(docs.into_values().collect(), current, &checked)?);
    let changed: Vec<Arc<msg::OntologyDocument>> = catalog
        .documents
        .values()
        .filter(|d| {
            current
                .documents
                .get(&d.name)
                .is_none_or(|old| old.version != d.version || old.cells != d.cells)
        })
        .cloned()
        .collect();
    let brief = |name: &String| {
        catalog.documents.get(name).map(|d| msg::OntologyDocument {
            xml: String::new(),
            ..(**d).clone()
        })
    };
    let reply = msg::OntologyPushAccepted {
        stored: stored.iter().filter_map(|r| brief(&r.name)).collect(),
        unchanged: checked.unchanged.iter().filter_map(brief).collect(),
    };
    Ok(Applied {
        catalog,
        changed,
        reply,
    })
}

/// The push of every `*.xml` file directly in `dir` (sorted by name), as `origin`.
pub fn push_of_dir(dir: &Path, origin: &str) -> Result<msg::OntologyPush, ServeError> {
    let bad = |file: &Path, reason: String| ServeError::Workstation {
        file: file.display().to_string(),
        reason,
    };
    let entries = std::fs::read_dir(dir).map_err(|e| bad(dir, e.to_string()))?;
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "xml"))
        .collect();
    paths.sort();
    let mut sources = Vec::new();
    for path in paths {
        let size = std::fs::metadata(&path).map_err(|e| bad(&path, e.to_string()))?;
        if size.len() > check::MAX_FILE_BYTES as u64 {
            return Err(bad(
                &path,
                format!(
                    "{} bytes; a workstation file may be at most {} MiB",
                    size.len(),
                    check::MAX_FILE_BYTES / (1024 * 1024)
                ),
            ));
        }
        let xml = std::fs::read_to_string(&path).map_err(|e| bad(&path, e.to_string()))?;
        sources.push(msg::OntologySource {
            file: path.display().to_string(),
            xml,
        });
    }
    Ok(msg::OntologyPush {
        sources,
        origin: origin.to_string(),
        cells: Vec::new(),
        ..Default::default()
    })
}

/// One `file:line:col: problem` line per error, as `kitfleet ontology push` prints them.
pub fn error_lines(errors: &[msg::ValidationError]) -> Vec<String> {
    errors
        .iter()
        .map(|e| format!("{}:{}:{}: {}", e.file, e.line, e.column, e.message))
        .collect()
}

/// Push every workstation file of `dir` into `store` as `origin`, before kb-store starts
/// serving it; returns the names stored or unchanged.
pub async fn push_dir(store: &Store, dir: &Path, origin: &str) -> Result<Vec<String>, ServeError> {
    let push = push_of_dir(dir, origin)?;
    let current = load(store).await?;
    match apply(store, &current, &push).await {
        Ok(applied) => Ok(applied
            .reply
            .stored
            .iter()
            .chain(&applied.reply.unchanged)
            .map(|d| d.name.clone())
            .collect()),
        Err(Refused::Store(e)) => Err(e.into()),
        Err(Refused::Invalid(errors)) => Err(ServeError::OntologyRejected(error_lines(&errors))),
    }
}
