//! How the current skill set reaches every cell, including late joiners and cells back from a
//! partition.
//!
//! **The choice: a queryable on `kb/skills/**` answering from the store, plus a live put on
//! `kb/skills/<name>` for every accepted version.** A cell ((`kb_client::SkillFeed`))
//! subscribes to the puts, and queries the whole set at start and whenever kb-store's
//! liveliness token (`alive/kb`) appears — which it does again after kb-store restarts and
//! after a partition heals — so it never depends on having seen a put.
//!
//! Why not zenoh-ext's `AdvancedPublisher` cache: its history is the publisher's memory, lost
//! when kb-store restarts, while the store already holds every version durably; the queryable
//! also answers older versions (`kb/skills/<name>?version=N`, `?version=all`) for
//! `kitfleet skill show`, and plain Zenoh clients (Python, `z_get`) can read it without
//! zenoh-ext's metadata keys.

use wire::{FleetKey, FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::key_expr::KeyExpr;
use zenoh::query::Query;

use crate::store::{Store, StoredSkill};
use kb_client::VersionedSet;

/// Put each newly accepted version on its skill key, vouched for as part of `set` (the set
/// kb-store validated and made current with them).
pub async fn put_versions(
    session: &Session,
    keys: &FleetKeys,
    stored: &[StoredSkill],
    set: &VersionedSet,
    seal: Option<&trust::Seal>,
) -> Result<(), WireError> {
    for skill in stored {
        let key = keys.skill(&skill.name)?;
        let mut doc = msg::SkillDocument {
            set_hash: set.hash.clone(),
            ..skill.to_msg()
        };
        if let Some(seal) = seal {
            seal.skill_document(&mut doc);
        }
        session
            .put(&key, msg::encode(&doc))
            .await
            .map_err(|e| WireError::zenoh(format!("put on {key}"), e))?;
    }
    Ok(())
}

/// Which documents a query asks for (its `?version=` parameter).
pub(crate) enum Wanted {
    /// The current version of every document whose key the query matches.
    Current,
    /// One version of one document.
    Version(String, u64),
    /// Every version of one document.
    All(String),
}

/// What `query` asks for; `name` is the one document its key names, if it names one, and
/// `one_key` the shape of such a key, for the error.
pub(crate) fn wanted(query: &Query, name: Option<String>, one_key: &str) -> Result<Wanted, String> {
    let Some(version) = query.parameters().get("version") else {
        return Ok(Wanted::Current);
    };
    let Some(name) = name else {
        return Err(format!("?version= needs one document's key, {one_key}"));
    };
    if version == "all" {
        return Ok(Wanted::All(name));
    }
    version
        .parse()
        .map(|v| Wanted::Version(name, v))
        .map_err(|_| format!("version {version:?} is not a number or `all`"))
}

async fn reply_doc(
    query: &Query,
    keys: &FleetKeys,
    doc: &msg::SkillDocument,
) -> Result<(), String> {
    let key = keys.skill(&doc.name).map_err(|e| e.to_string())?;
    query
        .reply(key, msg::encode(doc))
        .await
        .map_err(|e| format!("reply on {}: {e}", doc.name))
}

/// Answer one query on `kb/skills/**`.
pub async fn answer(
    query: &Query,
    keys: &FleetKeys,
    store: &Store,
    current: &VersionedSet,
    seal: Option<&trust::Seal>,
) -> Result<(), String> {
    let name = match keys.parse(query.key_expr().as_str()) {
        Ok(FleetKey::Skill(name)) => Some(name),
        _ => None,
    };
    let docs: Vec<msg::SkillDocument> = match wanted(query, name, "kb/skills/<name>")? {
        Wanted::Current => {
            let mut docs = Vec::new();
            for doc in current.documents.values() {
                let key = keys.skill(&doc.name).map_err(|e| e.to_string())?;
                let key = KeyExpr::try_from(key).map_err(|e| e.to_string())?;
                if query.key_expr().intersects(&key) {
                    docs.push(msg::SkillDocument {
                        set_hash: current.hash.clone(),
                        ..(**doc).clone()
                    });
                }
            }
            docs
        }
        Wanted::Version(name, v) => match store.version(&name, v).await {
            Ok(found) => found.iter().map(StoredSkill::to_msg).collect(),
            Err(e) => return Err(e.to_string()),
        },
        Wanted::All(name) => match store.versions(&name).await {
            Ok(all) => all.iter().map(StoredSkill::to_msg).collect(),
            Err(e) => return Err(e.to_string()),
        },
    };
    for mut doc in docs {
        if let Some(seal) = seal {
            seal.skill_document(&mut doc);
        }
        reply_doc(query, keys, &doc).await?;
    }
    Ok(())
}
