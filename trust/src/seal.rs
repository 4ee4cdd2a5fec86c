//! Signing what an identity sends ([`Seal`]) and checking what it receives ([`Verifier`]):
//! operators seal their pushes, kb-store seals every document it publishes, and a receiver
//! accepts only what a trusted key of the right role signed over those exact bytes.

use std::path::PathBuf;

use wire::msg;

use crate::identity::Role;
use crate::signing::{self, PublicKey, SigningKey};
use crate::{Identity, KeysDir, Roster, TrustError};

/// An identity's signing key, bound to its fleet.
#[derive(Debug)]
pub struct Seal {
    fleet: String,
    identity: Identity,
    key: SigningKey,
}

impl Seal {
    /// `identity`'s seal from its keys directory.
    pub fn load(dir: &KeysDir, identity: &Identity) -> Result<Seal, TrustError> {
        let fleet = dir.roster()?.fleet;
        Ok(Seal {
            fleet,
            identity: identity.clone(),
            key: dir.signing_key(identity)?,
        })
    }

    /// Who seals.
    pub fn identity(&self) -> &Identity {
        &self.identity
    }

    /// Sign a skill document as published now.
    pub fn skill_document(&self, doc: &mut msg::SkillDocument) {
        doc.signer = self.identity.to_string();
        doc.signature = self
            .key
            .sign(&signing::skill_document_message(&self.fleet, doc));
    }

    /// Sign a workstation document as published now.
    pub fn ontology_document(&self, doc: &mut msg::OntologyDocument) {
        doc.signer = self.identity.to_string();
        doc.signature = self
            .key
            .sign(&signing::ontology_document_message(&self.fleet, doc));
    }

    /// Sign a skill push.
    pub fn skill_push(&self, push: &mut msg::SkillPush) {
        push.signer = self.identity.to_string();
        push.signature = self
            .key
            .sign(&signing::skill_push_message(&self.fleet, push));
    }

    /// Sign an ontology push.
    pub fn ontology_push(&self, push: &mut msg::OntologyPush) {
        push.signer = self.identity.to_string();
        push.signature = self
            .key
            .sign(&signing::ontology_push_message(&self.fleet, push));
    }
}

/// Where a verifier finds the trusted keys.
#[derive(Debug, Clone)]
enum Source {
    /// The roster pinned at start (a cell: documents from the kb-store keys it started with).
    Pinned(Roster),
    /// The roster read again, under the pinned root key, for every check (kb-store: an
    /// operator added or revoked counts from the next push).
    Live { dir: PathBuf, root: PublicKey },
}

/// Checks signatures against the fleet's roster.
#[derive(Debug, Clone)]
pub struct Verifier {
    source: Source,
}

impl Verifier {
    /// Trust the roster of `dir` as it is now.
    pub fn pinned(dir: &KeysDir) -> Result<Verifier, TrustError> {
        Ok(Verifier {
            source: Source::Pinned(dir.roster()?),
        })
    }

    /// Trust the roster of `dir` as it is at each check, under the root key pinned now.
    pub fn live(dir: &KeysDir) -> Result<Verifier, TrustError> {
        let root = dir.root_public()?;
        dir.roster()?;
        Ok(Verifier {
            source: Source::Live {
                dir: dir.path().to_path_buf(),
                root,
            },
        })
    }

    fn roster(&self) -> Result<Roster, TrustError> {
        match &self.source {
            Source::Pinned(r) => Ok(r.clone()),
            Source::Live { dir, root } => Roster::load_verified(dir, root),
        }
    }

    /// `signature` by `signer` over `message`, where `signer` must be a current identity of
    /// `role`; returns the signer.
    fn check(
        &self,
        what: &str,
        role: Role,
        signer: &str,
        message: &[u8],
        signature: &[u8],
    ) -> Result<Identity, TrustError> {
        let refuse = |why: String| TrustError::Signature(format!("{what}: {why}"));
        if signature.is_empty() {
            return Err(refuse("it is not signed".into()));
        }
        let roster = self.roster()?;
        let Some(key) = roster.signers(role).get(signer).copied() else {
            let known = roster.revoked.iter().any(|r| r == signer);
            return Err(refuse(if known {
                format!("its signer {signer:?} was revoked")
            } else {
                format!(
                    "its signer {signer:?} is not a trusted {role:?} of fleet {}",
                    roster.fleet
                )
            }));
        };
        if !key.verifies(message, signature) {
            return Err(refuse(format!(
                "the signature is not {signer}'s over these bytes"
            )));
        }
        signer
            .parse()
            .map_err(|e: TrustError| refuse(e.to_string()))
    }

    fn fleet(&self) -> Result<String, TrustError> {
        Ok(self.roster()?.fleet)
    }

    /// A skill document as kb-store signed it, its text matching its hash.
    pub fn skill_document(&self, doc: &msg::SkillDocument) -> Result<(), TrustError> {
        let what = format!("skill document {} v{}", doc.name, doc.version);
        text_matches(&what, &doc.xml, &doc.content_hash)?;
        let message = signing::skill_document_message(&self.fleet()?, doc);
        self.check(&what, Role::KbStore, &doc.signer, &message, &doc.signature)
            .map(drop)
    }

    /// A workstation document as kb-store signed it, its text matching its hash.
    pub fn ontology_document(&self, doc: &msg::OntologyDocument) -> Result<(), TrustError> {
        let what = format!("workstation document {} v{}", doc.name, doc.version);
        text_matches(&what, &doc.xml, &doc.content_hash)?;
        let message = signing::ontology_document_message(&self.fleet()?, doc);
        self.check(&what, Role::KbStore, &doc.signer, &message, &doc.signature)
            .map(drop)
    }

    /// A skill push signed by a current operator; returns who.
    pub fn skill_push(&self, push: &msg::SkillPush) -> Result<Identity, TrustError> {
        let message = signing::skill_push_message(&self.fleet()?, push);
        self.check(
            "skill push",
            Role::Operator,
            &push.signer,
            &message,
            &push.signature,
        )
    }

    /// An ontology push signed by a current operator; returns who.
    pub fn ontology_push(&self, push: &msg::OntologyPush) -> Result<Identity, TrustError> {
        let message = signing::ontology_push_message(&self.fleet()?, push);
        self.check(
            "ontology push",
            Role::Operator,
            &push.signer,
            &message,
            &push.signature,
        )
    }
}

/// A document's text against its content hash; an empty text (a listing) has nothing to
/// check.
fn text_matches(what: &str, text: &str, hash: &str) -> Result<(), TrustError> {
    if text.is_empty() || signing::content_hash(text) == hash {
        Ok(())
    } else {
        Err(TrustError::Signature(format!(
            "{what}: its text does not match its content hash"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fleet() -> (tempfile::TempDir, KeysDir) {
        let tmp = tempfile::tempdir().unwrap();
        let dir = KeysDir::init(
            tmp.path(),
            "f",
            &[Identity::KbStore, Identity::Operator("alice".into())],
            &[],
        )
        .unwrap();
        (tmp, dir)
    }

    fn doc(xml: &str) -> msg::SkillDocument {
        msg::SkillDocument {
            name: "take-part".into(),
            version: 3,
            content_hash: signing::content_hash(xml),
            xml: xml.into(),
            set_hash: "s".into(),
            ..Default::default()
        }
    }

    #[test]
    fn a_sealed_document_verifies_and_a_tampered_one_does_not() {
        let (_t, dir) = fleet();
        let seal = Seal::load(&dir, &Identity::KbStore).unwrap();
        let verifier = Verifier::pinned(&dir).unwrap();
        let mut d = doc("<a/>");
        seal.skill_document(&mut d);
        verifier.skill_document(&d).unwrap();

        let mut higher = d.clone();
        higher.version = u64::MAX;
        assert!(
            verifier.skill_document(&higher).is_err(),
            "a forged version"
        );
        let mut text = d.clone();
        text.xml = "<b/>".into();
        assert!(verifier.skill_document(&text).is_err(), "other text");
        let mut rehashed = text.clone();
        rehashed.content_hash = signing::content_hash("<b/>");
        assert!(
            verifier.skill_document(&rehashed).is_err(),
            "other bytes, old signature"
        );
        let mut unsigned = doc("<a/>");
        unsigned.signer = "kb-store".into();
        assert!(verifier.skill_document(&unsigned).is_err(), "unsigned");
    }

    #[test]
    fn only_kb_store_signs_documents_and_only_operators_push() {
        let (_t, dir) = fleet();
        let verifier = Verifier::pinned(&dir).unwrap();
        let alice = Seal::load(&dir, &Identity::Operator("alice".into())).unwrap();
        let mut d = doc("<a/>");
        alice.skill_document(&mut d);
        assert!(verifier.skill_document(&d).is_err());
        let mut push = msg::SkillPush::default();
        alice.skill_push(&mut push);
        assert_eq!(
            verifier.skill_push(&push).unwrap(),
            Identity::Operator("alice".into())
        );
        let kb = Seal::load(&dir, &Identity::KbStore).unwrap();
        kb.skill_push(&mut push);
        assert!(verifier.skill_push(&push).is_err());
    }

    #[test]
    fn a_live_verifier_sees_a_revocation() {
        let (_t, dir) = fleet();
        let alice = Identity::Operator("alice".into());
        let seal = Seal::load(&dir, &alice).unwrap();
        let live = Verifier::live(&dir).unwrap();
        let pinned = Verifier::pinned(&dir).unwrap();
        let mut push = msg::SkillPush::default();
        seal.skill_push(&mut push);
        live.skill_push(&push).unwrap();
        dir.revoke(&alice).unwrap();
        let err = live.skill_push(&push).unwrap_err().to_string();
        assert!(err.contains("revoked"), "{err}");
        pinned.skill_push(&push).unwrap();
    }
}
