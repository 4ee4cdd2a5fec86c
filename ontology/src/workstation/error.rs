//! What can go wrong when loading a workstation file; every variant names where.

use crate::xml::{SourceLoc, XmlError};

/// A workstation file that cannot be loaded.
#[derive(Debug, Clone, thiserror::Error)]
pub enum WorkstationError {
    /// The document is not well-formed XML.
    #[error(transparent)]
    Xml(#[from] XmlError),
    /// The root element is neither `KittingWorkstation` nor a `SOAP` document holding one.
    #[error("{loc}: not a kitting workstation: root element is <{root}>")]
    NotAWorkstation {
        /// Where the root element starts.
        loc: SourceLoc,
        /// The root element's name.
        root: String,
    },
    /// A required child element is missing or empty.
    #[error("{loc}: <{element}> has no <{child}>")]
    Missing {
        /// Where the parent element starts.
        loc: SourceLoc,
        /// The parent element.
        element: String,
        /// The missing child.
        child: String,
    },
    /// A value does not parse as what the schema says.
    #[error("{loc}: <{element}> {problem}")]
    BadValue {
        /// Where the element starts.
        loc: SourceLoc,
        /// The element holding the value.
        element: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A unit the loader cannot convert.
    #[error("{loc}: unknown {kind} unit `{unit}`")]
    UnknownUnit {
        /// Where the unit element starts.
        loc: SourceLoc,
        /// `length` or `angle`.
        kind: &'static str,
        /// The unit as written.
        unit: String,
    },
    /// Two things share a name.
    #[error("{loc}: `{name}` is defined twice (first at {first})")]
    Duplicate {
        /// The second definition.
        loc: SourceLoc,
        /// The first definition.
        first: SourceLoc,
        /// The shared name.
        name: String,
    },
    /// A reference (`RefObjectName`, `DesignName`, ...) names nothing of the right kind.
    #[error("{loc}: `{object}` refers to `{target}` ({field}), which names no {expected}")]
    Dangling {
        /// Where the reference is written.
        loc: SourceLoc,
        /// The object holding the reference.
        object: String,
        /// The element holding the reference.
        field: String,
        /// The name referred to.
        target: String,
        /// What kind of thing it should name.
        expected: &'static str,
    },
    /// A PrimaryLocation chain ends at an object that has no primary location.
    #[error(
        "{loc}: the location chain of `{object}` ({chain}) ends at `{end}`, not at the workstation"
    )]
    Unrooted {
        /// Where the object starts.
        loc: SourceLoc,
        /// The object whose chain fails.
        object: String,
        /// The chain, `a -> b -> c`.
        chain: String,
        /// The last object of the chain.
        end: String,
    },
    /// A PrimaryLocation chain loops.
    #[error("{loc}: the location chain of `{object}` is a cycle: {chain}")]
    Cycle {
        /// Where the object starts.
        loc: SourceLoc,
        /// The object whose chain loops.
        object: String,
        /// The chain, `a -> b -> a`.
        chain: String,
    },
}

impl WorkstationError {
    /// Where the problem is, so that callers can report it as fields (e.g. on the wire).
    pub fn loc(&self) -> &SourceLoc {
        match self {
            WorkstationError::Xml(e) => &e.loc,
            WorkstationError::NotAWorkstation { loc, .. }
            | WorkstationError::Missing { loc, .. }
            | WorkstationError::BadValue { loc, .. }
            | WorkstationError::UnknownUnit { loc, .. }
            | WorkstationError::Duplicate { loc, .. }
            | WorkstationError::Dangling { loc, .. }
            | WorkstationError::Unrooted { loc, .. }
            | WorkstationError::Cycle { loc, .. } => loc,
        }
    }

    /// The problem without its location prefix.
    pub fn problem(&self) -> String {
        let text = self.to_string();
        let prefix = format!("{}: ", self.loc());
        text.strip_prefix(&prefix)
            .map_or(text.clone(), str::to_string)
    }
}
