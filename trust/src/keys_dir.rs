//! A fleet's keys directory, as `kitfleet keys init|add|revoke` writes it:
//!
//! ```text
//! DIR/
//!   root.pub               the fleet root's ed25519 public key: what every process pins
//!   ca.pem                 the fleet CA's certificate
//!   roster.json, .sig      the identities and their signing keys, signed by the root
//!   authority/             the root's and the CA's private keys (0600): keep them off hosts
//!   <identity>/            one per identity, e.g. cell/cell-1/, kb-store/
//!     cert.pem, key.pem    its mTLS certificate and key (0600)
//!     sign.key             its ed25519 signing key (0600), for kb-store and operators
//! ```
//!
//! A host gets a copy of `root.pub`, `ca.pem`, the roster and its own identities' folders.

use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

use crate::roster::{ROSTER_FILE, Roster};
use crate::signing::{PublicKey, SigningKey};
use crate::{Identity, TrustError, certs};
pub use wire::TlsFiles;

const ROOT_PUB: &str = "root.pub";
const CA_CERT: &str = "ca.pem";
const AUTHORITY: &str = "authority";
const ROOT_KEY: &str = "root.sign.key";
const CA_KEY: &str = "ca.key.pem";
const CERT: &str = "cert.pem";
const KEY: &str = "key.pem";
const SIGN_KEY: &str = "sign.key";

/// A fleet's keys directory.
#[derive(Debug, Clone)]
pub struct KeysDir {
    path: PathBuf,
}

impl KeysDir {
    /// The keys directory at `path` (nothing is read yet).
    pub fn new(path: impl Into<PathBuf>) -> KeysDir {
        KeysDir { path: path.into() }
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether `path` holds a keys directory (it has a roster).
    pub fn exists(path: &Path) -> bool {
        path.join(ROSTER_FILE).is_file()
    }

    /// A new keys directory for `fleet`: the root key, the CA, and `identities`, each
    /// certificate also valid for `hosts`. Refuses a directory that already has a roster.
    pub fn init(
        path: &Path,
        fleet: &str,
        identities: &[Identity],
        hosts: &[String],
    ) -> Result<KeysDir, TrustError> {
        if Self::exists(path) {
            return Err(TrustError::KeysDir {
                dir: path.to_path_buf(),
                why: "already holds a fleet's keys (it has a roster); use `keys add`".into(),
            });
        }
        wire::keys::validate_name("fleet", fleet).map_err(|e| TrustError::KeysDir {
            dir: path.to_path_buf(),
            why: e.to_string(),
        })?;
        let dir = KeysDir::new(path);
        let authority = path.join(AUTHORITY);
        make_private_dir(&authority)?;
        let root = SigningKey::create(&authority.join(ROOT_KEY))?;
        write_public(&path.join(ROOT_PUB), root.public().to_string().as_bytes())?;
        let (ca_cert, ca_key) = certs::new_ca(fleet)?;
        write_secret(&authority.join(CA_KEY), ca_key.as_bytes())?;
        write_public(&path.join(CA_CERT), ca_cert.as_bytes())?;
        let mut roster = Roster::new(fleet);
        for identity in identities {
            dir.issue(&mut roster, identity, hosts)?;
        }
        roster.save_signed(path, &root)?;
        Ok(dir)
    }

    /// Add `identity` (or issue it again, which rotates its keys), and sign the new roster.
    pub fn add(&self, identity: &Identity, hosts: &[String]) -> Result<(), TrustError> {
        let mut roster = self.roster()?;
        self.issue(&mut roster, identity, hosts)?;
        roster.save_signed(&self.path, &self.root_key()?)
    }

    /// Remove `identity`: off the roster (so out of the policy and the trusted signers) and
    /// its key files deleted. Returns whether it was there.
    pub fn revoke(&self, identity: &Identity) -> Result<bool, TrustError> {
        let mut roster = self.roster()?;
        let was = roster.revoke(identity);
        if was {
            roster.save_signed(&self.path, &self.root_key()?)?;
        }
        let folder = self.path.join(identity.relative_dir());
        if folder.is_dir() {
            std::fs::remove_dir_all(&folder).map_err(|e| TrustError::io(&folder, e))?;
        }
        Ok(was)
    }

    /// The fleet root's public key, as pinned by this directory.
    pub fn root_public(&self) -> Result<PublicKey, TrustError> {
        PublicKey::from_hex(&read_file(&self.path.join(ROOT_PUB))?)
    }

    /// The roster, checked against the pinned root key.
    pub fn roster(&self) -> Result<Roster, TrustError> {
        Roster::load_verified(&self.path, &self.root_public()?)
    }

    /// `identity`'s TLS files; each must exist.
    pub fn tls(&self, identity: &Identity) -> Result<TlsFiles, TrustError> {
        let folder = self.path.join(identity.relative_dir());
        let files = TlsFiles {
            ca: self.path.join(CA_CERT),
            cert: folder.join(CERT),
            key: folder.join(KEY),
        };
        for f in [&files.ca, &files.cert, &files.key] {
            if !f.is_file() {
                return Err(TrustError::KeysDir {
                    dir: self.path.clone(),
                    why: format!(
                        "no {} for identity {identity}: add it with `kitfleet keys add`",
                        f.display()
                    ),
                });
            }
        }
        Ok(files)
    }

    /// `identity`'s ed25519 signing key.
    pub fn signing_key(&self, identity: &Identity) -> Result<SigningKey, TrustError> {
        SigningKey::load(&self.path.join(identity.relative_dir()).join(SIGN_KEY))
    }

    fn root_key(&self) -> Result<SigningKey, TrustError> {
        SigningKey::load(&self.path.join(AUTHORITY).join(ROOT_KEY))
    }

    fn issue(
        &self,
        roster: &mut Roster,
        identity: &Identity,
        hosts: &[String],
    ) -> Result<(), TrustError> {
        let ca_key = read_file(&self.path.join(AUTHORITY).join(CA_KEY))?;
        let (cert, key) = certs::issue(&roster.fleet, &ca_key, identity, hosts)?;
        let folder = self.path.join(identity.relative_dir());
        make_private_dir(&folder)?;
        write_public(&folder.join(CERT), cert.as_bytes())?;
        write_secret(&folder.join(KEY), key.as_bytes())?;
        let signing = if identity.signs() {
            Some(SigningKey::create(&folder.join(SIGN_KEY))?.public())
        } else {
            None
        };
        roster.put(identity, signing);
        Ok(())
    }
}

fn make_private_dir(path: &Path) -> Result<(), TrustError> {
    use std::os::unix::fs::DirBuilderExt;
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(path)
        .map_err(|e| TrustError::io(path, e))
}

/// Read a text file, naming it on failure.
pub(crate) fn read_file(path: &Path) -> Result<String, TrustError> {
    std::fs::read_to_string(path).map_err(|e| TrustError::io(path, e))
}

/// Write a private file: created 0600 before any byte is in it.
pub(crate) fn write_secret(path: &Path, bytes: &[u8]) -> Result<(), TrustError> {
    write_with_mode(path, bytes, 0o600)
}

/// Write a file anyone on the host may read (certificates, public keys, the roster).
pub(crate) fn write_public(path: &Path, bytes: &[u8]) -> Result<(), TrustError> {
    write_with_mode(path, bytes, 0o644)
}

fn write_with_mode(path: &Path, bytes: &[u8], mode: u32) -> Result<(), TrustError> {
    // Written beside and renamed, so a reader never sees half a key or roster.
    let tmp = path.with_extension("tmp");
    let _ = std::fs::remove_file(&tmp);
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(mode)
        .open(&tmp)
        .map_err(|e| TrustError::io(&tmp, e))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(|e| TrustError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| TrustError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn mode(p: &Path) -> u32 {
        std::fs::metadata(p).unwrap().permissions().mode() & 0o777
    }

    #[test]
    fn init_add_revoke() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("keys");
        let alice = Identity::Operator("alice".into());
        let dir = KeysDir::init(&path, "f", &[Identity::KbStore, alice.clone()], &[]).unwrap();
        assert!(KeysDir::init(&path, "f", &[], &[]).is_err());
        let tls = dir.tls(&Identity::KbStore).unwrap();
        assert_eq!(mode(&tls.key), 0o600);
        assert_eq!(mode(&path.join("authority/ca.key.pem")), 0o600);
        assert_eq!(mode(&path.join("operator/alice/sign.key")), 0o600);
        let roster = dir.roster().unwrap();
        assert_eq!(roster.version, 1);
        assert!(
            roster
                .signers(crate::identity::Role::Operator)
                .contains_key("operator/alice")
        );

        let cell = Identity::Cell("c1".into());
        dir.add(&cell, &["10.0.0.5".into()]).unwrap();
        assert!(dir.roster().unwrap().has(&cell));
        assert!(dir.revoke(&alice).unwrap());
        let roster = dir.roster().unwrap();
        assert_eq!(roster.version, 3);
        assert!(!roster.has(&alice));
        assert_eq!(roster.revoked, vec!["operator/alice".to_string()]);
        assert!(dir.signing_key(&alice).is_err());
    }

    #[test]
    fn an_edited_roster_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = KeysDir::init(tmp.path(), "f", &[Identity::KbStore], &[]).unwrap();
        let p = tmp.path().join(ROSTER_FILE);
        let text = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, text.replace("kb-store", "operator/mallory")).unwrap();
        assert!(matches!(dir.roster(), Err(TrustError::Roster { .. })));
    }
}
