//! The client side of the orchestrator's queryables: submitting an order
//! (`orchestrator/orders`), listing orders with their kits (`orchestrator/kits`), listing the
//! cells' circuit breakers (`orchestrator/cells`) and resetting one
//! (`orchestrator/cells/<cell>/reset`).

use std::time::Duration;

use wire::{FleetKeys, WireError, msg};
use zenoh::Session;

/// Why a submission or a listing did not come back with an answer.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// Nobody answered on the key within the timeout: no orchestrator is reachable.
    #[error(
        "no orchestrator answered on {key} within {waited:?}: is `kitfleet orchestrator serve` running and reachable?"
    )]
    NoOrchestrator {
        /// The queried key.
        key: String,
        /// How long the query waited.
        waited: Duration,
    },
    /// The orchestrator answered with a refusal, and why.
    #[error("refused: {reason}")]
    Refused {
        /// The orchestrator's reason.
        reason: String,
    },
    /// An answer that is not the expected message, or a Zenoh failure.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// An error reply from Zenoh itself (not the orchestrator's refusal message).
    #[error("error reply on {key}: {reason}")]
    ErrorReply {
        /// The queried key.
        key: String,
        /// The reply's payload as text.
        reason: String,
    },
}

/// Pause before a submit is sent again.
const RETRY_PAUSE: Duration = Duration::from_millis(200);

/// The first successful reply's payload bytes on `key`, once `alive/orchestrator` is seen (it is
/// declared after the queryables, so a session that sees it reaches them: a query sent right
/// after opening a session, or right after the orchestrator started, is not lost).
async fn ask(
    session: &Session,
    keys: &FleetKeys,
    key: &str,
    payload: Vec<u8>,
    timeout: Duration,
) -> Result<Vec<u8>, ClientError> {
    let started = std::time::Instant::now();
    match wire::session::wait_for_alive(session, &keys.alive_orchestrator(), timeout).await {
        Ok(()) => {}
        Err(WireError::Timeout { .. }) => {
            return Err(ClientError::NoOrchestrator {
                key: key.to_string(),
                waited: timeout,
            });
        }
        Err(e) => return Err(e.into()),
    }
    let timeout = timeout
        .saturating_sub(started.elapsed())
        .max(Duration::from_millis(500));
    let replies = session
        .get(wire::admission::ask_as(key, session))
        .payload(payload)
        .timeout(timeout)
        .await
        .map_err(|e| WireError::zenoh(format!("get {key}"), e))?;
    let mut error = None;
    while let Ok(reply) = replies.recv_async().await {
        match reply.result() {
            Ok(sample) => return Ok(sample.payload().to_bytes().into_owned()),
            Err(err) => {
                let reason = err
                    .payload()
                    .try_to_string()
                    .map_or_else(|_| "an undecodable error".to_string(), |s| s.into_owned());
                error.get_or_insert(ClientError::ErrorReply {
                    key: key.to_string(),
                    reason,
                });
            }
        }
    }
    Err(error.unwrap_or(ClientError::NoOrchestrator {
        key: key.to_string(),
        waited: timeout,
    }))
}

/// Submit `order` (its `order_id` is ignored: the orchestrator assigns one) and return the new
/// order's id, or [`ClientError::Refused`] with the orchestrator's reason (an unknown design, a
/// design no cell can build, quantity 0).
pub async fn submit(
    session: &Session,
    keys: &FleetKeys,
    order: msg::KitOrder,
    timeout: Duration,
) -> Result<String, ClientError> {
    submit_with_id(session, keys, order, &new_request_id(session), timeout).await
}

/// A request id no other submit uses: this session's id, the time and a counter.
pub fn new_request_id(session: &Session) -> String {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{}-{nanos:x}-{n}", session.zid())
}

/// [`submit`] under `request_id`, waiting up to `timeout` for an orchestrator and retrying
/// while none answers: however often it is sent, the orchestrator makes one order of it, and
/// a caller may send it again (even from another process) after any failure.
pub async fn submit_with_id(
    session: &Session,
    keys: &FleetKeys,
    order: msg::KitOrder,
    request_id: &str,
    timeout: Duration,
) -> Result<String, ClientError> {
    let request = msg::OrderSubmit {
        order: Some(order),
        submitter: session.zid().to_string(),
        request_id: request_id.to_string(),
    };
    submit_message(session, keys, &request, timeout).await
}

/// Send a whole `OrderSubmit` as [`submit_with_id`] does, retrying while no orchestrator
/// answers, and return the new order's id or the orchestrator's reason.
pub async fn submit_message(
    session: &Session,
    keys: &FleetKeys,
    request: &msg::OrderSubmit,
    timeout: Duration,
) -> Result<String, ClientError> {
    let key = keys.orchestrator_orders();
    let deadline = tokio::time::Instant::now() + timeout;
    let bytes = loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        match ask(session, keys, &key, msg::encode(request), left).await {
            // The reply may be what was lost: asking again cannot add a second order.
            Err(ClientError::NoOrchestrator { .. }) if left > RETRY_PAUSE => {
                tokio::time::sleep(RETRY_PAUSE).await;
            }
            other => break other?,
        }
    };
    let reply: msg::OrderSubmitReply = msg::decode(&bytes)?;
    match reply.outcome {
        Some(msg::order_submit_reply::Outcome::OrderId(id)) => Ok(id),
        Some(msg::order_submit_reply::Outcome::Error(reason)) => {
            Err(ClientError::Refused { reason })
        }
        None => Err(ClientError::Refused {
            reason: "the orchestrator sent an empty reply".to_string(),
        }),
    }
}

/// Every order (`order_id` `None`) or one, with the state of each kit; an unknown id is
/// [`ClientError::Refused`].
pub async fn list(
    session: &Session,
    keys: &FleetKeys,
    order_id: Option<&str>,
    timeout: Duration,
) -> Result<msg::OrderListing, ClientError> {
    let key = keys.orchestrator_kits();
    let query = msg::OrderQuery {
        order_id: order_id.unwrap_or_default().to_string(),
    };
    let bytes = ask(session, keys, &key, msg::encode(&query), timeout).await?;
    let listing: msg::OrderListing = msg::decode(&bytes)?;
    refused_if(&listing.error)?;
    Ok(listing)
}

/// Every cell the orchestrator knows, with its circuit breaker.
pub async fn cells(
    session: &Session,
    keys: &FleetKeys,
    timeout: Duration,
) -> Result<msg::CellHealthListing, ClientError> {
    let key = keys.orchestrator_cells();
    let bytes = ask(session, keys, &key, Vec::new(), timeout).await?;
    let listing: msg::CellHealthListing = msg::decode(&bytes)?;
    refused_if(&listing.error)?;
    Ok(listing)
}

/// A listing's `error` field: empty, or the orchestrator's refusal.
fn refused_if(error: &str) -> Result<(), ClientError> {
    if error.is_empty() {
        Ok(())
    } else {
        Err(ClientError::Refused {
            reason: error.to_string(),
        })
    }
}

/// Close `cell`'s circuit breaker at once (an operator's reset); an unknown cell is
/// [`ClientError::Refused`].
pub async fn reset_cell(
    session: &Session,
    keys: &FleetKeys,
    cell: &str,
    timeout: Duration,
) -> Result<(), ClientError> {
    let key = keys
        .orchestrator_cell_reset(cell)
        .map_err(WireError::from)?;
    let bytes = ask(session, keys, &key, Vec::new(), timeout).await?;
    let reply: msg::CellResetReply = msg::decode(&bytes)?;
    if reply.reset {
        Ok(())
    } else {
        Err(ClientError::Refused {
            reason: reply.error,
        })
    }
}
