//! One module per subcommand; each owns its arguments and its `run`.

pub mod bench;
pub mod ontology;
pub mod pddl;
pub mod plan;
pub mod sim;
