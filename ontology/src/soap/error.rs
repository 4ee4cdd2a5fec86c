//! What can go wrong when loading a SOAP document; every variant names where.

use crate::xml::{SourceLoc, XmlError};

/// A SOAP document that cannot be loaded.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SoapError {
    /// The document (or its schema) is not well-formed XML.
    #[error(transparent)]
    Xml(#[from] XmlError),
    /// A required element is missing or empty.
    #[error("{loc}: <{element}> has no <{child}>")]
    Missing {
        /// Where the parent starts.
        loc: SourceLoc,
        /// The parent element.
        element: String,
        /// The missing child.
        child: String,
    },
    /// A name refers to nothing of the expected kind.
    #[error("{loc}: `{name}` names no {expected}")]
    Undefined {
        /// Where the reference is written.
        loc: SourceLoc,
        /// The name.
        name: String,
        /// What it should name.
        expected: &'static str,
    },
    /// A value or element that the loader cannot interpret.
    #[error("{loc}: <{element}> {problem}")]
    Bad {
        /// Where the element starts.
        loc: SourceLoc,
        /// The element.
        element: String,
        /// What is wrong.
        problem: String,
    },
    /// A predicate or function used in an action takes a parameter type the action lacks.
    #[error(
        "{loc}: action `{action}` uses `{used}`, which needs a `{ty}` parameter the action does not have"
    )]
    MissingParameter {
        /// Where the use is written.
        loc: SourceLoc,
        /// The action.
        action: String,
        /// The predicate or function used.
        used: String,
        /// The parameter type.
        ty: String,
    },
}
