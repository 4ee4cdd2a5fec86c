//! What can go wrong starting or running the console.

use std::net::SocketAddr;

/// A console that could not start or stopped serving.
#[derive(Debug, thiserror::Error)]
pub enum ConsoleError {
    /// A subscription or query could not be declared.
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The HTTP address is taken or not ours.
    #[error("cannot listen on http://{addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// Why not.
        source: std::io::Error,
    },
    /// No random anti-forgery token could be drawn.
    #[error("drawing the console's random token: {0}")]
    Token(std::io::Error),
    /// The HTTP server stopped with an error.
    #[error("serving HTTP: {0}")]
    Serve(std::io::Error),
}
