//! A kit's attempts: each cell's try at building it, and how many tries a kit gets.

use crate::breaker::BreakerConfig;
use crate::order::CellId;
use std::fmt;

/// How an attempt ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The cell built the kit.
    Built,
    /// The cell gave up on it (BuildKit failed past recovery).
    Failed,
}

impl Outcome {
    /// The name stored in SQL.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Built => "built",
            Outcome::Failed => "failed",
        }
    }

    /// The outcome named `name`, if it is one.
    pub fn parse(name: &str) -> Option<Outcome> {
        match name {
            "built" => Some(Outcome::Built),
            "failed" => Some(Outcome::Failed),
            _ => None,
        }
    }
}

/// One cell's try at a kit, as the cell reported its end.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    /// The cell that tried.
    pub cell: CellId,
    /// The epoch it was given.
    pub epoch: u32,
    /// Built or failed.
    pub outcome: Outcome,
    /// The cell's reason for a failure; empty for a verified build.
    pub reason: String,
    /// When the report was taken, Unix milliseconds.
    pub at_ms: i64,
}

impl fmt::Display for Attempt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {} (epoch {})",
            self.outcome.as_str(),
            self.cell,
            self.epoch
        )?;
        if !self.reason.is_empty() {
            write!(f, ": {}", self.reason)?;
        }
        Ok(())
    }
}

/// How the schedule treats failed kits: tries per kit, and each cell's circuit breaker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FailurePolicy {
    /// Failed attempts after which a kit is failed for good; at least 1.
    pub max_attempts: u32,
    /// When a cell whose kits keep failing is quarantined.
    pub breaker: BreakerConfig,
}

impl Default for FailurePolicy {
    fn default() -> Self {
        FailurePolicy {
            max_attempts: 3,
            breaker: BreakerConfig::default(),
        }
    }
}

/// The reason of a kit whose attempts are used up: every attempt, numbered.
pub fn exhausted(attempts: &[Attempt]) -> String {
    let listed: Vec<String> = attempts
        .iter()
        .enumerate()
        .map(|(i, a)| format!("#{} {a}", i + 1))
        .collect();
    format!(
        "failed on every one of {} attempt(s): {}",
        attempts.len(),
        listed.join("; ")
    )
}
