//! PDDL generation: domains from the SOAP ontology or from skill documents, problems from
//! workstation files.

pub mod ast;
