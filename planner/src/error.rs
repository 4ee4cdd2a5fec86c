//! The planner's error type: every variant names where the problem is and what was expected.

use std::path::PathBuf;

/// Everything that can go wrong while reading, grounding, solving or running an external planner.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// Malformed PDDL or plan text, or a name used inconsistently with its declaration.
    #[error("{file}:{line}:{col}: {message}")]
    Syntax {
        /// Label of the text (usually its path).
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        col: u32,
        /// What was wrong and what was expected.
        message: String,
    },
    /// Lists (or arithmetic) nested deeper than the parser's limit; points at the first
    /// level past it.
    #[error("{file}:{line}:{col}: {what} nest deeper than {limit} levels")]
    TooDeep {
        /// Label of the text.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        col: u32,
        /// What nests, e.g. "lists".
        what: &'static str,
        /// The limit.
        limit: usize,
    },
    /// A requirement flag the planner does not implement, and the file needs it.
    #[error("{file}:{line}:{col}: requirement {name} is not supported{detail}")]
    Unsupported {
        /// Label of the text.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        col: u32,
        /// The requirement, e.g. `:durative-actions`.
        name: String,
        /// Where it is used, if the file uses it.
        detail: String,
    },
    /// The grounded task would be too large to hold.
    #[error("grounding {action}: {message}")]
    Grounding {
        /// The action schema being grounded.
        action: String,
        /// What overflowed.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An external planner could not be started or produced no usable plan.
    #[error("external planner `{command}`: {message}")]
    External {
        /// The command line that was run.
        command: String,
        /// What went wrong, with the tail of its output.
        message: String,
    },
}

impl PlanError {
    /// A syntax error at a position of a labelled text.
    pub fn syntax(file: &str, pos: crate::lexer::Pos, message: impl Into<String>) -> Self {
        PlanError::Syntax {
            file: file.to_string(),
            line: pos.line,
            col: pos.col,
            message: message.into(),
        }
    }

    /// Nesting past `limit` at a position of a labelled text.
    pub fn too_deep(file: &str, pos: crate::lexer::Pos, what: &'static str, limit: usize) -> Self {
        PlanError::TooDeep {
            file: file.to_string(),
            line: pos.line,
            col: pos.col,
            what,
            limit,
        }
    }
}
