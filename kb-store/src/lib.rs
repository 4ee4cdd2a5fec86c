//! The knowledge-base service: versioned skills and ontology in SQL, published over Zenoh,
//! with a plan library and a planning queryable; and the client side cells and operators use.
//!
//! Server side:
//! - [`store`]: every version of every skill, workstations, skill sets, plans (SQLite/PostgreSQL).
//! - [`push`]: checking a push against the whole current set.
//! - [`publish`]: how the current set reaches late joiners (the choice is documented there).
//! - [`plans`]: plan library and planning on demand.
//! - [`plan_jobs`]: about one planner job per core, a bounded queue ("busy" past it), and a
//!   job cancelled once its asker has gone.
//! - [`ontology`]: workstation models and kit designs, versioned and published; its
//!   [`OntologyFeed`] is the client side.
//! - [`server`]: [`KbServer`], the queryables and the `alive/kb` token.
//!
//! Client side:
//! - [`feed`]: [`SkillFeed`], each new validated skill set for a cell agent, and [`feed::acks`].
//! - [`client`]: [`KbClient`] (push, list, show) and [`PlanClient`].
//! - [`skillset`]: [`VersionedSet`], the set and its hash as kb-store and cells both build it,
//!   and [`skillset::ParsedDocs`], which keeps parsed documents so a new set parses only its changes.

pub mod client;
pub mod error;
pub mod feed;
mod follow;
pub mod ontology;
pub mod plan_jobs;
pub mod plans;
pub mod publish;
pub mod push;
pub mod server;
pub mod skillset;
pub mod store;

pub use client::{KbClient, PlanClient};
pub use error::{ClientError, ServeError, StoreError};
pub use feed::SkillFeed;
pub use ontology::{Catalog, OntologyFeed};
pub use server::{KbServer, ServeOptions};
pub use skillset::VersionedSet;
pub use store::Store;
