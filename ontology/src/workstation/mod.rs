//! NIST kitting workstations: the typed model and its loaders.

pub mod model;

pub use model::*;
