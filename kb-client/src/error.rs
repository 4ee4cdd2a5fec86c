//! Why a call to kb-store failed.

/// Why a client-side call (push, list, show, plan, feed) failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// A key, decode or Zenoh operation failed.
    #[error(transparent)]
    Wire(#[from] wire::WireError),
    /// Nobody answered: kb-store is not reachable.
    #[error("no reply from kb-store on {key} (is `kitfleet kb serve` running and reachable?)")]
    NoReply {
        /// The key queried.
        key: String,
    },
    /// kb-store answered with an error.
    #[error("kb-store refused {key}: {reason}")]
    Refused {
        /// The key queried.
        key: String,
        /// Its reason.
        reason: String,
    },
}
