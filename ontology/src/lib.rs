//! The knowledge model of kitfleet: NIST kitting workstations, the SOAP PDDL ontology and
//! kitfleet's skill documents, with validation, PDDL generation and SQL generation.

pub mod pddl;
pub mod skill;
pub mod soap;
pub mod sql;
pub mod workstation;
pub mod xml;
