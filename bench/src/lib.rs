//! kitfleet's benchmarks, kept out of the product's libraries and binary: the `kitfleet bench`
//! subcommands (each prints its figure beside a baseline), the workloads they run, the PDDL
//! problem families the planner bench and the planner's tests solve, and what they measure
//! with. The micro-benchmarks are criterion benches under `benches/`.

pub mod cmd;
pub mod families;
pub mod fleet_sim;
pub mod measure;
pub mod verify_cell;

pub use cmd::{BenchCommand, NistWorkstations, run};

/// The inspect-part skill document of the paper's section 3.4, shipped beside the core set:
/// the faults bench runs the shipped skills with it pushed, as the demo's fleet does.
pub const INSPECT_PART: &str = include_str!("../../ontology/skills/extra/inspect-part.xml");
