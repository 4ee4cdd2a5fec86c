//! What is wrong with a skill document, and where.

use crate::xml::{SourceLoc, XmlError, XmlProblem};

/// A rejected skill document: where and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{loc}: {problem}")]
pub struct SkillError {
    /// File, line and column of the offending element.
    pub loc: SourceLoc,
    /// What is wrong.
    pub problem: SkillProblem,
}

impl SkillError {
    /// An error at a location.
    pub fn new(loc: &SourceLoc, problem: SkillProblem) -> Self {
        SkillError {
            loc: loc.clone(),
            problem,
        }
    }
}

impl From<XmlError> for SkillError {
    fn from(e: XmlError) -> Self {
        SkillError {
            loc: e.loc,
            problem: match e.problem {
                XmlProblem::Malformed(message) => SkillProblem::Malformed(message),
                XmlProblem::TooDeep { limit } => SkillProblem::TooDeep { limit },
            },
        }
    }
}

/// The kinds of problem a skill document can have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SkillProblem {
    /// Not well-formed XML.
    #[error("malformed XML: {0}")]
    Malformed(String),
    /// Elements nest deeper than the XML tree builder's limit.
    #[error("elements nest deeper than {limit} levels")]
    TooDeep {
        /// The limit, [`crate::xml::MAX_DEPTH`].
        limit: usize,
    },
    /// Well-formed, but not a skill document of this format (missing attribute, stray element).
    #[error("{0}")]
    Structure(String),
    /// A name that is not in the basis set.
    #[error("unknown {kind} `{name}`; the basis set has: {known}")]
    UnknownPrimitive {
        /// Which vocabulary, e.g. "CRCL command".
        kind: &'static str,
        /// The name used.
        name: String,
        /// The terms of that vocabulary.
        known: String,
    },
    /// A reference to a predicate, ISR, function, parameter or type that no document defines.
    #[error("undefined {kind} `{name}`")]
    Undefined {
        /// What kind of thing, e.g. "predicate".
        kind: &'static str,
        /// The name used.
        name: String,
    },
    /// A parameter type that does not derive from SolidObject or SystemConstant.
    #[error(
        "parameter `{param}` has type `{ty}`, which does not derive from SolidObject or SystemConstant"
    )]
    NotAParameterType {
        /// The parameter.
        param: String,
        /// Its type.
        ty: String,
    },
    /// A call with the wrong number of arguments.
    #[error("{kind} `{name}` takes {expected} argument(s), but {found} are given")]
    Arity {
        /// What was called, e.g. "predicate".
        kind: &'static str,
        /// Its name.
        name: String,
        /// The expected count.
        expected: String,
        /// The count given.
        found: usize,
    },
    /// Recursive ISRs that refer to each other in a loop.
    #[error("recursive ISRs form a cycle: {}", .0.join(" -> "))]
    Cycle(Vec<String>),
    /// A SystemConstant that no document declares.
    #[error("SystemConstant `{0}` does not exist")]
    UnknownConstant(String),
    /// A sensing tolerance constant missing or unusable.
    #[error("{0}")]
    Tolerance(String),
    /// An argument of the wrong kind or type.
    #[error("{0}")]
    Mismatch(String),
    /// A CRCL command of the basis that no kitfleet cell executes in a skill.
    #[error("CRCL command `{command}` cannot be executed by a kitfleet cell: {why}")]
    NotExecutable {
        /// The command.
        command: String,
        /// Why a cell refuses it.
        why: &'static str,
    },
    /// A name defined twice.
    #[error(
        "{kind} `{name}` is already defined at {first}; mark one override=\"true\" to replace it"
    )]
    Duplicate {
        /// What kind of thing.
        kind: &'static str,
        /// The name.
        name: String,
        /// Where it was first defined.
        first: SourceLoc,
    },
}
