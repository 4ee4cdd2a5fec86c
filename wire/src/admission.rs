//! Admission of queries to a service's queryable: a bound on the handlers in flight, and a
//! token bucket per asker, both decided before a payload is decoded.
//!
//! **Who asks.** Every kitfleet client names its session in the selector parameter
//! [`ASKER_PARAM`] ([`ask_as`]). Zenoh 1.x tells a queryable nothing stable about the querier,
//! so the name is the sender's claim: the bucket keeps well-behaved peers from starving each
//! other (a cell in a retry loop, a script polling too fast), and the in-flight bound, the
//! router's access control and the per-message size limits hold against a peer that lies. A
//! query that names no asker shares one bucket with all the others that do not.
//!
//! **Overflow policy.** A query past either bound is answered at once with an error reply that
//! says which bound and when to try again ([`Refusal`]); nothing is queued, so a flood costs the
//! service one short reply per query and no memory.

use std::collections::HashMap;
use std::future::Future;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use zenoh::Session;
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{Query, Queryable};

/// The selector parameter in which a client names its session.
pub const ASKER_PARAM: &str = "asker";

/// The asker of a query that names none; it shares one bucket with askers that found no room.
const ANONYMOUS: &str = "";

/// The bounds of one queryable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateLimits {
    /// Handlers running at once; past it a query is refused as busy.
    pub in_flight: usize,
    /// Queries one asker may send per second, sustained.
    pub per_second: f64,
    /// Queries one asker may send at once after a quiet spell.
    pub burst: f64,
    /// Askers tracked at once; past it new askers share the anonymous bucket.
    pub askers: usize,
}

impl Default for GateLimits {
    /// Generous for any honest client (the demo polls a few times a second; a fleet of 1,000
    /// cells asks kb-store for one plan each per kit), tight enough that a loop cannot pin a
    /// service's cores.
    fn default() -> Self {
        GateLimits {
            in_flight: 64,
            per_second: 50.0,
            burst: 100.0,
            askers: 4096,
        }
    }
}

/// Why a query was not admitted; its `Display` is the error reply the asker reads.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// Too many handlers are running on this queryable.
    #[error("busy: {in_flight} queries in flight on {key}; try again")]
    Busy {
        /// The queryable's key expression.
        key: String,
        /// The bound that was reached.
        in_flight: usize,
    },
    /// The asker sent more than its share.
    #[error(
        "rate limited: asker {asker:?} sent more than {per_second} queries/s on {key}; try again in {} ms",
        retry_after.as_millis()
    )]
    RateLimited {
        /// The queryable's key expression.
        key: String,
        /// The asker as it named itself ("" for none).
        asker: String,
        /// The sustained rate allowed.
        per_second: f64,
        /// When its next query would be admitted.
        retry_after: Duration,
    },
}

/// One asker's tokens at one instant.
#[derive(Debug, Clone, Copy)]
struct Bucket {
    tokens: f64,
    at: Instant,
}

/// Token buckets by asker: the pure part of the gate, driven by explicit instants.
#[derive(Debug)]
pub struct Buckets {
    limits: GateLimits,
    by_asker: HashMap<String, Bucket>,
    /// Queries that name no asker, and askers that found no room.
    shared: Option<Bucket>,
}

impl Buckets {
    /// No asker seen yet.
    pub fn new(limits: GateLimits) -> Buckets {
        Buckets {
            limits,
            by_asker: HashMap::new(),
            shared: None,
        }
    }

    /// Take one token of `asker`'s at `now`, or say how long until one is there.
    pub fn take(&mut self, asker: &str, now: Instant) -> Result<(), Duration> {
        let GateLimits {
            per_second, burst, ..
        } = self.limits;
        let fresh = Bucket {
            tokens: burst,
            at: now,
        };
        let bucket = if asker != ANONYMOUS && self.has_room(asker, now) {
            self.by_asker.entry(asker.to_string()).or_insert(fresh)
        } else {
            self.shared.get_or_insert(fresh)
        };
        let elapsed = now.saturating_duration_since(bucket.at).as_secs_f64();
        bucket.tokens = (bucket.tokens + elapsed * per_second).min(burst);
        bucket.at = now;
        if bucket.tokens >= 1.0 {
            bucket.tokens -= 1.0;
            Ok(())
        } else {
            Err(Duration::from_secs_f64((1.0 - bucket.tokens) / per_second))
        }
    }

    /// Askers tracked now, besides the shared bucket.
    pub fn len(&self) -> usize {
        self.by_asker.len()
    }

    /// Whether no asker is tracked.
    pub fn is_empty(&self) -> bool {
        self.by_asker.is_empty()
    }

    /// Whether `asker` has a bucket of its own or may get one, after forgetting askers whose
    /// bucket has refilled (they are indistinguishable from new ones).
    fn has_room(&mut self, asker: &str, now: Instant) -> bool {
        if self.by_asker.contains_key(asker) || self.by_asker.len() < self.limits.askers {
            return true;
        }
        let GateLimits {
            per_second, burst, ..
        } = self.limits;
        self.by_asker.retain(|_, b| {
            b.tokens + now.saturating_duration_since(b.at).as_secs_f64() * per_second < burst
        });
        self.by_asker.len() < self.limits.askers
    }
}

/// The admission gate of one queryable.
#[derive(Debug)]
pub struct QueryGate {
    key: String,
    limits: GateLimits,
    permits: Arc<Semaphore>,
    buckets: Mutex<Buckets>,
}

impl QueryGate {
    /// A gate for the queryable on `key`.
    pub fn new(key: impl Into<String>, limits: GateLimits) -> QueryGate {
        QueryGate {
            key: key.into(),
            limits,
            permits: Arc::new(Semaphore::new(limits.in_flight.max(1))),
            buckets: Mutex::new(Buckets::new(limits)),
        }
    }

    /// A place for one handler of `asker`'s query, held until the permit drops.
    pub fn admit(&self, asker: &str, now: Instant) -> Result<OwnedSemaphorePermit, Refusal> {
        let taken = self
            .buckets
            .lock()
            .expect("no thread panics while holding the buckets")
            .take(asker, now);
        if let Err(retry_after) = taken {
            return Err(Refusal::RateLimited {
                key: self.key.clone(),
                asker: asker.to_string(),
                per_second: self.limits.per_second,
                retry_after,
            });
        }
        Arc::clone(&self.permits)
            .try_acquire_owned()
            .map_err(|_| Refusal::Busy {
                key: self.key.clone(),
                in_flight: self.limits.in_flight,
            })
    }
}

/// The asker `query` names, or "" when it names none.
pub fn asker_of(query: &Query) -> String {
    query
        .parameters()
        .get(ASKER_PARAM)
        .unwrap_or(ANONYMOUS)
        .to_string()
}

/// `selector` with this session named as its asker.
pub fn ask_as(selector: &str, session: &Session) -> String {
    let sep = if selector.contains('?') { ';' } else { '?' };
    format!("{selector}{sep}{ASKER_PARAM}={}", session.zid())
}

/// Receive `queryable`'s queries until it closes; run `handle` for each admitted one in a task
/// of its own, and refuse the others with their [`Refusal`] at once.
pub async fn serve<F, Fut>(
    queryable: Queryable<FifoChannelHandler<Query>>,
    gate: QueryGate,
    handle: F,
) where
    F: Fn(Query) -> Fut,
    Fut: Future<Output = ()> + Send + 'static,
{
    while let Ok(query) = queryable.recv_async().await {
        match gate.admit(&asker_of(&query), Instant::now()) {
            Ok(permit) => {
                let job = handle(query);
                tokio::spawn(async move {
                    job.await;
                    drop(permit);
                });
            }
            Err(refusal) => {
                tracing::debug!("{refusal}");
                if let Err(e) = query.reply_err(refusal.to_string()).await {
                    tracing::debug!("refusing a query on {}: {e}", gate.key);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(per_second: f64, burst: f64, askers: usize) -> GateLimits {
        GateLimits {
            in_flight: 2,
            per_second,
            burst,
            askers,
        }
    }

    #[test]
    fn an_asker_gets_its_burst_then_its_rate() {
        let mut b = Buckets::new(limits(10.0, 3.0, 16));
        let t0 = Instant::now();
        for _ in 0..3 {
            assert_eq!(b.take("cell-1", t0), Ok(()));
        }
        let wait = b.take("cell-1", t0).unwrap_err();
        assert!((wait.as_secs_f64() - 0.1).abs() < 1e-6, "{wait:?}");
        assert_eq!(b.take("cell-1", t0 + Duration::from_millis(100)), Ok(()));
        assert!(b.take("cell-1", t0 + Duration::from_millis(100)).is_err());
    }

    #[test]
    fn one_greedy_asker_does_not_starve_another() {
        let mut b = Buckets::new(limits(1.0, 2.0, 16));
        let t0 = Instant::now();
        while b.take("greedy", t0).is_ok() {}
        assert_eq!(b.take("polite", t0), Ok(()));
    }

    #[test]
    fn askers_past_the_bound_share_the_anonymous_bucket_and_idle_ones_are_forgotten() {
        let mut b = Buckets::new(limits(1.0, 1.0, 2));
        let t0 = Instant::now();
        assert_eq!(b.take("a", t0), Ok(()));
        assert_eq!(b.take("b", t0), Ok(()));
        // a and b are both empty: c has no room, and is held to the shared bucket.
        assert_eq!(b.take("c", t0), Ok(()));
        assert!(b.take("d", t0).is_err(), "d shares c's bucket");
        assert_eq!(b.len(), 2);
        // After a refill a and b are as good as new and make room.
        let later = t0 + Duration::from_secs(5);
        assert_eq!(b.take("e", later), Ok(()));
        assert!(b.len() <= 2);
    }

    #[test]
    fn past_the_in_flight_bound_a_query_is_busy_until_a_handler_ends() {
        let gate = QueryGate::new("kitfleet/f/kb/push", limits(1000.0, 1000.0, 16));
        let now = Instant::now();
        let first = gate.admit("x", now).unwrap();
        let _second = gate.admit("y", now).unwrap();
        let busy = gate.admit("z", now).unwrap_err();
        assert_eq!(
            busy.to_string(),
            "busy: 2 queries in flight on kitfleet/f/kb/push; try again"
        );
        drop(first);
        assert!(gate.admit("z", now).is_ok());
    }

    #[test]
    fn a_rate_limited_refusal_names_the_asker_and_when_to_retry() {
        let gate = QueryGate::new("k", limits(2.0, 1.0, 16));
        let now = Instant::now();
        let _p = gate.admit("cell-7", now).unwrap();
        let refusal = gate.admit("cell-7", now).unwrap_err();
        assert_eq!(
            refusal.to_string(),
            "rate limited: asker \"cell-7\" sent more than 2 queries/s on k; try again in 500 ms"
        );
    }
}
