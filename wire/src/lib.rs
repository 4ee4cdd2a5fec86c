//! Zenoh key expressions and protobuf messages shared by every kitfleet service.
//!
//! - [`admission`]: a bound on queries in flight and a token bucket per asker, per queryable.
//! - [`keys`]: the `kitfleet/<fleet>/...` key scheme, builders and parsers.
//! - [`msg`]: the `kitfleet.v1` protobuf messages (`proto/kitfleet.proto`) and codecs.
//! - [`limits`]: Zenoh's largest message and each message kind's size limits, checked before
//!   decoding.
//! - [`config`]: Zenoh config from file and flags; the loopback config for tests and demo.
//! - [`session`]: opening a session and waiting for subscribers or liveliness tokens.

pub mod admission;
pub mod config;
pub mod error;
pub mod keys;
pub mod limits;
pub mod msg;
pub mod scan;
pub mod session;
pub mod tls;

pub use config::{HostRole, Mode, ZenohArgs};
pub use error::WireError;
pub use keys::{FleetKey, FleetKeys, KeyError};
pub use tls::TlsFiles;
