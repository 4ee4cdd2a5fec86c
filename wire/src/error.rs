//! The one error type of the wire crate.

use crate::keys::KeyError;

/// What went wrong building keys or config, opening Zenoh, or decoding a message.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    /// A name or received key that does not fit the fleet's key scheme.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A payload that does not decode as the message it should be.
    #[error("cannot decode {message} from {len} bytes: {source}")]
    Decode {
        /// The protobuf full name of the expected message, e.g. `kitfleet.v1.CellStatus`.
        message: String,
        /// The payload's length, to tell an empty payload from a wrong one.
        len: usize,
        /// prost's reason.
        source: prost::DecodeError,
    },
    /// A payload over its kind's size limit ([`crate::limits`]), refused before decoding.
    #[error("kitfleet.v1.{message} of {len} bytes is over its limit of {limit} bytes; not decoded")]
    TooLarge {
        /// The message's name in `kitfleet.proto`.
        message: &'static str,
        /// The payload's length.
        len: usize,
        /// The kind's limit.
        limit: usize,
    },
    /// A payload whose field is over its cap ([`crate::limits::FieldCap`]), refused before
    /// decoding.
    #[error(
        "kitfleet.v1.{message}.{field} has {got} {what}, over its limit of {limit}; not decoded"
    )]
    FieldOverLimit {
        /// The message's name in `kitfleet.proto`.
        message: &'static str,
        /// The field's name.
        field: &'static str,
        /// What was counted: occurrences or bytes.
        what: &'static str,
        /// How many there are.
        got: usize,
        /// The cap.
        limit: usize,
    },
    /// A Zenoh config value or file that Zenoh refused.
    #[error("zenoh config: {what}: {source}")]
    Config {
        /// Which setting or file.
        what: String,
        /// Zenoh's reason.
        source: zenoh::Error,
    },
    /// A Zenoh operation that failed.
    #[error("zenoh: {what}: {source}")]
    Zenoh {
        /// What was being done, with the key involved.
        what: String,
        /// Zenoh's reason.
        source: zenoh::Error,
    },
    /// Something awaited did not arrive in time.
    #[error("timed out after {waited:?} waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long.
        waited: std::time::Duration,
    },
}

impl WireError {
    /// A Zenoh failure with what was being done.
    pub fn zenoh(what: impl Into<String>, source: zenoh::Error) -> Self {
        WireError::Zenoh {
            what: what.into(),
            source,
        }
    }
}
