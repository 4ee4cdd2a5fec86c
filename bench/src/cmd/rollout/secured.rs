//! `bench rollout --secured`: the same rollout on mutual TLS, every cell with its own
//! certificate, the operator's pushes sealed, kb-store's documents sealed and every cell
//! checking each one against its pinned roster, as a secured fleet runs.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use kb_store::server::KbTrust;
use trust::{Identity, KeysDir, Seal, Verifier};
use wire::msg;

/// A scratch fleet's keys and what the bench's processes sign and check with.
pub struct Secured {
    dir: KeysDir,
    /// The operator's seal, for the pushes.
    pub operator: Seal,
}

/// Who the bench's operator is.
fn operator() -> Identity {
    Identity::Operator("bench".into())
}

/// The bench's `i`-th cell (as `start_links` names them).
pub fn cell(i: usize) -> String {
    format!("cell{i:03}")
}

impl Secured {
    /// Keys for `fleet` in a scratch directory: kb-store, the operator and `cells` cells.
    pub fn init(fleet: &str, cells: usize) -> anyhow::Result<Secured> {
        let path: PathBuf =
            std::env::temp_dir().join(format!("kitfleet-bench-keys-{}", std::process::id()));
        let mut identities = vec![Identity::KbStore, operator()];
        identities.extend((0..cells).map(|i| Identity::Cell(cell(i))));
        let dir = KeysDir::init(&path, fleet, &identities, &[])
            .with_context(|| format!("making the bench's keys in {}", path.display()))?;
        let operator = Seal::load(&dir, &operator())?;
        Ok(Secured { dir, operator })
    }

    /// Make `config` mutual TLS as `identity`.
    fn secure(&self, config: &mut zenoh::Config, identity: &Identity) -> anyhow::Result<()> {
        wire::tls::secure(config, &self.dir.tls(identity)?, None)?;
        Ok(())
    }

    /// kb-store's session config, listening on loopback `port`.
    pub fn hub_config(&self, port: u16) -> anyhow::Result<zenoh::Config> {
        let mut config = wire::config::loopback(Some(port), &[])?;
        self.secure(&mut config, &Identity::KbStore)?;
        Ok(config)
    }

    /// Cell `i`'s session config, connecting to `endpoint`.
    pub fn cell_config(&self, i: usize, endpoint: &str) -> anyhow::Result<zenoh::Config> {
        let mut config = wire::config::loopback(None, &[endpoint.to_string()])?;
        self.secure(&mut config, &Identity::Cell(cell(i)))?;
        Ok(config)
    }

    /// kb-store's seal and its check of operators' pushes.
    pub fn kb_trust(&self) -> anyhow::Result<Arc<KbTrust>> {
        Ok(Arc::new(KbTrust {
            seal: Seal::load(&self.dir, &Identity::KbStore)?,
            operators: Verifier::live(&self.dir)?,
        }))
    }

    /// A cell's check of kb-store's documents, pinned now.
    pub fn verifier(&self) -> anyhow::Result<Verifier> {
        Ok(Verifier::pinned(&self.dir)?)
    }

    /// Median time to seal `doc` as kb-store does, and to check it as a cell does.
    pub fn seal_and_check(&self, doc: &msg::SkillDocument) -> anyhow::Result<(Duration, Duration)> {
        let kb = Seal::load(&self.dir, &Identity::KbStore)?;
        let verifier = self.verifier()?;
        let mut sealed = doc.clone();
        let seal = crate::measure::median(|| {
            kb.skill_document(&mut sealed);
            Ok(())
        })?;
        let check = crate::measure::median(|| Ok(verifier.skill_document(&sealed)?))?;
        Ok((seal, check))
    }

    /// Remove the scratch keys.
    pub fn remove(self) {
        let _ = std::fs::remove_dir_all(self.dir.path());
    }
}
