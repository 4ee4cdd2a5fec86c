//! The server half: accepts CRCL clients over TCP and drives a [`CrclHandler`].
//!
//! Each connection reads whole documents (see [`crate::framing`]). A `CRCLCommandInstance`
//! holding GetStatus is answered with the handler's status; any other command is converted to
//! SI by the controller's [`Units`] and handed to the handler. A message that does not frame or
//! decode is logged and skipped: the connection is only closed by the peer or a socket error.

use std::sync::{Arc, Mutex, MutexGuard};

use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};

use crate::error::{CrclError, FrameError};
use crate::framing::FrameReader;
use crate::types::{CommandInstance, CrclCommand, CrclStatus};
use crate::units::Units;
use crate::xml::{decode_command_instance, encode_status};

/// What a controller (the simulator, or a bridge to a real robot) implements to be served.
///
/// The server calls these from its connection tasks with the handler locked, so both must
/// return promptly: `command` starts the command and returns; progress shows in `status`.
/// Commands arrive already converted to SI units (metre, radian) by the server's
/// [`Units`]; the status is converted back to the client's units.
///
/// Semantics the handler must keep: a new command preempts the running one (the running one
/// is abandoned, and the status reports the new CommandID); a failed command is reported as
/// `CRCL_Error` with a `StateDescription`, never by dropping the connection. GetStatus is
/// answered by the server itself and never reaches `command`. Unit commands (SetLengthUnits,
/// ...) do reach it, already applied by the server, and should simply be reported Done.
pub trait CrclHandler: Send + 'static {
    /// Start executing this command; the status must report its CommandID from now on.
    fn command(&mut self, instance: CommandInstance);
    /// The current status, in SI units; the server overwrites `StatusID` with its own counter.
    fn status(&mut self) -> CrclStatus;
}

/// Controller state the server keeps beside the handler.
#[derive(Debug, Default)]
struct Session {
    units: Units,
    status_id: i64,
}

/// Lock, recovering the data if another task panicked while holding it.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Accept clients forever, one task per connection, all driving the same handler.
///
/// The handler is shared so the caller can inspect it (e.g. a simulator's world) meanwhile.
/// Returns only when accepting fails; drop or abort the future to stop serving.
pub async fn serve<H: CrclHandler>(
    listener: TcpListener,
    handler: Arc<Mutex<H>>,
) -> Result<(), CrclError> {
    let session = Arc::new(Mutex::new(Session::default()));
    loop {
        let (stream, peer) = listener.accept().await.map_err(|source| CrclError::Io {
            context: "accepting a CRCL client".into(),
            source,
        })?;
        tracing::debug!(%peer, "CRCL client connected");
        let handler = Arc::clone(&handler);
        let session = Arc::clone(&session);
        tokio::spawn(async move {
            if let Err(e) = connection(stream, handler, session).await {
                tracing::debug!(%peer, error = %e, "CRCL connection ended");
            }
        });
    }
}

/// Serve one client until it disconnects.
async fn connection<H: CrclHandler>(
    stream: TcpStream,
    handler: Arc<Mutex<H>>,
    session: Arc<Mutex<Session>>,
) -> Result<(), CrclError> {
    let (read, mut write) = stream.into_split();
    let mut reader = FrameReader::new(read);
    loop {
        let text = match reader.next_frame().await {
            Ok(Some(text)) => text,
            Ok(None) => return Ok(()),
            Err(FrameError::Io(source)) => {
                return Err(CrclError::Io {
                    context: "reading from a CRCL client".into(),
                    source,
                });
            }
            Err(e) => {
                tracing::warn!(error = %e, "skipping a bad CRCL message");
                continue;
            }
        };
        let Some(reply) = dispatch(&text, &handler, &session) else {
            continue;
        };
        write
            .write_all(reply.as_bytes())
            .await
            .map_err(|source| CrclError::Io {
                context: "writing a CRCL status".into(),
                source,
            })?;
    }
}

/// Handle one document; returns the status text to send back, if any.
fn dispatch<H: CrclHandler>(
    text: &str,
    handler: &Mutex<H>,
    session: &Mutex<Session>,
) -> Option<String> {
    let mut instance = match decode_command_instance(text) {
        Ok(instance) => instance,
        Err(e) => {
            tracing::warn!(error = %e, "skipping a CRCL message that does not decode");
            return None;
        }
    };
    let mut handler = lock(handler);
    if instance.command.body == CrclCommand::GetStatus {
        let mut status = handler.status();
        drop(handler);
        let mut session = lock(session);
        session.status_id += 1;
        status.command_status.status_id = session.status_id;
        session.units.status_from_si(&mut status);
        return Some(encode_status(&status));
    }
    lock(session)
        .units
        .command_to_si(&mut instance.command.body);
    handler.command(instance);
    None
}
