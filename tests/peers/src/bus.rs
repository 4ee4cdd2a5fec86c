//! Zenoh sessions on loopback, with multicast scouting off, as every fleet test opens them.

use zenoh::Session;

/// A peer listening on a loopback port the kernel picks, and its endpoint, read back from the
/// session (as zenoh's own tests do): no port is probed and released first, so no parallel
/// test can take it in between.
pub async fn listener() -> (Session, String) {
    let config = wire::config::loopback(Some(0), &[]).expect("a loopback config");
    let session = wire::session::open(config)
        .await
        .expect("a listening session");
    let endpoint = endpoint_of(&session).await;
    (session, endpoint)
}

/// The loopback TCP endpoint `session` listens on.
pub async fn endpoint_of(session: &Session) -> String {
    wire::session::listening(session)
        .await
        .into_iter()
        .find(|l| l.starts_with("tcp/127.0.0.1:"))
        .expect("the session listens on a loopback TCP port")
}

/// The port of a `tcp/127.0.0.1:PORT` endpoint.
pub fn port_of(endpoint: &str) -> u16 {
    endpoint
        .rsplit(':')
        .next()
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("{endpoint:?} is not a tcp/HOST:PORT endpoint"))
}

/// A peer connected to `endpoint`.
pub async fn connector(endpoint: &str) -> Session {
    let config = wire::config::loopback(None, &[endpoint.to_string()]).expect("a loopback config");
    wire::session::open(config)
        .await
        .expect("a connecting session")
}
