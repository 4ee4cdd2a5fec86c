//! PDDL parser, grounding, heuristic search, plan validation and external-planner adapters.

pub mod ast;
pub mod error;
pub mod lexer;
pub mod parser;

pub use ast::{Domain, Problem};
pub use error::PlanError;
pub use parser::{parse_domain, parse_problem};
pub mod ground;
pub mod state;
pub mod task;
