//! One module per subcommand; each owns its arguments and its `run`.

pub mod bench;
pub mod cell;
pub mod cell_reset;
pub mod demo;
pub mod failure_args;
pub mod fleet_args;
pub mod kb;
pub mod ontology;
pub mod ontology_kb;
pub mod orchestrator;
pub mod order;
pub mod pddl;
pub mod plan;
pub mod router;
pub mod sim;
pub mod skill;
pub mod watch;
