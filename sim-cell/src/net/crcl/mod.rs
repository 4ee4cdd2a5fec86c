//! The cell's CRCL face: [`serve`], the TCP server that runs each command on the sim and
//! reports its progress, behaving like a robot controller.
//!
//! - One client commands the arm at a time ([`commander`]); the others get status only.
//! - At most [`ServeConfig::max_clients`] connections; past them a new one is closed at once.
//!   A connection not commanding the arm that sends nothing for
//!   [`ServeConfig::idle_timeout`] is closed ([`limits`]).
//! - Accept errors (out of file descriptors, an aborted handshake) are waited out
//!   ([`accept`]); the server never stops serving.
//! - A command value out of range (NaN, infinities, a negative speed, ...) is refused with
//!   `CRCL_Error` ([`values`]); a command task that panics reports `CRCL_Error` ([`handler`]).
//!
//! The server is built from the crcl crate's server pieces (`FrameReader`, the XML codec and
//! `Units`) rather than `crcl::serve`, for what the handler trait cannot express: after an
//! injected arm failure has been reported once, the arm answers nothing at all; the gantry's
//! linear joints 1-3 are reported in length units (crcl's `Units` treats every joint as
//! revolute); and the commander, cap and idle timeout above.
// NEEDS(crcl): `CrclHandler::status` returning `Option<CrclStatus>` (None = stay silent) and a
// per-joint unit kind would let the sim use `crcl::serve` directly.

/// What `kitfleet sim serve`'s start-up line says before the CRCL `HOST:PORT` it serves (then
/// a comma), so that whoever started it on port 0 can read the port back.
pub const SERVING_LINE: &str = "serving CRCL on ";

pub mod accept;
pub mod actions;
pub mod commander;
mod connection;
mod controller;
pub mod handler;
pub mod limits;
pub mod values;

use std::convert::Infallible;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::net::TcpListener;

pub use actions::action_of;
pub use handler::{SimHandler, status_of};
pub use limits::{DEFAULT_IDLE_TIMEOUT, DEFAULT_MAX_CLIENTS, ServeConfig};
pub use values::ValueError;

use crate::cell::SimCell;
use commander::ClientId;
use controller::Controller;

/// Why a connection ended.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The socket failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The socket error.
        source: std::io::Error,
    },
    /// The client sent nothing for the idle timeout.
    #[error("closed after {0:?} without a message")]
    Idle(Duration),
}

/// Serve CRCL clients with the default [`ServeConfig`], for ever.
pub async fn serve(listener: TcpListener, cell: SimCell) -> Infallible {
    serve_with(listener, cell, ServeConfig::default()).await
}

/// Accept CRCL clients for ever, one task per connection, all driving the same cell; drop or
/// abort the future to stop serving.
pub async fn serve_with(listener: TcpListener, cell: SimCell, config: ServeConfig) -> Infallible {
    let controller = Arc::new(Mutex::new(Controller::new(cell)));
    let mut cap = limits::ConnectionCap::new(config.max_clients);
    let mut backoff = accept::Backoff::default();
    let mut n: u64 = 0;
    loop {
        let (stream, peer) = accept::next_client(&listener, &mut backoff).await;
        // Dropping the stream closes it: the client sees the connection end at once.
        let Some(slot) = cap.admit(peer) else {
            continue;
        };
        let _ = stream.set_nodelay(true);
        n += 1;
        let client = ClientId(n);
        tracing::debug!(%peer, client = n, "CRCL client connected");
        let controller = Arc::clone(&controller);
        tokio::spawn(async move {
            let ended =
                connection::serve_client(stream, controller, client, config.idle_timeout).await;
            match ended {
                Err(ServeError::Idle(after)) => {
                    tracing::info!(%peer, client = n, ?after, "closed an idle CRCL connection");
                }
                Err(e) => tracing::debug!(%peer, client = n, error = %e, "CRCL connection ended"),
                Ok(()) => tracing::debug!(%peer, client = n, "CRCL client disconnected"),
            }
            drop(slot);
        });
    }
}
