//! Orders and the kits they expand into.
//!
//! An order asks for `quantity` kits of one design. Each kit is scheduled, built and completed on
//! its own, so its state lives on the kit, never on the order.

use std::fmt;

/// The id the store gives an order when it is first submitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct OrderId(pub i64);

impl fmt::Display for OrderId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// One kit of an order: the order id and the kit's index in it, from 0.
///
/// Ordering by id is submission order, which breaks ties between kits of the same priority.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct KitId {
    /// The order this kit belongs to.
    pub order: OrderId,
    /// Position of the kit in its order, from 0.
    pub index: u32,
}

impl fmt::Display for KitId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.order, self.index)
    }
}

/// A cell's name, as it appears in its Zenoh keys.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CellId(pub String);

impl fmt::Display for CellId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<&str> for CellId {
    fn from(name: &str) -> Self {
        CellId(name.to_string())
    }
}

/// How urgent an order is; high-priority kits go ahead of normal ones not yet started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Priority {
    /// Built in submission order.
    #[default]
    Normal,
    /// Built before every normal kit that has not started.
    High,
}

impl Priority {
    /// The name stored in SQL and shown by the CLI.
    pub fn as_str(self) -> &'static str {
        match self {
            Priority::Normal => "normal",
            Priority::High => "high",
        }
    }

    /// The priority named `name`, if it is one.
    pub fn parse(name: &str) -> Option<Priority> {
        match name {
            "normal" => Some(Priority::Normal),
            "high" => Some(Priority::High),
            _ => None,
        }
    }
}

/// What a client submits; `request_id` makes a retried submission return the first order.
#[derive(Clone, Debug, PartialEq)]
pub struct OrderRequest {
    /// Client-chosen id, unique per intended order; a resubmission with it is not a new order.
    pub request_id: String,
    /// The kit design's name in the ontology.
    pub design: String,
    /// How many kits; at least 1.
    pub quantity: u32,
    /// Normal or high.
    pub priority: Priority,
    /// When the client wants the kits, in Unix milliseconds; informative only for now.
    pub due_ms: Option<i64>,
}

/// An accepted order, as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct Order {
    /// The store's id.
    pub id: OrderId,
    /// The client's request id.
    pub request_id: String,
    /// The kit design's name.
    pub design: String,
    /// How many kits.
    pub quantity: u32,
    /// Normal or high.
    pub priority: Priority,
    /// Requested completion time, Unix milliseconds.
    pub due_ms: Option<i64>,
    /// When the store accepted it, Unix milliseconds.
    pub submitted_ms: i64,
}

/// Where a kit is in its life.
#[derive(Clone, Debug, PartialEq)]
pub enum KitState {
    /// Waiting for a cell.
    Queued,
    /// In a cell's queue, not started.
    Assigned {
        /// The cell.
        cell: CellId,
    },
    /// The cell has started it.
    Building {
        /// The cell.
        cell: CellId,
        /// The plan action it is running.
        action: String,
    },
    /// Finished; `verified` when BuildKit verified every effect.
    Done {
        /// The cell that built it.
        cell: CellId,
        /// Whether every action's effects were verified.
        verified: bool,
    },
    /// No cell can build it now, with the reason; retried only when the fleet changes.
    Blocked {
        /// Why.
        reason: String,
    },
    /// Given up, with the reason.
    Failed {
        /// Why.
        reason: String,
    },
}

impl KitState {
    /// The state's name as stored in SQL.
    pub fn name(&self) -> &'static str {
        match self {
            KitState::Queued => "queued",
            KitState::Assigned { .. } => "assigned",
            KitState::Building { .. } => "building",
            KitState::Done { .. } => "done",
            KitState::Blocked { .. } => "blocked",
            KitState::Failed { .. } => "failed",
        }
    }

    /// The cell holding the kit, if one does (assigned, building or done).
    pub fn cell(&self) -> Option<&CellId> {
        match self {
            KitState::Assigned { cell }
            | KitState::Building { cell, .. }
            | KitState::Done { cell, .. } => Some(cell),
            _ => None,
        }
    }

    /// Whether the kit will never change state again.
    pub fn is_final(&self) -> bool {
        matches!(self, KitState::Done { .. } | KitState::Failed { .. })
    }
}

impl fmt::Display for KitState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KitState::Queued => f.write_str("queued"),
            KitState::Assigned { cell } => write!(f, "assigned to {cell}"),
            KitState::Building { cell, action } => write!(f, "building on {cell}: {action}"),
            KitState::Done { cell, verified } => {
                let v = if *verified { "verified" } else { "unverified" };
                write!(f, "done on {cell} ({v})")
            }
            KitState::Blocked { reason } => write!(f, "blocked: {reason}"),
            KitState::Failed { reason } => write!(f, "failed: {reason}"),
        }
    }
}

/// One kit: its design, priority, state and assignment epoch.
///
/// The epoch grows each time the kit is (re)assigned; a cell's report carries the epoch it was
/// given, so a report from a cell that lost the kit is recognised as stale.
#[derive(Clone, Debug, PartialEq)]
pub struct Kit {
    /// Which kit.
    pub id: KitId,
    /// The kit design's name.
    pub design: String,
    /// The order's priority.
    pub priority: Priority,
    /// Where it is.
    pub state: KitState,
    /// Assignment epoch, 0 before the first assignment.
    pub epoch: u32,
}

impl Kit {
    /// The `quantity` queued kits of an accepted order.
    pub fn of_order(order: &Order) -> Vec<Kit> {
        (0..order.quantity)
            .map(|index| Kit {
                id: KitId {
                    order: order.id,
                    index,
                },
                design: order.design.clone(),
                priority: order.priority,
                state: KitState::Queued,
                epoch: 0,
            })
            .collect()
    }
}
