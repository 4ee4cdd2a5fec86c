//! The console's write side, which exists only for an operator: submitting orders and pushing
//! skills. The console crate only parses, guards and answers; the fleet's clients (and the
//! operator's key) stay with whoever starts the console, behind [`Writer`], so that the
//! console signs and sends exactly as the CLI does.

pub use futures::future::BoxFuture;
use serde::{Deserialize, Serialize};

/// The body of `POST /api/orders`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrderForm {
    /// The kit design, e.g. `kit_design_a2b1c1`.
    pub design: String,
    /// How many kits.
    pub quantity: u32,
    /// `normal` or `high`.
    #[serde(default)]
    pub priority: Priority,
}

/// How urgent an order from the page is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Priority {
    /// In submission order.
    #[default]
    Normal,
    /// Ahead of every normal kit not yet started.
    High,
}

/// The body of `POST /api/skills`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillForm {
    /// What the document is called in kb-store's errors (its file name, e.g. `pick.xml`).
    pub name: String,
    /// One skill XML document.
    pub xml: String,
}

/// One version kb-store accepted.
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
pub struct Accepted {
    /// The skill document's name.
    pub name: String,
    /// Its version now.
    pub version: u64,
    /// Its content hash.
    pub content_hash: String,
}

/// One validation error kb-store found, at `file:line:column`.
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
pub struct Invalid {
    /// The document's name as pushed.
    pub file: String,
    /// 1-based line.
    pub line: u32,
    /// 1-based column.
    pub column: u32,
    /// What is wrong.
    pub message: String,
}

/// What kb-store made of a push.
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Pushed {
    /// Every document is live at these versions.
    Accepted(Vec<Accepted>),
    /// Nothing changed, for these reasons.
    Rejected(Vec<Invalid>),
}

/// Why a write did not happen.
#[derive(Debug, Clone, thiserror::Error)]
pub enum WriteError {
    /// The fleet answered no (an orchestrator's refusal, with its reason).
    #[error("refused: {0}")]
    Refused(String),
    /// The fleet could not be asked (no answer, a transport error).
    #[error("{0}")]
    Failed(String),
}

/// An operator's hands on the fleet, given to the console by whoever holds the operator's
/// session and key.
pub trait Writer: Send + Sync + 'static {
    /// Who writes, e.g. `operator/alice`, shown on the page.
    fn operator(&self) -> String;
    /// Submit an order; its id.
    fn submit_order(&self, order: OrderForm) -> BoxFuture<'_, Result<String, WriteError>>;
    /// Push one skill document, signed by the operator.
    fn push_skill(&self, skill: SkillForm) -> BoxFuture<'_, Result<Pushed, WriteError>>;
}

/// A new random token for this process's pages, as 32 hex digits: a cross-site page cannot
/// read it, so a write that carries it came from one of ours.
pub fn new_token() -> Result<String, std::io::Error> {
    use std::io::Read;
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// `a == b` in time that depends only on their lengths, so that a guesser learns nothing
/// from how fast a wrong token is refused.
pub fn same_token(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_fresh_hex() {
        let (a, b) = (new_token().unwrap(), new_token().unwrap());
        assert_eq!(a.len(), 32);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
        assert!(same_token(&a, &a.clone()));
        assert!(!same_token(&a, &b));
        assert!(!same_token(&a, ""));
    }

    #[test]
    fn an_order_form_takes_a_priority_name() {
        let f: OrderForm =
            serde_json::from_str(r#"{"design":"d","quantity":2,"priority":"high"}"#).unwrap();
        assert_eq!((f.quantity, f.priority), (2, Priority::High));
        assert!(
            serde_json::from_str::<OrderForm>(r#"{"design":"d","quantity":1,"priority":"urgent"}"#)
                .is_err()
        );
    }
}
