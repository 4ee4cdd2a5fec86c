//! How many clients the server takes and how long it waits on them: [`ServeConfig`], and the
//! [`ConnectionCap`] that closes a connection past it.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Connections served at once by default: a cell has one agent, plus room for a few monitors.
pub const DEFAULT_MAX_CLIENTS: usize = 16;

/// How long a connection that is not commanding the arm may stay silent by default.
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(300);

/// At most one warning about refused connections per this interval, so a flood of connections
/// does not become a flood of log lines.
const REFUSAL_WARNING_EVERY: Duration = Duration::from_secs(1);

/// How the CRCL server bounds its clients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeConfig {
    /// Connections served at once; a connection past them is closed as soon as it is accepted.
    pub max_clients: usize,
    /// A connection not commanding the arm that completes no message for this long is closed;
    /// `None` never closes one. The commander is exempt: it holds the arm between commands.
    pub idle_timeout: Option<Duration>,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            max_clients: DEFAULT_MAX_CLIENTS,
            idle_timeout: Some(DEFAULT_IDLE_TIMEOUT),
        }
    }
}

/// Slots for connections; a connection holds its slot until it ends.
#[derive(Debug)]
pub struct ConnectionCap {
    slots: Arc<Semaphore>,
    max: usize,
    /// Refused since the last warning, and when that was.
    refused: u64,
    warned: Option<Instant>,
}

impl ConnectionCap {
    /// Room for `max` connections at once.
    pub fn new(max: usize) -> ConnectionCap {
        ConnectionCap {
            slots: Arc::new(Semaphore::new(max)),
            max,
            refused: 0,
            warned: None,
        }
    }

    /// A slot for a connection from `peer`, or `None` (with a rate-limited warning) when all
    /// are taken.
    pub fn admit(&mut self, peer: SocketAddr) -> Option<OwnedSemaphorePermit> {
        if let Ok(slot) = Arc::clone(&self.slots).try_acquire_owned() {
            return Some(slot);
        }
        self.refused += 1;
        let due = self
            .warned
            .is_none_or(|at| at.elapsed() >= REFUSAL_WARNING_EVERY);
        if due {
            tracing::warn!(
                %peer,
                max_clients = self.max,
                refused = self.refused,
                "CRCL connection cap reached: closing new connections"
            );
            self.refused = 0;
            self.warned = Some(Instant::now());
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_refuses_past_its_slots_and_frees_a_slot_on_drop() {
        let peer: SocketAddr = ([127, 0, 0, 1], 9).into();
        let mut cap = ConnectionCap::new(2);
        let a = cap.admit(peer).expect("first");
        let _b = cap.admit(peer).expect("second");
        assert!(cap.admit(peer).is_none());
        assert!(cap.admit(peer).is_none());
        drop(a);
        assert!(cap.admit(peer).is_some());
    }
}
