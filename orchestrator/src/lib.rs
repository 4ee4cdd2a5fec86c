//! Kit orders, assignment across cells, reassignment on cell loss, durable order state.
//!
//! - [`order`]: orders and the kits they expand into, with each kit's state and epoch.
//! - [`design`], [`cell`]: what a kit design needs and what a cell reports it has.
//! - [`cost`]: eligibility and the quickest-finish cost function.
//! - [`assign`]: the pure, synchronous assignment core ([`Schedule`]).
//! - [`policy`]: which eligible cell takes a kit: quickest finish, or round-robin.
//! - [`attempt`], [`breaker`]: a kit's attempts and a cell's circuit breaker, for the core.
//! - [`store`]: durable orders and kit states in SQL (SQLite or PostgreSQL).
//! - [`dispatch`]: the protocol with the cells as a pure state machine ([`Dispatcher`]): event
//!   in, effects (persist, put, revoke) out.
//! - [`messages`]: the schedule's values as the wire shows them, and back.
//! - [`service`]: the orchestrator on Zenoh: the orders and kits queryables, cell status and
//!   liveliness, dispatch to cells and their kit reports, every change persisted first.
//! - [`client`]: submitting and listing orders from another process.

pub mod assign;
pub mod attempt;
pub mod breaker;
pub mod cell;
pub mod client;
pub mod cost;
pub mod design;
pub mod dispatch;
pub mod messages;
pub mod order;
pub mod policy;
pub mod service;
pub mod store;

pub use assign::{Change, Completion, Dispatch, Refusal, Schedule, Stale};
pub use attempt::{Attempt, FailurePolicy, Outcome};
pub use breaker::{BreakerConfig, Health};
pub use cell::{CellReport, EndEffector};
pub use design::{DesignError, KitDesign, PlanStep};
pub use dispatch::{Dispatcher, Effect, Event};
pub use order::{CellId, Kit, KitId, KitState, Order, OrderId, OrderRequest, Priority};
pub use policy::{AssignPolicy, PolicyName};
