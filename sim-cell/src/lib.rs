//! A simulated kitting workcell: a CRCL server over TCP, a kinematic arm with end effectors and
//! a tool changer, parts and trays from a NIST workstation file, vision, and fault injection.
//!
//! - [`SimCell`] is the cell: build it from a workstation file ([`SimCell::load`]), drive it
//!   with [`Action`]s or over CRCL ([`net::crcl`]), query its [`Vision`], and take a
//!   [`WorldSnapshot`].
//! - [`world`], [`shape`], [`volume`]: the objects, their parry3d bodies and the work volume.
//! - [`arm`], [`effector`]: motion, the tool changer, gripping and releasing.
//! - [`vision`], [`faults`], [`clock`], [`snapshot`]: what the cell senses, what goes wrong,
//!   how fast time runs, and the picture tests check.
//! - [`supply`]: shipping finished kits and restocking from a finite supply.
//! - [`net`]: the network halves over that core: the CRCL server over TCP and the vision and
//!   supply queryables on Zenoh. The core imports nothing from it.

pub mod arm;
pub mod cell;
pub mod clock;
pub mod effector;
pub mod faults;
pub mod net;
pub mod shape;
pub mod snapshot;
pub mod supply;
pub mod vision;
pub mod volume;
pub mod world;

pub use cell::{Action, ArmStatus, CommandError, Rate, SimCell, SimConfig, SimError, Vision};
pub use clock::TimeScale;
pub use faults::FaultPlan;
pub use snapshot::WorldSnapshot;
