//! One module per subcommand; each owns its arguments and its `run`.

pub mod ontology;
pub mod pddl;
