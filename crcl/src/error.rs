//! Error types: decoding, encoding, framing, and the client/server error that wraps them.

use std::time::Duration;

/// A document that is not well-formed XML or does not match the CRCL schemas.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum DecodeError {
    /// The text is not well-formed XML.
    #[error("not well-formed XML near byte {position}: {message}")]
    Syntax {
        /// Byte offset where the parser stopped.
        position: u64,
        /// The parser's message.
        message: String,
    },
    /// Elements nest deeper than [`crate::xml::MAX_DEPTH`]; nothing deeper was built.
    #[error("elements nest deeper than {limit} levels at byte {position}")]
    TooDeep {
        /// The limit.
        limit: usize,
        /// Byte offset of the first start tag past it.
        position: u64,
    },
    /// The root element is not the expected document type.
    #[error("expected root element <{expected}>, found <{found}>")]
    WrongRoot {
        /// The root(s) that would have been accepted.
        expected: &'static str,
        /// The root found.
        found: String,
    },
    /// A required element is absent (or out of XSD order).
    #[error("{path}: missing element <{element}>")]
    Missing {
        /// Element path of the parent.
        path: String,
        /// The missing child.
        element: String,
    },
    /// An element the schema does not allow at this place.
    #[error("{path}: unexpected element <{element}>")]
    Unexpected {
        /// Element path of the parent.
        path: String,
        /// The unexpected child.
        element: String,
    },
    /// A leaf whose text is not a valid value of its type.
    #[error("{path}: {value:?} is not a valid {kind}")]
    BadValue {
        /// Element path of the leaf.
        path: String,
        /// The text found.
        value: String,
        /// The XSD type expected.
        kind: &'static str,
    },
    /// An abstract element without a usable `xsi:type`.
    #[error("{path}: xsi:type {found:?} is not one of {expected}")]
    BadType {
        /// Element path.
        path: String,
        /// The xsi:type found (empty when absent).
        found: String,
        /// What would have been accepted.
        expected: String,
    },
}

/// A value that cannot be written as a schema-valid document.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum EncodeError {
    /// A program's InitCanon/EndCanon slot or a MiddleCommand holds the wrong command.
    #[error("program {slot} holds a {found}, which the schema does not allow there")]
    ProgramShape {
        /// `InitCanon`, `EndCanon` or `MiddleCommand[i]`.
        slot: String,
        /// The xsi:type name of the command found.
        found: &'static str,
    },
}

/// A byte stream that does not frame into whole XML documents.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// A document ended (or a new one began) before its root element closed.
    #[error("truncated message: {0}")]
    Truncated(String),
    /// Markup that cannot belong to a CRCL document, e.g. mismatched end tags.
    #[error("malformed message: {0}")]
    Malformed(String),
    /// A message bigger than the decoder's limit.
    #[error("message exceeds {limit} bytes without its root element closing")]
    TooLarge {
        /// The limit in bytes.
        limit: usize,
    },
    /// A whole document that is not UTF-8.
    #[error("message is not UTF-8: {0}")]
    NotUtf8(#[from] std::string::FromUtf8Error),
    /// The transport failed.
    #[error("reading the stream: {0}")]
    Io(#[from] std::io::Error),
}

/// What the TCP client and server report.
#[derive(Debug, thiserror::Error)]
pub enum CrclError {
    /// Connecting, reading or writing the socket failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The stream did not frame.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// A framed message did not decode.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// The peer sent a document of the wrong kind (e.g. a command where a status was due).
    #[error("expected a {expected} message, got {found}")]
    UnexpectedMessage {
        /// What was due.
        expected: &'static str,
        /// What arrived.
        found: &'static str,
    },
    /// The peer closed the connection.
    #[error("connection closed by peer")]
    Closed,
    /// The controller reported `CRCL_Error` for the command.
    #[error("command {id} failed: {description}")]
    CommandFailed {
        /// The CommandID.
        id: i64,
        /// The StateDescription (empty when the controller gave none).
        description: String,
    },
    /// The command did not reach Done or Error in time.
    #[error("command {id} not done after {timeout:?}")]
    Timeout {
        /// The CommandID.
        id: i64,
        /// The timeout that expired.
        timeout: Duration,
    },
}
