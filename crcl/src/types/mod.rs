//! The CRCL data model: plain Rust types mirroring NIST's XSDs, in SI-agnostic f64 fields.

pub mod command;
pub mod primitives;
pub mod status;

pub use command::*;
pub use primitives::*;
pub use status::*;
