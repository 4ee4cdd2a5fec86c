//! One module per subcommand; each owns its arguments and its `run`.

/// The inspect-part skill document of the paper's section 3.4, shipped beside the core set:
/// the demo pushes it.
pub const INSPECT_PART: &str = include_str!("../../../ontology/skills/extra/inspect-part.xml");

pub mod admission_args;
pub mod cell;
pub mod cell_reset;
pub mod console;
pub mod demo;
pub mod failure_args;
pub mod fleet_args;
pub mod kb;
pub mod keys;
pub mod ontology;
pub mod ontology_kb;
pub mod orchestrator;
pub mod order;
pub mod pddl;
pub mod plan;
pub mod router;
pub mod security;
pub mod sim;
pub mod skill;
pub mod watch;
