//! PDDL generation: domains from the SOAP ontology or from skill documents, problems from
//! workstation files.

pub mod ast;
mod facts;
mod fluents;
mod names;
mod problem;
mod soap_domain;
mod world;

pub use facts::{facts, is_a};
pub use fluents::{NIST_INITIAL_VALUES, fluents};
pub use names::{arguments, typed_params};
pub use problem::{ProblemError, problem_from_workstations};
pub use soap_domain::domain_from_soap;
pub use world::{PlanObject, World};
