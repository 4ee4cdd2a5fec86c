//! The client side of kb-store: what a cell, the orchestrator or the CLI needs to talk to it
//! over Zenoh and to fold what it publishes, without the SQL store or the server.
//!
//! - [`client`]: [`KbClient`] (push, list, show skills and workstation files) and [`PlanClient`].
//! - [`feed`]: [`SkillFeed`], each new validated skill set for a cell agent, and [`feed::acks`].
//! - [`skillset`]: [`VersionedSet`], the set and its hash as kb-store and cells both build it,
//!   and [`skillset::ParsedDocs`], which keeps parsed documents so a new set parses only its changes.
//! - [`catalog`]: [`Catalog`], the ontology's current documents parsed, as kb-store and every
//!   client build it.
//! - [`ontology_feed`]: [`OntologyFeed`], each new catalog for a cell, the orchestrator or `watch`.
//! - [`error`]: why a call failed, [`ClientError`].

pub mod catalog;
pub mod client;
pub mod error;
pub mod feed;
mod follow;
pub mod ontology_feed;
pub mod skillset;

pub use catalog::Catalog;
pub use client::{KbClient, PlanClient};
pub use error::ClientError;
pub use feed::SkillFeed;
pub use ontology_feed::OntologyFeed;
pub use skillset::VersionedSet;
