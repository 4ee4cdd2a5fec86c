//! Ed25519 signing keys, and the exact bytes each kind of signed message is signed over.
//!
//! A signature never covers a re-encoding: each message kind has a digest over its fields,
//! length-prefixed and domain-separated (kind and fleet), so that bytes signed as one kind or
//! for one fleet never verify as another.

use std::fmt;
use std::path::Path;

use ring::signature::{ED25519, Ed25519KeyPair, KeyPair, UnparsedPublicKey};
use sha2::{Digest, Sha256};
use wire::msg;

use crate::TrustError;
use crate::keys_dir::{read_file, write_secret};

/// An ed25519 private key (PKCS#8), held by kb-store, operators and the fleet's root.
pub struct SigningKey {
    pair: Ed25519KeyPair,
}

impl fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Never the key itself: keys are never logged.
        write!(f, "SigningKey({})", self.public())
    }
}

impl SigningKey {
    /// A new random key, and its PKCS#8 bytes to store.
    pub fn generate() -> Result<(SigningKey, Vec<u8>), TrustError> {
        let rng = ring::rand::SystemRandom::new();
        let pkcs8 = Ed25519KeyPair::generate_pkcs8(&rng)
            .map_err(|e| TrustError::crypto("generating an ed25519 key", e))?;
        let key = Self::from_pkcs8(pkcs8.as_ref())?;
        Ok((key, pkcs8.as_ref().to_vec()))
    }

    /// A key from its PKCS#8 bytes.
    pub fn from_pkcs8(bytes: &[u8]) -> Result<SigningKey, TrustError> {
        let pair = Ed25519KeyPair::from_pkcs8(bytes)
            .map_err(|e| TrustError::crypto("reading an ed25519 key", e))?;
        Ok(SigningKey { pair })
    }

    /// Read a key file written by [`SigningKey::create`] (hex PKCS#8).
    pub fn load(path: &Path) -> Result<SigningKey, TrustError> {
        let text = read_file(path)?;
        let bytes = hex::decode(text.trim())
            .map_err(|e| TrustError::crypto(format!("reading {}", path.display()), e))?;
        Self::from_pkcs8(&bytes)
    }

    /// A new key written to `path` with 0600 permissions.
    pub fn create(path: &Path) -> Result<SigningKey, TrustError> {
        let (key, pkcs8) = Self::generate()?;
        write_secret(path, hex::encode(pkcs8).as_bytes())?;
        Ok(key)
    }

    /// Its public key.
    pub fn public(&self) -> PublicKey {
        let mut out = [0u8; 32];
        out.copy_from_slice(self.pair.public_key().as_ref());
        PublicKey(out)
    }

    /// The signature of `message`.
    pub fn sign(&self, message: &[u8]) -> Vec<u8> {
        self.pair.sign(message).as_ref().to_vec()
    }
}

/// An ed25519 public key; shown and stored as lower-case hex.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct PublicKey(pub [u8; 32]);

impl PublicKey {
    /// Whether `signature` is this key's signature of `message`.
    pub fn verifies(&self, message: &[u8], signature: &[u8]) -> bool {
        UnparsedPublicKey::new(&ED25519, &self.0)
            .verify(message, signature)
            .is_ok()
    }

    /// Parse the hex form.
    pub fn from_hex(text: &str) -> Result<PublicKey, TrustError> {
        let bytes = hex::decode(text.trim())
            .map_err(|e| TrustError::crypto("reading an ed25519 public key", e))?;
        let arr: [u8; 32] = bytes.try_into().map_err(|b: Vec<u8>| {
            TrustError::crypto(
                "reading an ed25519 public key",
                format!("{} bytes, expected 32", b.len()),
            )
        })?;
        Ok(PublicKey(arr))
    }
}

impl fmt::Display for PublicKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&hex::encode(self.0))
    }
}

impl fmt::Debug for PublicKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PublicKey({self})")
    }
}

/// A length-prefixed, domain-separated digest of a message's fields.
struct Signed(Sha256);

impl Signed {
    fn new(kind: &str, fleet: &str) -> Self {
        let mut s = Signed(Sha256::new());
        s.field(b"kitfleet-signed-v1");
        s.field(kind.as_bytes());
        s.field(fleet.as_bytes());
        s
    }

    fn field(&mut self, bytes: &[u8]) -> &mut Self {
        self.0.update((bytes.len() as u64).to_le_bytes());
        self.0.update(bytes);
        self
    }

    fn number(&mut self, n: u64) -> &mut Self {
        self.field(&n.to_le_bytes())
    }

    fn finish(self) -> Vec<u8> {
        self.0.finalize().to_vec()
    }
}

/// What an operator signs when pushing skills: every file's name and exact text, and the
/// origin.
pub fn skill_push_message(fleet: &str, push: &msg::SkillPush) -> Vec<u8> {
    let mut s = Signed::new("skill-push", fleet);
    s.number(push.sources.len() as u64);
    for src in &push.sources {
        s.field(src.file.as_bytes()).field(src.xml.as_bytes());
    }
    s.field(push.origin.as_bytes());
    s.finish()
}

/// What an operator signs when pushing workstation files: the files, the origin and the
/// cells to bind.
pub fn ontology_push_message(fleet: &str, push: &msg::OntologyPush) -> Vec<u8> {
    let mut s = Signed::new("ontology-push", fleet);
    s.number(push.sources.len() as u64);
    for src in &push.sources {
        s.field(src.file.as_bytes()).field(src.xml.as_bytes());
    }
    s.field(push.origin.as_bytes());
    s.number(push.cells.len() as u64);
    for c in &push.cells {
        s.field(c.as_bytes());
    }
    s.finish()
}

/// What kb-store signs when it publishes a skill document: its name, version, content hash
/// and the set hash. The receiver checks the content hash against the text itself.
pub fn skill_document_message(fleet: &str, doc: &msg::SkillDocument) -> Vec<u8> {
    let mut s = Signed::new("skill-document", fleet);
    s.field(doc.name.as_bytes())
        .number(doc.version)
        .field(doc.content_hash.as_bytes())
        .field(doc.set_hash.as_bytes());
    s.finish()
}

/// What kb-store signs when it publishes a workstation document: kind, name, version,
/// content hash, the designs it is the goal of and the cells bound to it (a binding changes
/// without a new version, so the cells are signed too).
pub fn ontology_document_message(fleet: &str, doc: &msg::OntologyDocument) -> Vec<u8> {
    let mut s = Signed::new("ontology-document", fleet);
    s.number(doc.kind as u64)
        .field(doc.name.as_bytes())
        .number(doc.version)
        .field(doc.content_hash.as_bytes());
    s.number(doc.designs.len() as u64);
    for d in &doc.designs {
        s.field(d.as_bytes());
    }
    s.number(doc.cells.len() as u64);
    for c in &doc.cells {
        s.field(c.as_bytes());
    }
    s.finish()
}

/// What the fleet's root signs: a roster file's exact bytes.
pub fn roster_message(fleet: &str, roster_bytes: &[u8]) -> Vec<u8> {
    let mut s = Signed::new("roster", fleet);
    s.field(roster_bytes);
    s.finish()
}

/// Lower-case hex SHA-256 of a text, as documents carry it in `content_hash`.
pub fn content_hash(text: &str) -> String {
    hex::encode(Sha256::digest(text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signature_verifies_only_for_its_bytes_and_key() {
        let (key, _) = SigningKey::generate().unwrap();
        let (other, _) = SigningKey::generate().unwrap();
        let sig = key.sign(b"hello");
        assert!(key.public().verifies(b"hello", &sig));
        assert!(!key.public().verifies(b"hellO", &sig));
        assert!(!other.public().verifies(b"hello", &sig));
        assert_eq!(
            PublicKey::from_hex(&key.public().to_string()).unwrap(),
            key.public()
        );
    }

    #[test]
    fn kinds_and_fleets_are_separated() {
        let doc = msg::SkillDocument {
            name: "a".into(),
            version: 1,
            ..Default::default()
        };
        assert_ne!(
            skill_document_message("f1", &doc),
            skill_document_message("f2", &doc)
        );
        let push = msg::SkillPush::default();
        assert_ne!(skill_push_message("f", &push), roster_message("f", b""));
    }

    #[test]
    fn a_moved_boundary_between_fields_changes_the_digest() {
        let a = msg::SkillDocument {
            name: "ab".into(),
            content_hash: "c".into(),
            ..Default::default()
        };
        let b = msg::SkillDocument {
            name: "a".into(),
            content_hash: "bc".into(),
            ..Default::default()
        };
        assert_ne!(
            skill_document_message("f", &a),
            skill_document_message("f", &b)
        );
    }
}
