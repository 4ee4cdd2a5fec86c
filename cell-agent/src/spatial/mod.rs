//! The spatial core of PredicateEvaluation (paper section 4.1.1): RCC-8 relations between
//! objects, computed per world plane and per axis from their 6-DOF poses and shapes, SOAP's
//! cardinal directions and Intermediate State Relations built from them, and a spatial index
//! that answers one-argument ISRs such as `In-Contact-With(endeffector)` over a whole cell.
//!
//! All lengths are metres in the workstation frame. Every relation is decided within two
//! bands (`band::Bands`): RCC-8 within the boundary band (`rcc8::classify_measures` states the
//! rule: a gap or an overlap of at most it counts as externally connected, and boundaries
//! within it of each other as touching), cardinal directions beyond the direction band on
//! centre offsets. BuildKit takes both from the skill set's sensing tolerance;
//! `DEFAULT_TOLERANCE` is only for benches and tests of geometry alone.

pub mod band;
pub mod body;
pub mod error;
pub mod expr;
pub mod index;
pub mod isr;
pub mod rcc8;
pub mod region;
pub mod relation;

pub use band::Bands;
pub use body::{Body, Solid, workstation_bodies};
pub use error::SpatialError;
pub use expr::{Reach, holds, reach};
pub use index::{BroadPhase, SpatialIndex};
pub use isr::Isr;
pub use rcc8::{Axis, CardinalDirection, Plane, Rcc8};
pub use relation::{DEFAULT_TOLERANCE, Relation, relate};
