//! Opening sessions and waiting for the other side, with timeouts and errors that name keys.

use std::time::Duration;

use zenoh::Session;
use zenoh::pubsub::Publisher;

use crate::error::WireError;

/// Open a Zenoh session.
pub async fn open(config: zenoh::Config) -> Result<Session, WireError> {
    zenoh::open(config)
        .await
        .map_err(|e| WireError::zenoh("opening session", e))
}

/// The endpoints `session` listens on, with the ports it got: a listener on port 0 is told
/// its port by the system, and whoever started it reads it back here.
pub async fn listening(session: &Session) -> Vec<String> {
    session
        .info()
        .locators()
        .await
        .iter()
        .map(ToString::to_string)
        .collect()
}

/// What a listening service's start-up line says before the endpoints [`listening`] names
/// (`, `-separated), so that whoever started it on port 0 can read them back.
pub const LISTENING_LINE: &str = "Zenoh listening on ";

/// The `tcp/127.0.0.1:PORT` endpoint among a [`LISTENING_LINE`]'s `endpoints` (`tls/...` on a
/// secured fleet: connecting flags keep naming it `tcp/...`, which `--keys` turns into TLS).
pub fn loopback_endpoint_in(endpoints: &str) -> Option<String> {
    endpoints
        .split(", ")
        .find_map(|l| l.split_once("/127.0.0.1:"))
        .map(|(_, port)| format!("tcp/127.0.0.1:{}", port.trim()))
}

/// The port `session` listens on at 127.0.0.1 (`tcp/`, or `tls/` when secured), if any.
pub async fn loopback_port(session: &Session) -> Option<u16> {
    listening(session)
        .await
        .iter()
        .find_map(|l| l.split_once("/127.0.0.1:")?.1.parse().ok())
}

/// Wait until `publisher` has at least one matching subscriber, so the first put is not lost.
pub async fn wait_for_subscribers(
    publisher: &Publisher<'_>,
    timeout: Duration,
) -> Result<(), WireError> {
    let key = publisher.key_expr().to_string();
    // The listener goes first so that a subscriber arriving between the two calls is seen.
    let listener = publisher
        .matching_listener()
        .await
        .map_err(|e| WireError::zenoh(format!("matching listener on {key}"), e))?;
    let now = publisher
        .matching_status()
        .await
        .map_err(|e| WireError::zenoh(format!("matching status of {key}"), e))?;
    if now.matching() {
        return Ok(());
    }
    let wait = async {
        while let Ok(status) = listener.recv_async().await {
            if status.matching() {
                return true;
            }
        }
        false
    };
    match tokio::time::timeout(timeout, wait).await {
        Ok(true) => Ok(()),
        _ => Err(WireError::Timeout {
            what: format!("a subscriber on {key}"),
            waited: timeout,
        }),
    }
}

/// Wait until a liveliness token matching `key` is alive (e.g. kb-store's `alive/kb`).
pub async fn wait_for_alive(
    session: &Session,
    key: &str,
    timeout: Duration,
) -> Result<(), WireError> {
    let subscriber = session
        .liveliness()
        .declare_subscriber(key)
        .history(true)
        .await
        .map_err(|e| WireError::zenoh(format!("liveliness subscriber on {key}"), e))?;
    let wait = async {
        while let Ok(sample) = subscriber.recv_async().await {
            if sample.kind() == zenoh::sample::SampleKind::Put {
                return true;
            }
        }
        false
    };
    match tokio::time::timeout(timeout, wait).await {
        Ok(true) => Ok(()),
        _ => Err(WireError::Timeout {
            what: format!("liveliness token {key}"),
            waited: timeout,
        }),
    }
}
