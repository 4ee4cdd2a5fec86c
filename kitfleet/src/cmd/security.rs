//! How a command proves who it is on the bus: `--keys DIR` (or `$KITFLEET_KEYS`) with
//! `--identity`, for mutual TLS and signatures; or plain TCP, with a warning on every start.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::Mutex;

use anyhow::Context;
use trust::{Identity, KeysDir, Seal, Verifier};

/// A command's standing on the bus.
pub enum Security {
    /// Plain TCP: no authentication, no access control, nothing signed or checked.
    Insecure,
    /// Mutual TLS as `identity`, with the keys in `dir`.
    Secured(Credentials),
}

/// An identity and the keys directory that holds its files.
pub struct Credentials {
    /// The fleet's keys (or a host's copy).
    pub dir: KeysDir,
    /// Who this process is.
    pub identity: Identity,
}

/// The identities this process opened sessions as (the demo opens several), for error
/// messages.
static OPENED_AS: Mutex<BTreeSet<String>> = Mutex::new(BTreeSet::new());

impl Security {
    /// From the flags: `keys` and `identity` (or `default`), or insecure.
    pub fn from_flags(
        keys: Option<&PathBuf>,
        identity: Option<&str>,
        insecure: bool,
        default: Identity,
    ) -> anyhow::Result<Security> {
        let Some(path) = keys.filter(|_| !insecure) else {
            eprintln!(
                "warning: insecure: plain TCP, no authentication, no access control, no \
                 signatures{}; give --keys DIR (from `kitfleet keys init`) to secure it",
                if insecure { "" } else { " (no --keys)" }
            );
            return Ok(Security::Insecure);
        };
        let identity = match identity {
            Some(name) => name.parse().context("--identity")?,
            None => default,
        };
        let dir = KeysDir::new(path);
        // Fails early, naming the missing file, rather than at the first link.
        dir.tls(&identity)?;
        dir.roster()
            .with_context(|| format!("--keys {}", path.display()))?;
        Ok(Security::Secured(Credentials { dir, identity }))
    }

    /// The credentials, if secured.
    pub fn credentials(&self) -> Option<&Credentials> {
        match self {
            Security::Insecure => None,
            Security::Secured(c) => Some(c),
        }
    }

    /// Make `config` mutual TLS as this identity; a router also enforces the roster's
    /// policy.
    pub fn apply(&self, config: &mut zenoh::Config) -> anyhow::Result<()> {
        let Some(c) = self.credentials() else {
            return Ok(());
        };
        let router = config.get_json("mode").is_ok_and(|m| m.contains("router"));
        let policy = if router {
            Some(trust::policy::access_control(&c.dir.roster()?)?)
        } else {
            None
        };
        wire::tls::secure(config, &c.dir.tls(&c.identity)?, policy.as_ref())?;
        if let Ok(mut opened) = OPENED_AS.lock() {
            opened.insert(c.identity.to_string());
        }
        Ok(())
    }

    /// This identity's seal, for a command that signs what it pushes (`None` if insecure).
    pub fn seal(&self) -> anyhow::Result<Option<Seal>> {
        self.credentials()
            .map(|c| {
                Seal::load(&c.dir, &c.identity)
                    .with_context(|| format!("the signing key of {}", c.identity))
            })
            .transpose()
    }

    /// A verifier of kb-store's documents under the roster as it is now (`None` if
    /// insecure).
    pub fn pinned_verifier(&self) -> anyhow::Result<Option<Verifier>> {
        Ok(self
            .credentials()
            .map(|c| Verifier::pinned(&c.dir))
            .transpose()?)
    }
}

/// A line to add to an error that may be a silent denial: Zenoh drops a query or put the
/// routers' policy does not allow without a word, so the asker only sees a timeout.
fn denial_hint(error: &str) -> Option<String> {
    let (was, who) = {
        let opened = OPENED_AS.lock().ok()?;
        let all: Vec<&str> = opened.iter().map(String::as_str).collect();
        match all.as_slice() {
            [] => return None,
            [one] => (format!("was {one}"), one.to_string()),
            many => (
                format!("ran as {}", many.join(", ")),
                "the one that asked".into(),
            ),
        }
    };
    let timed_out = ["timed out", "timeout", "no reply", "no answer", "answered"]
        .iter()
        .any(|w| error.contains(w));
    timed_out.then(|| {
        format!(
            "this process {was}: if the fleet's policy does not let {who} do this, the \
             router dropped it silently (see `kitfleet keys policy DIR`)"
        )
    })
}

/// Print a command's error, and the note when it may be a silent denial; the exit code.
pub fn fail(error: &str) -> std::process::ExitCode {
    eprintln!("error: {error}");
    if let Some(hint) = denial_hint(error) {
        eprintln!("note: {hint}");
    }
    std::process::ExitCode::FAILURE
}

/// The identity operator commands take by default (`keys init` makes it).
pub fn operator() -> Identity {
    Identity::Operator("admin".into())
}

/// The identity read-only commands take by default (`keys init` makes it).
pub fn monitor() -> Identity {
    Identity::Monitor("watch".into())
}
