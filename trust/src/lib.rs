//! The fleet's trust: who each process is, and what it may say.
//!
//! - [`identity`]: the identities of a fleet (routers, kb-store, the orchestrator, cells and
//!   their sims, operators, monitors) and the certificate common name each is known by.
//! - [`keys_dir`]: `kitfleet keys init|add|revoke`: a fleet CA, a key and certificate per
//!   identity, ed25519 signing keys for those that sign, and the roster, in one directory.
//! - [`roster`]: the list of identities and their signing keys, signed by the fleet's root
//!   key; what every process pins at start.
//! - [`signing`]: ed25519 keys and the exact bytes each kind of document is signed over.
//! - [`seal`]: signing what is sent and checking what is received, against the roster.
//! - [`policy`]: the Zenoh `access_control` policy the routers enforce, generated from the
//!   roster over the fleet's key vocabulary.

pub mod certs;
pub mod error;
pub mod identity;
pub mod keys_dir;
pub mod policy;
pub mod roster;
pub mod seal;
pub mod signing;

pub use error::TrustError;
pub use identity::Identity;
pub use keys_dir::{KeysDir, TlsFiles};
pub use roster::Roster;
pub use seal::{Seal, Verifier};
pub use signing::{PublicKey, SigningKey};
