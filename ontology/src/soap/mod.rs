//! The SOAP PDDL ontology (NIST `soapInstances.xml`): requirements, types, predicates with their RCC-8 state-relation groups, functions and actions.

mod error;
mod load;
mod model;
pub mod rcc8;
mod schema;

pub use error::SoapError;
pub use load::{load_document, load_file, load_str};
pub use model::*;
pub use rcc8::{Axis, Rcc8, Rcc8Expr, Rcc8Term};
pub use schema::SoapSchema;
