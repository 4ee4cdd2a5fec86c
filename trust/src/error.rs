//! What can go wrong with keys, certificates, signatures and the roster.

use std::path::PathBuf;

/// An error of the trust layer, naming the file or identity concerned.
#[derive(Debug, thiserror::Error)]
pub enum TrustError {
    /// Reading or writing a key, certificate or roster file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A key or certificate that could not be made or parsed.
    #[error("{what}: {why}")]
    Crypto {
        /// What was being made or read.
        what: String,
        /// The library's reason.
        why: String,
    },
    /// An identity name that is not `kb-store`, `orchestrator`, `router/NAME`, `cell/ID`,
    /// `sim/ID`, `operator/NAME` or `monitor/NAME`.
    #[error("invalid identity {name:?}: {why}")]
    InvalidIdentity {
        /// The rejected name.
        name: String,
        /// Which rule it broke.
        why: String,
    },
    /// A keys directory that lacks something it needs.
    #[error("{dir}: {why}")]
    KeysDir {
        /// The directory.
        dir: PathBuf,
        /// What is missing or wrong.
        why: String,
    },
    /// A roster whose signature does not verify under the pinned root key, or that is not
    /// valid JSON.
    #[error("roster {path}: {why}")]
    Roster {
        /// The roster file.
        path: PathBuf,
        /// Why it is refused.
        why: String,
    },
    /// A signature that does not verify, or a signer that is not trusted for what it signed.
    #[error("signature refused: {0}")]
    Signature(String),
}

impl TrustError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        TrustError::Io {
            path: path.into(),
            source,
        }
    }

    /// A cryptographic failure while doing `what`.
    pub fn crypto(what: impl Into<String>, why: impl std::fmt::Display) -> Self {
        TrustError::Crypto {
            what: what.into(),
            why: why.to_string(),
        }
    }
}
