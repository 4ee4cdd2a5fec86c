//! The flags that say how the orchestrator treats failed kits, for `orchestrator serve` and
//! `demo`: attempts per kit, and each cell's circuit breaker.

use clap::Args;
use orchestrator::{BreakerConfig, FailurePolicy};

/// How failed kits are retried and when a cell whose kits keep failing is quarantined.
#[derive(Args, Debug, Clone)]
pub struct FailureArgs {
    /// Attempts per kit: a kit a cell reports failed is built again (on another capable cell
    /// when there is one) until this many attempts failed, then it is failed with every reason.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_attempts: u32,
    /// Consecutive failed kits that quarantine a cell (its circuit breaker opens); 0: never.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub breaker_failures: u32,
    /// Seconds a quarantined cell gets no kit before one probe kit; doubled after each failed
    /// probe, up to 10 minutes.
    #[arg(long, value_name = "SECS", default_value_t = 30)]
    pub breaker_cool_down: u64,
}

impl FailureArgs {
    /// The orchestrator's policy these flags describe.
    pub fn policy(&self) -> FailurePolicy {
        let cool_down_ms =
            i64::try_from(self.breaker_cool_down.saturating_mul(1000)).unwrap_or(i64::MAX);
        FailurePolicy {
            max_attempts: self.max_attempts,
            breaker: BreakerConfig {
                threshold: self.breaker_failures,
                cool_down_ms,
                max_cool_down_ms: BreakerConfig::default().max_cool_down_ms.max(cool_down_ms),
            },
        }
    }
}
