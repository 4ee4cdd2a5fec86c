//! The roster: every identity of the fleet and the signing key of those that sign, signed by
//! the fleet's root key. Each process pins the root's public key and loads the roster at
//! start; the routers' access-control policy is generated from it.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::TrustError;
use crate::identity::{Identity, Role};
use crate::signing::{self, PublicKey, SigningKey};

/// One identity on the roster.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Member {
    /// Its certificate common name (`cell/cell-1`, `kb-store`, ...).
    pub identity: String,
    /// Its ed25519 public key (hex), for identities that sign.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signing_key: Option<String>,
}

/// The fleet's roster, as written in `roster.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Roster {
    /// The fleet it is for; signatures are bound to it.
    pub fleet: String,
    /// Increases by one on every change (`keys add`, `keys revoke`, a rotation).
    pub version: u64,
    /// The current identities.
    pub members: Vec<Member>,
    /// Identities removed by `keys revoke`, kept so that nobody re-adds one by mistake.
    #[serde(default)]
    pub revoked: Vec<String>,
}

impl Roster {
    /// An empty roster for `fleet`.
    pub fn new(fleet: &str) -> Roster {
        Roster {
            fleet: fleet.to_string(),
            version: 0,
            members: Vec::new(),
            revoked: Vec::new(),
        }
    }

    /// The current identities, parsed; a member whose name does not parse is skipped (it
    /// could only come from a hand edit, which the root signature would have refused).
    pub fn identities(&self) -> impl Iterator<Item = Identity> + '_ {
        self.members.iter().filter_map(|m| m.identity.parse().ok())
    }

    /// Whether `identity` is on the roster now.
    pub fn has(&self, identity: &Identity) -> bool {
        let name = identity.to_string();
        self.members.iter().any(|m| m.identity == name)
    }

    /// The signing keys of the current identities of `role`, by identity name.
    pub fn signers(&self, role: Role) -> BTreeMap<String, PublicKey> {
        self.members
            .iter()
            .filter(|m| {
                m.identity
                    .parse::<Identity>()
                    .is_ok_and(|i| i.role() == role)
            })
            .filter_map(|m| {
                let key = PublicKey::from_hex(m.signing_key.as_deref()?).ok()?;
                Some((m.identity.clone(), key))
            })
            .collect()
    }

    /// Add or replace `identity` (a replaced signing key is a rotation).
    pub fn put(&mut self, identity: &Identity, signing_key: Option<PublicKey>) {
        let name = identity.to_string();
        self.members.retain(|m| m.identity != name);
        self.revoked.retain(|r| *r != name);
        self.members.push(Member {
            identity: name,
            signing_key: signing_key.map(|k| k.to_string()),
        });
        self.members.sort_by(|a, b| a.identity.cmp(&b.identity));
    }

    /// Remove `identity`; returns whether it was there.
    pub fn revoke(&mut self, identity: &Identity) -> bool {
        let name = identity.to_string();
        let before = self.members.len();
        self.members.retain(|m| m.identity != name);
        let was = self.members.len() != before;
        if was && !self.revoked.contains(&name) {
            self.revoked.push(name);
        }
        was
    }

    /// Write `roster.json` and its root signature `roster.sig` into `dir`, one version on.
    pub fn save_signed(&mut self, dir: &Path, root: &SigningKey) -> Result<(), TrustError> {
        self.version += 1;
        let bytes = serde_json::to_vec_pretty(self)
            .map_err(|e| TrustError::crypto("writing the roster", e))?;
        let sig = root.sign(&signing::roster_message(&self.fleet, &bytes));
        crate::keys_dir::write_public(&dir.join(ROSTER_FILE), &bytes)?;
        crate::keys_dir::write_public(&dir.join(ROSTER_SIG_FILE), hex::encode(sig).as_bytes())
    }

    /// Read the roster in `dir` and check its signature under the pinned `root` key.
    pub fn load_verified(dir: &Path, root: &PublicKey) -> Result<Roster, TrustError> {
        let path = dir.join(ROSTER_FILE);
        let bytes = std::fs::read(&path).map_err(|e| TrustError::io(&path, e))?;
        let sig_path = dir.join(ROSTER_SIG_FILE);
        let sig = hex::decode(crate::keys_dir::read_file(&sig_path)?.trim()).map_err(|e| {
            TrustError::Roster {
                path: sig_path.clone(),
                why: format!("not hex: {e}"),
            }
        })?;
        let roster: Roster = serde_json::from_slice(&bytes).map_err(|e| TrustError::Roster {
            path: path.clone(),
            why: e.to_string(),
        })?;
        if !root.verifies(&signing::roster_message(&roster.fleet, &bytes), &sig) {
            return Err(TrustError::Roster {
                path,
                why: "its signature does not verify under the fleet's root key".into(),
            });
        }
        Ok(roster)
    }
}

/// The roster file in a keys directory.
pub const ROSTER_FILE: &str = "roster.json";
/// The root's signature of the roster file.
pub const ROSTER_SIG_FILE: &str = "roster.sig";
