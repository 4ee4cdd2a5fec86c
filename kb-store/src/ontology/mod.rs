//! The ontology on the bus: NIST workstation files (cells' models and kit designs' goals),
//! versioned in the store like skills and published on `kb/ontology/workstations/<name>`.
//!
//! - [`catalog`]: [`Catalog`], the current documents parsed: workstations by name, each kit
//!   design's goal, each cell's workstation. kb-store and every client build it the same way.
//! - [`check`]: checking a push (every file loads, names and designs are unique, `--cell`
//!   names one workstation), pure.
//! - [`apply`]: storing a checked push in one transaction and the catalog after it; what
//!   `kb serve --ontology DIR` does at start.
//! - [`publish`]: the live puts and the queryable's answers; late joiners are served as for
//!   skills (see [`crate::publish`]).
//! - [`feed`]: [`OntologyFeed`], each new catalog for a cell, the orchestrator or `watch`.

pub mod apply;
pub mod catalog;
pub mod check;
pub mod feed;
pub mod publish;

pub use catalog::Catalog;
pub use feed::OntologyFeed;
