//! The orchestrator's protocol with its cells, without I/O: [`Dispatcher::handle`] takes one
//! [`Event`] (a cell's token, status or kit report, a tick, a write's result) at a time and
//! returns the [`Effect`]s (persist, put, revoke) for the service to carry out in order.
//!
//! The [`Schedule`] decides which kit goes where; the dispatcher adds what the wire needs: one
//! outstanding assignment per cell, put again until the cell acknowledges it, taken back when
//! the schedule no longer gives it to that cell; which reports are stale; the grace a restored
//! fleet gets; and the order of effects (**persist, then send**: every change is written before
//! anything about it goes on the wire).
//!
//! Two results come back as events, because what follows depends on them: a kit row that could
//! not be written before its dispatch ([`Event::Unpersisted`]: it is written and put again on
//! the next tick), and a completion the store recorded ([`Event::Completed`]: the store, not
//! memory, decides which report of a built kit is the first).

use std::collections::{BTreeMap, BTreeSet, HashMap};

use wire::msg;

use crate::assign::{Change, Completion, Refusal, Schedule};
use crate::attempt::Attempt;
use crate::cell::CellReport;
use crate::design::KitDesign;
use crate::messages::{assignment, report_of};
use crate::order::{CellId, Kit, KitId, KitState, OrderId, Priority};
use crate::store::Completed;

/// What happened, as the dispatcher takes it.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A cell's liveliness token appeared.
    CellAlive(CellId),
    /// A cell's liveliness token went.
    CellLost(CellId),
    /// A cell published its status.
    Status(CellId, Box<msg::CellStatus>),
    /// A cell reported a kit's state.
    Kit(CellId, KitReport),
    /// The store recorded a built report (the answer to [`Effect::Complete`]).
    Completed {
        /// The reporting cell.
        cell: CellId,
        /// The kit.
        kit: KitId,
        /// The epoch it reported.
        epoch: u32,
        /// Whether BuildKit verified it.
        verified: bool,
        /// First completion or a duplicate.
        recorded: Completed,
    },
    /// A dispatch's kit row could not be written, so nothing was put (the answer to a failed
    /// [`Effect::Dispatch`]).
    Unpersisted {
        /// The cell it was for.
        cell: CellId,
        /// The kit.
        kit: KitId,
        /// Its epoch.
        epoch: u32,
    },
    /// The redispatch period passed.
    Tick,
}

/// A cell's kit report, read from the wire.
#[derive(Clone, Debug, PartialEq)]
pub struct KitReport {
    /// The kit.
    pub kit: KitId,
    /// The epoch the cell holds it under.
    pub epoch: u32,
    /// What the cell says.
    pub phase: Reported,
    /// The final check, slot by slot, if the report carries one.
    pub slots: Vec<msg::SlotQuality>,
}

/// A kit's phase as a cell reports it.
#[derive(Clone, Debug, PartialEq)]
pub enum Reported {
    /// Building, at this action.
    Building(String),
    /// Built; verified or not.
    Built(bool),
    /// Blocked, with the reason (missing parts named).
    Blocked(String),
    /// Failed, with the reason.
    Failed(String),
    /// A phase a cell does not report (queued, assigned, unknown): ignored.
    Other(i32),
}

/// Why a kit report is not read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Unread {
    /// The key names one cell and the payload another.
    #[error("the report names cell {claimed:?}")]
    OtherCell {
        /// The cell the payload names.
        claimed: String,
    },
    /// The order id is not a number.
    #[error("malformed order id {0:?}")]
    OrderId(String),
    /// The epoch does not fit.
    #[error("epoch {0} out of range")]
    Epoch(u64),
}

impl KitReport {
    /// Read `report`, put on the kits key of cell `name`. The key names the reporter (only
    /// cell X may put on `cells/X/kits`, by the routers' policy): a payload that names another
    /// cell is not believed.
    pub fn read(name: &str, report: &msg::KitState) -> Result<KitReport, Unread> {
        if !report.cell.is_empty() && report.cell != name {
            return Err(Unread::OtherCell {
                claimed: report.cell.clone(),
            });
        }
        let order = report
            .order_id
            .parse::<i64>()
            .map_err(|_| Unread::OrderId(report.order_id.clone()))?;
        let epoch = u32::try_from(report.epoch).map_err(|_| Unread::Epoch(report.epoch))?;
        let phase = match msg::KitPhase::try_from(report.phase) {
            Ok(msg::KitPhase::Building) => Reported::Building(report.current_action.clone()),
            Ok(msg::KitPhase::Built) => Reported::Built(report.verified),
            Ok(msg::KitPhase::Blocked) => Reported::Blocked(blocked_reason(report)),
            Ok(msg::KitPhase::Failed) => Reported::Failed(if report.reason.is_empty() {
                "failed without a reason".to_string()
            } else {
                report.reason.clone()
            }),
            _ => Reported::Other(report.phase),
        };
        Ok(KitReport {
            kit: KitId {
                order: OrderId(order),
                index: report.kit_index,
            },
            epoch,
            phase,
            slots: report.slots.clone(),
        })
    }
}

/// A blocked report's reason, with the missing parts sorted by SKU.
fn blocked_reason(report: &msg::KitState) -> String {
    let reason = if report.reason.is_empty() {
        "not enough parts".to_string()
    } else {
        report.reason.clone()
    };
    if report.missing.is_empty() {
        return reason;
    }
    let mut missing: Vec<_> = report.missing.iter().collect();
    missing.sort();
    let list: Vec<String> = missing
        .iter()
        .map(|(sku, n)| format!("{sku} x{n}"))
        .collect();
    format!("{reason} (missing {})", list.join(", "))
}

/// What the service must do, in the order given.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// Persist the schedule's changes.
    Apply(Vec<Change>),
    /// Write the kit's row (its state changed on a report); a failure is only logged.
    SaveKit(Kit),
    /// Write the kit's row, then put the assignment on the cell's orders key; if the write
    /// fails, put nothing and answer [`Event::Unpersisted`].
    Dispatch {
        /// The cell.
        cell: CellId,
        /// The kit as scheduled.
        kit: Kit,
        /// What to put.
        assignment: msg::KitAssignment,
    },
    /// Put an assignment again (its row is written).
    Put {
        /// The cell.
        cell: CellId,
        /// What to put.
        assignment: msg::KitAssignment,
    },
    /// Record a built report in the store (exactly once per kit) and answer
    /// [`Event::Completed`]; a failure is logged and the report not taken (the cell
    /// re-publishes it when the orchestrator restarts).
    Complete {
        /// The reporting cell.
        cell: CellId,
        /// The kit.
        kit: KitId,
        /// The reported epoch.
        epoch: u32,
        /// Whether BuildKit verified it.
        verified: bool,
    },
    /// Record the kit's attempt number `number`.
    AddAttempt {
        /// The kit.
        kit: KitId,
        /// Its attempt's number, from 1.
        number: u32,
        /// The attempt.
        attempt: Attempt,
    },
}

/// Counters of what the orchestrator did since it started, for summaries (`kitfleet demo`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ServiceStats {
    /// Assignments dispatched to cells (re-puts of the same assignment not counted).
    pub dispatched: u64,
    /// Dispatched assignments taken back from their cell: the cell was lost or faulted, or the
    /// kit was completed elsewhere.
    pub revoked: u64,
    /// Completions recorded (first reports of a built kit).
    pub completed: u64,
    /// Of those, completions from a cell that no longer held the kit, reconciled.
    pub reconciled: u64,
    /// Completion reports of kits already completed, counted nowhere.
    pub duplicates: u64,
    /// BLOCKED reports taken.
    pub blocked: u64,
    /// FAILED reports taken (each an attempt; the kit is built again until its attempts run out).
    pub failed: u64,
}

/// An assignment put on a cell's key and not yet finished there.
#[derive(Clone, Debug)]
struct Outstanding {
    kit: KitId,
    epoch: u32,
    assignment: msg::KitAssignment,
    /// The cell reported it building or finished: no more re-puts.
    acked: bool,
    /// Its kit row was written before the put; a failed write is retried before re-putting.
    persisted: bool,
}

/// A kit a cell holds under an epoch, as a report or a write's result names it.
#[derive(Clone, Copy)]
struct Held<'a> {
    cell: &'a CellId,
    kit: KitId,
    epoch: u32,
}

/// The dispatcher's settings.
#[derive(Clone, Copy, Debug)]
pub struct DispatchConfig {
    /// Seconds of one tool change for a cell that reports 0.
    pub default_tool_change_secs: f64,
    /// After a (re)start, how long a cell holding a restored building kit has to show its
    /// liveliness token before its kits are placed elsewhere.
    pub restore_grace_ms: i64,
    /// The most kits one order may ask for.
    pub max_order_quantity: u32,
}

/// The orchestrator's protocol state: the schedule, and what each cell was told.
pub struct Dispatcher {
    schedule: Schedule,
    designs: BTreeMap<String, KitDesign>,
    config: DispatchConfig,
    /// Per cell, the one kit dispatched to it and not finished.
    outstanding: HashMap<CellId, Outstanding>,
    /// Cells whose liveliness token is up.
    alive: BTreeSet<CellId>,
    /// Each cell's last status as a report; given to the schedule while the cell is alive.
    statuses: HashMap<CellId, CellReport>,
    /// Cells whose current status the schedule has (since they last became alive).
    reported: BTreeSet<CellId>,
    /// When the restore grace ends; `None` once absent cells' restored kits were released.
    grace_until_ms: Option<i64>,
    stats: ServiceStats,
    /// Each kit's last final check, slot by slot, as its cell reported it (ARIAC's quality
    /// check); kept in memory with the schedule, not persisted.
    quality: HashMap<KitId, Vec<msg::SlotQuality>>,
}

impl Dispatcher {
    /// A dispatcher over `schedule` (restored from the store) at `now_ms`. A kit restored
    /// building stays on its cell: it is that cell's outstanding kit, so the cell gets no
    /// second one before it reports. It is put again until the cell reports it (cells
    /// deduplicate by kit and epoch): a cell whose agent restarted meanwhile starts it again
    /// instead of leaving it building forever.
    pub fn new(
        schedule: Schedule,
        designs: BTreeMap<String, KitDesign>,
        config: DispatchConfig,
        now_ms: i64,
    ) -> Dispatcher {
        let mut outstanding = HashMap::new();
        for kit in schedule.kits() {
            if let KitState::Building { cell, .. } = &kit.state {
                outstanding.insert(
                    cell.clone(),
                    Outstanding {
                        kit: kit.id,
                        epoch: kit.epoch,
                        assignment: assignment(kit, cell, kit.epoch, now_ms),
                        acked: false,
                        persisted: true,
                    },
                );
            }
        }
        Dispatcher {
            schedule,
            designs,
            config,
            outstanding,
            alive: BTreeSet::new(),
            statuses: HashMap::new(),
            reported: BTreeSet::new(),
            grace_until_ms: Some(now_ms.saturating_add(config.restore_grace_ms)),
            stats: ServiceStats::default(),
            quality: HashMap::new(),
        }
    }

    /// Take one event at `now_ms`; the effects to carry out, in order.
    pub fn handle(&mut self, event: Event, now_ms: i64) -> Vec<Effect> {
        let mut fx = Vec::new();
        match event {
            Event::CellAlive(cell) => self.cell_alive(cell, now_ms, &mut fx),
            Event::CellLost(cell) => self.cell_lost(&cell, now_ms, &mut fx),
            Event::Status(cell, status) => self.status(cell, &status, now_ms, &mut fx),
            Event::Kit(cell, report) => self.kit_report(cell, report, now_ms, &mut fx),
            Event::Completed {
                cell,
                kit,
                epoch,
                verified,
                recorded,
            } => {
                let held = Held {
                    cell: &cell,
                    kit,
                    epoch,
                };
                self.completed(held, verified, recorded, now_ms, &mut fx)
            }
            Event::Unpersisted { cell, kit, epoch } => {
                let held = Held {
                    cell: &cell,
                    kit,
                    epoch,
                };
                if let Some(out) = self.outstanding_mut(held) {
                    out.persisted = false;
                }
            }
            Event::Tick => self.tick(now_ms, &mut fx),
        }
        fx
    }

    /// The priority an order for `quantity` kits of `design` at wire priority `priority`
    /// would be taken with; the reason it is refused if not.
    pub fn admit(&self, design: &str, quantity: u32, priority: i32) -> Result<Priority, String> {
        let priority = match msg::Priority::try_from(priority) {
            Ok(msg::Priority::Normal) => Priority::Normal,
            Ok(msg::Priority::High) => Priority::High,
            Err(_) => return Err(format!("unknown priority {priority}")),
        };
        let cap = self.config.max_order_quantity;
        if quantity > cap {
            return Err(format!(
                "quantity {quantity} is over the orchestrator's cap of {cap} kits per order \
                 (--max-order-quantity): split the order"
            ));
        }
        if let Err(refusal) = self.schedule.check(design, quantity) {
            let reason = refusal.to_string();
            if let Refusal::UnknownDesign { .. } = refusal {
                let known: Vec<&str> = self.designs.keys().map(String::as_str).collect();
                return Err(if known.is_empty() {
                    format!(
                        "{reason}: the orchestrator knows no design (push a goal workstation \
                         with `kitfleet ontology push`, or start it with --designs)"
                    )
                } else {
                    format!("{reason}: known designs are {}", known.join(", "))
                });
            }
            return Err(reason);
        }
        Ok(priority)
    }

    /// Schedule a stored order's kits; the effects, or why the schedule refuses them.
    pub fn accept(&mut self, kits: Vec<Kit>, now_ms: i64) -> Result<Vec<Effect>, Refusal> {
        let mut changes = self.schedule.submit(kits)?;
        changes.extend(self.schedule.rebalance());
        let mut fx = Vec::new();
        self.commit(changes, now_ms, &mut fx);
        Ok(fx)
    }

    /// An operator's reset of `cell`'s circuit breaker; `None` for an unknown cell.
    pub fn reset(&mut self, cell: &CellId, now_ms: i64) -> Option<Vec<Effect>> {
        let changes = self.schedule.reset_cell(cell)?;
        tracing::info!(%cell, "circuit breaker reset by an operator");
        let mut fx = Vec::new();
        self.commit(changes, now_ms, &mut fx);
        Some(fx)
    }

    /// Learn designs while running: each is added, or replaces the one of its name. Returns
    /// the names that were new or changed.
    pub fn add_designs(&mut self, designs: Vec<KitDesign>) -> Vec<String> {
        let mut learned = Vec::new();
        for design in designs {
            if self.designs.get(&design.name) == Some(&design) {
                continue;
            }
            tracing::info!(design = %design.name, "kit design learned");
            learned.push(design.name.clone());
            self.designs.insert(design.name.clone(), design.clone());
            self.schedule.add_design(design);
        }
        learned
    }

    /// The names of the kit designs it takes orders for.
    pub fn designs(&self) -> Vec<String> {
        self.designs.keys().cloned().collect()
    }

    /// The schedule, to read.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// A kit's last final check, slot by slot, if its cell reported one.
    pub fn quality(&self, kit: KitId) -> &[msg::SlotQuality] {
        self.quality.get(&kit).map_or(&[], Vec::as_slice)
    }

    /// What it did since it started.
    pub fn stats(&self) -> &ServiceStats {
        &self.stats
    }

    /// The kit outstanding at `cell`, with its epoch, if any.
    pub fn outstanding(&self, cell: &CellId) -> Option<(KitId, u32)> {
        self.outstanding.get(cell).map(|o| (o.kit, o.epoch))
    }

    // --- cells -------------------------------------------------------------------------------

    fn cell_alive(&mut self, cell: CellId, now_ms: i64, fx: &mut Vec<Effect>) {
        tracing::info!(%cell, "cell alive");
        self.alive.insert(cell.clone());
        self.reported.remove(&cell);
        if let Some(report) = self.statuses.get(&cell).cloned() {
            self.reported.insert(cell);
            let changes = self.schedule.report_cell(report);
            self.commit(changes, now_ms, fx);
        }
    }

    fn cell_lost(&mut self, cell: &CellId, now_ms: i64, fx: &mut Vec<Effect>) {
        tracing::warn!(%cell, "cell lost");
        self.alive.remove(cell);
        self.reported.remove(cell);
        // A cell that comes back gets kits once it reports again, not on its old status.
        self.statuses.remove(cell);
        let changes = self.schedule.cell_lost(cell);
        // Its dispatched kit is placed elsewhere: `settle` revokes it from the cell, in case it
        // is only partitioned and hears the revocation.
        self.commit(changes, now_ms, fx);
    }

    fn status(
        &mut self,
        cell: CellId,
        status: &msg::CellStatus,
        now_ms: i64,
        fx: &mut Vec<Effect>,
    ) {
        let report = report_of(status, &cell, self.config.default_tool_change_secs);
        let changed = self.statuses.get(&cell) != Some(&report);
        self.statuses.insert(cell.clone(), report.clone());
        if !self.alive.contains(&cell) || (!changed && self.reported.contains(&cell)) {
            return;
        }
        self.reported.insert(cell.clone());
        // A fault is `cell_fault` with the new stock: the cell's kits are revoked and placed
        // elsewhere, and it gets none until a status without the fault.
        if let Some(reason) = &report.fault {
            tracing::warn!(%cell, "cell faulted: {reason}");
        }
        let changes = self.schedule.report_cell(report);
        self.commit(changes, now_ms, fx);
    }

    // --- kit reports -------------------------------------------------------------------------

    fn kit_report(&mut self, cell: CellId, report: KitReport, now_ms: i64, fx: &mut Vec<Effect>) {
        let KitReport {
            kit,
            epoch,
            phase,
            slots,
        } = report;
        if !slots.is_empty() && self.schedule.kit(kit).is_some() {
            self.quality.insert(kit, slots);
        }
        let held = Held {
            cell: &cell,
            kit,
            epoch,
        };
        match phase {
            Reported::Building(action) => self.building(held, &action, fx),
            Reported::Built(verified) => fx.push(Effect::Complete {
                cell: cell.clone(),
                kit,
                epoch,
                verified,
            }),
            Reported::Blocked(reason) => self.blocked(held, &reason, now_ms, fx),
            Reported::Failed(reason) => self.failed(held, &reason, now_ms, fx),
            Reported::Other(phase) => {
                tracing::debug!(%cell, %kit, phase, "ignoring a kit report")
            }
        }
    }

    fn building(&mut self, held: Held<'_>, action: &str, fx: &mut Vec<Effect>) {
        let Held { cell, kit, epoch } = held;
        let before = self.schedule.kit(kit).map(|k| k.state.clone());
        if let Err(stale) = self.schedule.kit_started(kit, cell, epoch, action) {
            tracing::debug!(%cell, "ignoring a building report: {stale}");
            return;
        }
        if let Some(out) = self.outstanding_mut(held) {
            out.acked = true;
        }
        if let Some(now) = self.schedule.kit(kit)
            && before.as_ref() != Some(&now.state)
        {
            fx.push(Effect::SaveKit(now.clone()));
        }
    }

    fn completed(
        &mut self,
        held: Held<'_>,
        verified: bool,
        recorded: Completed,
        now_ms: i64,
        fx: &mut Vec<Effect>,
    ) {
        let Held { cell, kit, epoch } = held;
        match recorded {
            Completed::First { reconciled } => {
                self.stats.completed += 1;
                if reconciled {
                    self.stats.reconciled += 1;
                }
                tracing::info!(%kit, %cell, epoch, reconciled, verified, "kit built")
            }
            Completed::Duplicate {
                cell: first,
                epoch: e,
            } => {
                self.stats.duplicates += 1;
                tracing::debug!(%kit, %cell, "duplicate completion (first by {first} at epoch {e})")
            }
        }
        self.finished_at(held);
        match self.schedule.kit_done(kit, cell, epoch, verified, now_ms) {
            Completion::Reconciled { revoked } => {
                tracing::info!(%kit, %cell, ?revoked, "stale completion reconciled");
                self.record_last_attempt(kit, fx);
            }
            Completion::Recorded => self.record_last_attempt(kit, fx),
            Completion::NeverHeld => {
                tracing::warn!(%kit, %cell, epoch, "ignoring a completion from a cell that never held the kit at that epoch");
            }
            Completion::Duplicate | Completion::Unknown => {}
        }
        self.settle(now_ms, fx);
    }

    fn blocked(&mut self, held: Held<'_>, reason: &str, now_ms: i64, fx: &mut Vec<Effect>) {
        let Held { cell, kit, epoch } = held;
        // A cell given back a kit it once reported blocked (its stock changed since) may
        // answer the new assignment with that old final state: it is not building the kit, so
        // the report is taken for the epoch it holds now, rather than leaving the kit (and the
        // cell's one dispatch slot) waiting for a report that never comes. Any other report of
        // an older epoch is stale.
        let epoch = match self.outstanding.get(cell) {
            Some(out) if out.kit == kit && out.epoch > epoch && !out.acked => {
                tracing::warn!(%cell, %kit, reported = epoch, current = out.epoch,
                    "the cell answered a new assignment with its old blocked report: taken as the current one");
                out.epoch
            }
            _ => epoch,
        };
        match self.schedule.kit_blocked(kit, cell, epoch, reason) {
            Ok(changes) => {
                self.stats.blocked += 1;
                self.finished_at(Held { epoch, ..held });
                self.commit(changes, now_ms, fx);
            }
            Err(stale) => tracing::debug!(%cell, "ignoring a blocked report: {stale}"),
        }
    }

    fn failed(&mut self, held: Held<'_>, reason: &str, now_ms: i64, fx: &mut Vec<Effect>) {
        let Held { cell, kit, epoch } = held;
        match self.schedule.kit_failed(kit, cell, epoch, reason, now_ms) {
            Ok(changes) => {
                self.stats.failed += 1;
                tracing::warn!(%kit, %cell, epoch, "kit failed: {reason}");
                self.record_last_attempt(kit, fx);
                self.finished_at(held);
                self.commit(changes, now_ms, fx);
            }
            Err(stale) => tracing::debug!(%cell, "ignoring a failed report: {stale}"),
        }
    }

    /// The assignment outstanding at `held`'s cell, if it is of `held`'s kit and epoch.
    fn outstanding_mut(&mut self, held: Held<'_>) -> Option<&mut Outstanding> {
        self.outstanding
            .get_mut(held.cell)
            .filter(|o| o.kit == held.kit && o.epoch == held.epoch)
    }

    /// The cell finished the kit it held: its dispatch slot is free.
    fn finished_at(&mut self, held: Held<'_>) {
        if self.outstanding_mut(held).is_some() {
            self.outstanding.remove(held.cell);
        }
    }

    /// Persist the attempt the schedule just recorded for `kit`; a lost write leaves the
    /// attempt in memory only (listed until a restart), never the kit's state behind.
    fn record_last_attempt(&self, kit: KitId, fx: &mut Vec<Effect>) {
        let attempts = self.schedule.attempts(kit);
        let Some(last) = attempts.last() else { return };
        fx.push(Effect::AddAttempt {
            kit,
            number: u32::try_from(attempts.len()).unwrap_or(u32::MAX),
            attempt: last.clone(),
        });
    }

    // --- time --------------------------------------------------------------------------------

    fn tick(&mut self, now_ms: i64, fx: &mut Vec<Effect>) {
        // What to put again: assignments outstanding before this tick and still outstanding
        // after its releases (what the tick itself dispatches or revokes is put once).
        let mut waiting: Vec<(CellId, KitId, u32)> = self
            .outstanding
            .iter()
            .filter(|(_, out)| !out.acked)
            .map(|(cell, out)| (cell.clone(), out.kit, out.epoch))
            .collect();
        waiting.sort();
        let probation = self.schedule.tick(now_ms);
        if !probation.is_empty() {
            self.commit(probation, now_ms, fx);
        }
        if self.grace_until_ms.is_some_and(|until| now_ms >= until) {
            self.grace_until_ms = None;
            let absent: Vec<CellId> = self
                .schedule
                .cells_awaiting_report()
                .into_iter()
                .filter(|c| !self.alive.contains(c))
                .collect();
            for cell in absent {
                tracing::warn!(%cell, "cell holding restored kits did not come back");
                let changes = self.schedule.cell_lost(&cell);
                self.commit(changes, now_ms, fx);
            }
        }
        for (cell, kit, epoch) in waiting {
            let Some(out) = self.outstanding.get_mut(&cell) else {
                continue;
            };
            if out.acked || out.kit != kit || out.epoch != epoch {
                continue;
            }
            if out.persisted {
                fx.push(Effect::Put {
                    cell,
                    assignment: out.assignment.clone(),
                });
            } else if let Some(kit) = self.schedule.kit(out.kit) {
                // Written, then put; a failed write comes back as `Unpersisted` again.
                out.persisted = true;
                fx.push(Effect::Dispatch {
                    cell,
                    kit: kit.clone(),
                    assignment: out.assignment.clone(),
                });
            }
        }
        self.settle(now_ms, fx);
    }

    // --- dispatch ----------------------------------------------------------------------------

    /// Persist `changes`, revoke what they take back, then bring the dispatched kits in line.
    fn commit(&mut self, changes: Vec<Change>, now_ms: i64, fx: &mut Vec<Effect>) {
        let mut revoked = Vec::new();
        for change in &changes {
            match change {
                Change::Assigned { kit, cell, epoch } => {
                    tracing::debug!(%kit, %cell, epoch, "assigned")
                }
                Change::Blocked { kit, reason } => tracing::info!(%kit, "blocked: {reason}"),
                Change::Failed { kit, reason } => tracing::warn!(%kit, "failed: {reason}"),
                Change::Queued { kit } => tracing::debug!(%kit, "queued"),
                Change::Revoked { kit, cell } => {
                    if self.outstanding.get(cell).is_some_and(|o| o.kit == *kit) {
                        revoked.push(cell.clone());
                    }
                }
            }
        }
        if !changes.is_empty() {
            fx.push(Effect::Apply(changes));
        }
        for cell in revoked {
            self.revoke(&cell, fx);
        }
        self.settle(now_ms, fx);
    }

    /// Take back the assignment outstanding at `cell`: put it again with `revoked: true`.
    fn revoke(&mut self, cell: &CellId, fx: &mut Vec<Effect>) {
        let Some(out) = self.outstanding.remove(cell) else {
            return;
        };
        tracing::info!(%cell, kit = %out.kit, epoch = out.epoch, "revoking");
        self.stats.revoked += 1;
        fx.push(Effect::Put {
            cell: cell.clone(),
            assignment: msg::KitAssignment {
                revoked: true,
                ..out.assignment
            },
        });
    }

    /// Revoke every outstanding assignment the schedule no longer gives its cell, then
    /// dispatch the next kit to every alive cell that has none.
    fn settle(&mut self, now_ms: i64, fx: &mut Vec<Effect>) {
        let mut stale: Vec<CellId> = self
            .outstanding
            .iter()
            .filter(|(cell, out)| !self.still_given(cell, out))
            .map(|(cell, _)| cell.clone())
            .collect();
        stale.sort();
        for cell in stale {
            self.revoke(&cell, fx);
        }
        let idle: Vec<CellId> = self
            .alive
            .iter()
            .filter(|c| !self.outstanding.contains_key(*c))
            .cloned()
            .collect();
        for cell in idle {
            let Some(dispatch) = self.schedule.next_kit(&cell) else {
                continue;
            };
            let Some(kit) = self.schedule.kit(dispatch.kit).cloned() else {
                continue;
            };
            let out = Outstanding {
                kit: kit.id,
                epoch: dispatch.epoch,
                assignment: assignment(&kit, &cell, dispatch.epoch, now_ms),
                acked: false,
                persisted: true,
            };
            tracing::info!(kit = %kit.id, %cell, epoch = dispatch.epoch, "dispatching");
            self.stats.dispatched += 1;
            fx.push(Effect::Dispatch {
                cell: cell.clone(),
                kit,
                assignment: out.assignment.clone(),
            });
            self.outstanding.insert(cell, out);
        }
    }

    /// Whether the schedule still gives `out`'s kit, at its epoch, to `cell`.
    fn still_given(&self, cell: &CellId, out: &Outstanding) -> bool {
        self.schedule.kit(out.kit).is_some_and(|k| {
            k.epoch == out.epoch
                && matches!(&k.state,
                    KitState::Assigned { cell: c } | KitState::Building { cell: c, .. }
                        if c == cell)
        })
    }
}
