//! The flags that bound a service's queryables: queries in flight and each asker's rate.

use clap::Args;
use wire::admission::GateLimits;

/// How many queries a service's queryable takes at once, and from one asker per second.
#[derive(Args, Debug, Clone)]
pub struct AdmissionArgs {
    /// Queries one queryable handles at once; past it a query is answered "busy".
    #[arg(long, value_name = "N", default_value_t = GateLimits::default().in_flight)]
    pub queries_in_flight: usize,
    /// Queries one asker (a session) may send to one queryable per second, sustained; twice
    /// as many in a burst. Past it a query is answered "rate limited".
    #[arg(long, value_name = "N", default_value_t = GateLimits::default().per_second)]
    pub queries_per_sec: f64,
}

impl AdmissionArgs {
    /// The limits these flags ask for.
    pub fn limits(&self) -> GateLimits {
        GateLimits {
            in_flight: self.queries_in_flight.max(1),
            per_second: self.queries_per_sec.max(0.1),
            burst: (2.0 * self.queries_per_sec).max(1.0),
            ..GateLimits::default()
        }
    }
}
