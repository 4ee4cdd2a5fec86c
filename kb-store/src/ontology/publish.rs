//! How the ontology reaches every client: a live put on `kb/ontology/workstations/<name>` for
//! every accepted version or rebinding, and a queryable on `kb/ontology/workstations/*`
//! answering from the store (`?version=N` for one older version, `?version=all` for every
//! one). The choice and its reasons are the skills' ([`crate::publish`]).

use wire::{FleetKey, FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::key_expr::KeyExpr;
use zenoh::query::Query;

use crate::publish::{Wanted, wanted};
use crate::store::{Store, StoredOntology};
use kb_client::Catalog;

/// Put each changed document on its key.
pub async fn put_documents(
    session: &Session,
    keys: &FleetKeys,
    docs: &[std::sync::Arc<msg::OntologyDocument>],
    seal: Option<&trust::Seal>,
) -> Result<(), WireError> {
    for doc in docs {
        let key = keys.ontology_workstation(&doc.name)?;
        let mut doc = (**doc).clone();
        if let Some(seal) = seal {
            seal.ontology_document(&mut doc);
        }
        session
            .put(&key, msg::encode(&doc))
            .await
            .map_err(|e| WireError::zenoh(format!("put on {key}"), e))?;
    }
    Ok(())
}

/// An older version as served: with the cells bound to its name now.
fn stored_msg(row: &StoredOntology, catalog: &Catalog) -> msg::OntologyDocument {
    let cells = catalog
        .documents
        .get(&row.name)
        .map(|d| d.cells.clone())
        .unwrap_or_default();
    row.to_msg(cells)
}

/// Answer one query on `kb/ontology/workstations/*`.
pub async fn answer(
    query: &Query,
    keys: &FleetKeys,
    store: &Store,
    catalog: &Catalog,
    seal: Option<&trust::Seal>,
) -> Result<(), String> {
    let name = match keys.parse(query.key_expr().as_str()) {
        Ok(FleetKey::OntologyWorkstation(name)) => Some(name),
        _ => None,
    };
    let one_key = "kb/ontology/workstations/<name>";
    let docs: Vec<msg::OntologyDocument> = match wanted(query, name, one_key)? {
        Wanted::Current => {
            let mut docs = Vec::new();
            for doc in catalog.documents.values() {
                let key = keys
                    .ontology_workstation(&doc.name)
                    .map_err(|e| e.to_string())?;
                let key = KeyExpr::try_from(key).map_err(|e| e.to_string())?;
                if query.key_expr().intersects(&key) {
                    docs.push((**doc).clone());
                }
            }
            docs
        }
        Wanted::Version(name, v) => match store.ontology_version(&name, v).await {
            Ok(found) => found.iter().map(|r| stored_msg(r, catalog)).collect(),
            Err(e) => return Err(e.to_string()),
        },
        Wanted::All(name) => match store.ontology_versions(&name).await {
            Ok(all) => all.iter().map(|r| stored_msg(r, catalog)).collect(),
            Err(e) => return Err(e.to_string()),
        },
    };
    for mut doc in docs {
        let key = keys
            .ontology_workstation(&doc.name)
            .map_err(|e| e.to_string())?;
        if let Some(seal) = seal {
            seal.ontology_document(&mut doc);
        }
        query
            .reply(key, msg::encode(&doc))
            .await
            .map_err(|e| format!("reply on {}: {e}", doc.name))?;
    }
    Ok(())
}
