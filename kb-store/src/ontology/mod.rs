//! The ontology on the bus: NIST workstation files (cells' models and kit designs' goals),
//! versioned in the store like skills and published on `kb/ontology/workstations/<name>`.
//!
//! - [`check`]: checking a push (every file loads, names and designs are unique, `--cell`
//!   names one workstation), pure.
//! - [`apply`]: storing a checked push in one transaction and the catalog after it; what
//!   `kb serve --ontology DIR` does at start.
//! - [`publish`]: the live puts and the queryable's answers; late joiners are served as for
//!   skills (see [`crate::publish`]).

pub mod apply;
pub mod check;
pub mod publish;
