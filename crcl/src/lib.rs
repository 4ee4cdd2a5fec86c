//! NIST CRCL command and status types, an XSD-conformant XML codec, stream framing and TCP halves.
//!
//! The types mirror CRCLCommands.xsd, CRCLStatus.xsd and DataPrimitives.xsd one to one; the
//! crate does no geometry (poses are plain `f64` structs).

#![warn(missing_docs)]

pub mod client;
pub mod error;
pub mod framing;
pub mod server;
pub mod types;
pub mod units;
pub mod xml;

pub use client::CrclClient;
pub use error::{CrclError, DecodeError, EncodeError, FrameError};
pub use framing::{FrameDecoder, FrameReader};
pub use server::{CrclHandler, serve};
pub use types::*;
pub use units::Units;
pub use xml::{
    Document, decode_command_instance, decode_document, decode_program, decode_status,
    encode_command_instance, encode_document, encode_program, encode_status,
};

/// The TCP port CRCL servers listen on by default (CRCL4Java's choice).
pub const DEFAULT_PORT: u16 = 64444;
