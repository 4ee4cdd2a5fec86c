//! The knowledge-base service: versioned skills and ontology in SQL, published over Zenoh,
//! with a plan library and a planning queryable. The client side cells and operators use is
//! the `kb-client` crate.
//!
//! - [`store`]: every version of every skill, workstations, skill sets, plans (SQLite/PostgreSQL).
//! - [`push`]: checking a push against the whole current set.
//! - [`publish`]: how the current set reaches late joiners (the choice is documented there).
//! - [`plans`]: plan library and planning on demand.
//! - [`plan_jobs`]: about one planner job per core, a bounded queue ("busy" past it), and a
//!   job cancelled once its asker has gone.
//! - [`ontology`]: workstation models and kit designs, versioned and published.
//! - [`server`]: [`KbServer`], the queryables and the `alive/kb` token.

pub mod error;
pub mod ontology;
pub mod plan_jobs;
pub mod plans;
pub mod publish;
pub mod push;
pub mod server;
pub mod store;

pub use error::{ServeError, StoreError};
pub use server::{KbServer, ServeOptions};
pub use store::Store;
