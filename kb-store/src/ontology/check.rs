//! Checking an ontology push: every file is a workstation that loads, named by its file stem,
//! each name once, and `--cell` bindings name exactly one workstation model. A kit design may
//! have several goals (one per station, or NIST's two of a3b6c4): see [`Catalog`].
//!
//! The check is pure: it reads the current catalog and returns either what to store or every
//! problem, located (`file:line:col`), so a rejected push changes nothing anywhere.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use ontology::workstation::{self, Workstation};
use wire::msg;

use crate::store::NewOntologyVersion;
use kb_client::Catalog;
use kb_client::catalog::defined_designs;
use kb_client::skillset::content_hash;

/// The largest workstation file a push may carry; NIST's are under 200 KiB.
pub const MAX_FILE_BYTES: usize = 4 * 1024 * 1024;
/// The most files one push may carry.
pub const MAX_FILES: usize = 256;

/// What an accepted push will change.
#[derive(Debug, Clone, Default)]
pub struct Checked {
    /// Files whose text differs from their name's current version: new versions.
    pub new: Vec<NewOntologyVersion>,
    /// Names pushed with the text they already have.
    pub unchanged: Vec<String>,
    /// (cell, document name) bindings to record.
    pub bind: Vec<(String, String)>,
    /// Every pushed file's workstation, by document name.
    pub parsed: BTreeMap<String, Arc<Workstation>>,
}

/// A problem located in a file; `line` and `column` 0 when unknown.
fn error_at(file: &str, line: u32, column: u32, message: String) -> msg::ValidationError {
    msg::ValidationError {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// One pushed file, loaded.
struct Loaded<'a> {
    source: &'a msg::OntologySource,
    name: String,
    ws: Workstation,
    designs: Vec<String>,
}

/// Load one source: its size, name and workstation.
fn load(source: &msg::OntologySource) -> Result<Loaded<'_>, msg::ValidationError> {
    let file = source.file.as_str();
    if source.xml.len() > MAX_FILE_BYTES {
        return Err(error_at(
            file,
            0,
            0,
            format!(
                "the file is {} bytes; a pushed workstation file may be at most {} MiB",
                source.xml.len(),
                MAX_FILE_BYTES / (1024 * 1024)
            ),
        ));
    }
    let name = Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    wire::keys::validate_name("workstation", &name)
        .map_err(|e| error_at(file, 0, 0, format!("{e} (the file stem is its name)")))?;
    let ws = workstation::load_str(file, &source.xml).map_err(|e| {
        let loc = e.loc();
        error_at(file, loc.pos.line, loc.pos.col, e.problem())
    })?;
    let designs = defined_designs(&ws);
    Ok(Loaded {
        source,
        name,
        ws,
        designs,
    })
}

/// Check a push against the current catalog; `Err` holds every problem found, located.
pub fn check(
    current: &Catalog,
    push: &msg::OntologyPush,
) -> Result<Checked, Vec<msg::ValidationError>> {
    let sources = &push.sources;
    if sources.is_empty() || sources.len() > MAX_FILES {
        let why = format!(
            "a push holds 1 to {MAX_FILES} workstation files; this one holds {}",
            sources.len()
        );
        return Err(vec![error_at("", 0, 0, why)]);
    }
    let mut errors = Vec::new();
    let mut loaded: Vec<Loaded> = Vec::new();
    for source in sources {
        match load(source) {
            Ok(l) if loaded.iter().any(|o| o.name == l.name) => errors.push(error_at(
                &source.file,
                0,
                0,
                format!("workstation `{}` is pushed twice in one push", l.name),
            )),
            Ok(l) => loaded.push(l),
            Err(e) => errors.push(e),
        }
    }
    let bind = match bindings(push, &loaded) {
        Ok(b) => b,
        Err(e) => {
            errors.push(e);
            Vec::new()
        }
    };
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(changes(current, loaded, bind))
}

/// The (cell, name) bindings `--cell` asks for: all to the push's one workstation model.
fn bindings(
    push: &msg::OntologyPush,
    loaded: &[Loaded],
) -> Result<Vec<(String, String)>, msg::ValidationError> {
    if push.cells.is_empty() {
        return Ok(Vec::new());
    }
    for cell in &push.cells {
        wire::keys::validate_name("cell", cell).map_err(|e| error_at("", 0, 0, e.to_string()))?;
    }
    let models: Vec<&Loaded> = loaded.iter().filter(|l| l.designs.is_empty()).collect();
    let [model] = models.as_slice() else {
        let names: Vec<&str> = models.iter().map(|l| l.source.file.as_str()).collect();
        return Err(error_at(
            "",
            0,
            0,
            format!(
                "--cell binds cells to the push's one workstation (non-goal) file; this push \
                 has {} ({})",
                models.len(),
                names.join(", ")
            ),
        ));
    };
    Ok(push
        .cells
        .iter()
        .map(|c| (c.clone(), model.name.clone()))
        .collect())
}

/// What the loaded files change against the current catalog.
fn changes(current: &Catalog, loaded: Vec<Loaded>, bind: Vec<(String, String)>) -> Checked {
    let mut checked = Checked {
        bind: bind
            .into_iter()
            .filter(|(cell, name)| current.cells.get(cell) != Some(name))
            .collect(),
        ..Checked::default()
    };
    for l in loaded {
        let hash = content_hash(&l.source.xml);
        let same = current
            .documents
            .get(&l.name)
            .is_some_and(|d| d.content_hash == hash);
        if same {
            checked.unchanged.push(l.name.clone());
        } else {
            let kind = if l.designs.is_empty() {
                msg::OntologyKind::Workstation
            } else {
                msg::OntologyKind::Goal
            };
            checked.new.push(NewOntologyVersion {
                name: l.name.clone(),
                kind,
                content_hash: hash,
                xml: l.source.xml.clone(),
                designs: l.designs,
            });
        }
        checked.parsed.insert(l.name, Arc::new(l.ws));
    }
    checked
}
