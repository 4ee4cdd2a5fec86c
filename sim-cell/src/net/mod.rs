//! The cell's network faces, over its transport-neutral core: nothing outside `net` knows of
//! TCP or Zenoh.
//!
//! - [`crcl`]: the CRCL server over TCP, driving the [`SimCell`](crate::SimCell).
//! - [`vision`]: vision as a Zenoh queryable on `kitfleet/<fleet>/cells/<cell>/vision`.
//! - [`supply`]: shipping and restocking as the Zenoh queryable `cells/<cell>/supply`.
//! - [`queryable`]: the protobuf queryable both are built on.

pub mod crcl;
pub mod queryable;
pub mod supply;
pub mod vision;
