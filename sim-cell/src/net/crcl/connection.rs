//! One client's connection: read whole CRCL documents, hand them to the [`Controller`], write
//! back the status. A connection not commanding the arm that stays silent past the idle
//! timeout is closed; the commander is never timed out, since it holds the arm between
//! commands (an agent waiting for its next kit).

use crcl::{FrameError, FrameReader};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWriteExt};
use tokio::net::TcpStream;

use super::ServeError;
use super::commander::ClientId;
use super::controller::{ClientView, Controller};

/// Lock, recovering the state if another task panicked while holding it: every update of the
/// controller is a few assignments, consistent at any panic point.
pub fn lock(m: &Mutex<Controller>) -> MutexGuard<'_, Controller> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Frees the arm when its connection ends, however it ends.
struct Seat {
    controller: Arc<Mutex<Controller>>,
    client: ClientId,
}

impl Drop for Seat {
    fn drop(&mut self) {
        lock(&self.controller).release(self.client);
    }
}

/// Serve `client` until it disconnects, falls silent past `idle`, or the socket fails.
pub async fn serve_client(
    stream: TcpStream,
    controller: Arc<Mutex<Controller>>,
    client: ClientId,
    idle: Option<Duration>,
) -> Result<(), ServeError> {
    let seat = Seat { controller, client };
    let (read, mut write) = stream.into_split();
    let mut reader = FrameReader::new(read);
    let mut view = ClientView::default();
    loop {
        let timeout = idle.filter(|_| !lock(&seat.controller).commands(client));
        let Some(text) = next_message(&mut reader, timeout).await? else {
            return Ok(());
        };
        let instance = match crcl::decode_command_instance(&text) {
            Ok(instance) => instance,
            Err(e) => {
                tracing::warn!(error = %e, "skipping a CRCL message that does not decode");
                continue;
            }
        };
        let reply = lock(&seat.controller).dispatch(client, &mut view, instance);
        let Some(reply) = reply else {
            continue;
        };
        write
            .write_all(reply.as_bytes())
            .await
            .map_err(|source| ServeError::Io {
                context: "writing a CRCL status".into(),
                source,
            })?;
    }
}

/// The next whole document, `None` at end of stream; bad frames are logged and skipped.
async fn next_message<R: AsyncRead + Unpin>(
    reader: &mut FrameReader<R>,
    timeout: Option<Duration>,
) -> Result<Option<String>, ServeError> {
    loop {
        let frame = match timeout {
            Some(limit) => tokio::time::timeout(limit, reader.next_frame())
                .await
                .map_err(|_| ServeError::Idle(limit))?,
            None => reader.next_frame().await,
        };
        match frame {
            Ok(text) => return Ok(text),
            Err(FrameError::Io(source)) => {
                return Err(ServeError::Io {
                    context: "reading from a CRCL client".into(),
                    source,
                });
            }
            Err(e) => tracing::warn!(error = %e, "skipping a bad CRCL message"),
        }
    }
}
