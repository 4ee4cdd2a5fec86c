//! Zenoh sessions on loopback, with multicast scouting off, as every fleet test opens them.

use zenoh::Session;

/// A peer listening on a fresh loopback port, and its endpoint.
pub async fn listener() -> (Session, String) {
    let port = crate::free_port();
    let config = wire::config::loopback(Some(port), &[]).expect("a loopback config");
    let session = wire::session::open(config)
        .await
        .expect("a listening session");
    (session, wire::config::loopback_endpoint(port))
}

/// A peer connected to `endpoint`.
pub async fn connector(endpoint: &str) -> Session {
    let config = wire::config::loopback(None, &[endpoint.to_string()]).expect("a loopback config");
    wire::session::open(config)
        .await
        .expect("a connecting session")
}
