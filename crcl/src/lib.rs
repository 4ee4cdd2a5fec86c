//! NIST CRCL command and status types, an XSD-conformant XML codec, stream framing and TCP halves.
//!
//! The types mirror CRCLCommands.xsd, CRCLStatus.xsd and DataPrimitives.xsd one to one; the
//! crate does no geometry (poses are plain `f64` structs).

pub mod server;
pub mod types;

pub use server::CrclHandler;
pub use types::*;

/// The TCP port CRCL servers listen on by default (CRCL4Java's choice).
pub const DEFAULT_PORT: u16 = 64444;
