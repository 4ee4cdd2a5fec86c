//! The errors of the store and the server, each with what was being done (the client side's
//! are `kb_client::ClientError`).

pub use sql_store::StoreError;

/// Why kb-store could not start or keep serving.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The SQL store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A key, config or Zenoh operation failed.
    #[error(transparent)]
    Wire(#[from] wire::WireError),
    /// The stored skills do not form a valid set (e.g. the ontology changed under them).
    #[error("the stored skills do not validate: {}", .0.join("; "))]
    InvalidStoredSet(Vec<String>),
    /// The shipped skill set used to seed an empty store does not validate.
    #[error("the shipped skill set does not validate: {}", .0.join("; "))]
    InvalidShippedSet(Vec<String>),
    /// The stored ontology is not a catalog (e.g. the workstation loader changed under it).
    #[error("the stored ontology does not load: {0}")]
    InvalidStoredOntology(String),
    /// The workstation files of `--ontology DIR` were refused, one `file:line:col: problem`
    /// each; nothing was stored.
    #[error("the ontology push was refused, nothing stored:\n{}", .0.join("\n"))]
    OntologyRejected(Vec<String>),
    /// A workstation file of `--ontology DIR` could not be read or parsed.
    #[error("workstation {file}: {reason}")]
    Workstation {
        /// The file or stored name.
        file: String,
        /// What went wrong.
        reason: String,
    },
}
