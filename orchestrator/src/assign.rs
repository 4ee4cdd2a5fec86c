//! The assignment core: which cell builds which kit, in what order. Pure and synchronous.
//!
//! [`Schedule`] holds the kit designs, the cells' last reports, every kit and one queue per cell.
//! It does no I/O: each call returns the [`Change`]s the caller must persist and send, so the same
//! core runs the service, the tests and the benchmark.
//!
//! - A kit is placed on the eligible cell with the quickest estimated finish (see [`crate::cost`]).
//! - A cell's queue runs dispatched kits first, then high-priority, then normal ones, each in
//!   submission order; a high-priority kit is inserted ahead of every normal kit not yet
//!   dispatched. Kits are only dispatched one by one ([`Schedule::next_kit`]) when the cell asks,
//!   so reordering and moving undispatched kits needs no message to the cell.
//! - Each placement bumps the kit's epoch; a cell's report carrying an older epoch is stale.
//! - A lost or faulted cell's unfinished kits are placed again; a kit the cell reported blocked
//!   goes to another cell, or stays blocked and is retried only when a cell's report changes,
//!   never in a loop.
//! - A kit a cell reported failed is placed again the same way, preferably on a cell that has
//!   not failed it, until [`FailurePolicy::max_attempts`] attempts failed; then it is failed
//!   with every attempt in its reason. Each cell's [`Breaker`] counts its failed kits: a
//!   quarantined cell is given none until its cool-down is over ([`Schedule::tick`]), then one
//!   probe at a time.

use crate::attempt::{self, Attempt, FailurePolicy, Outcome};
use crate::breaker::{Breaker, Health};
use crate::cell::CellReport;
use crate::cost::{self, Ineligible};
use crate::design::KitDesign;
use crate::order::{CellId, Kit, KitId, KitState, Priority};
use crate::policy::{AssignPolicy, Candidate, PolicyName};
use std::collections::{BTreeSet, HashMap};

/// A state change the caller persists (and, for assignments, tells the cell when dispatching).
#[derive(Clone, Debug, PartialEq)]
pub enum Change {
    /// The kit is in `cell`'s queue under a new epoch.
    Assigned {
        /// The kit.
        kit: KitId,
        /// The cell.
        cell: CellId,
        /// Its new epoch.
        epoch: u32,
    },
    /// The kit waits for a cell: none is alive.
    Queued {
        /// The kit.
        kit: KitId,
    },
    /// No live cell can build the kit now.
    Blocked {
        /// The kit.
        kit: KitId,
        /// Why, cell by cell.
        reason: String,
    },
    /// `cell` had been dispatched the kit and must drop it: it is done elsewhere or moved away.
    Revoked {
        /// The kit.
        kit: KitId,
        /// The cell that must stop.
        cell: CellId,
    },
    /// The kit's attempts are used up: it is failed for good.
    Failed {
        /// The kit.
        kit: KitId,
        /// Every attempt, numbered.
        reason: String,
    },
}

/// Why an order is refused at submission.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The design is not in the ontology.
    #[error("unknown kit design {design:?}")]
    UnknownDesign {
        /// The name given.
        design: String,
    },
    /// An order for nothing.
    #[error("quantity must be at least 1")]
    ZeroQuantity,
    /// No live cell has what the design needs.
    #[error("no cell can build kit design {design:?}: {}", explain(.reasons))]
    NoCapableCell {
        /// The design.
        design: String,
        /// Each known cell and why it cannot.
        reasons: Vec<(CellId, Ineligible)>,
    },
}

/// A cell's report about a kit that does not match what the schedule holds.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Stale {
    /// The schedule has no such kit.
    #[error("unknown kit {0}")]
    UnknownKit(KitId),
    /// The kit is not on that cell (any more).
    #[error("kit {kit} is not assigned to {cell}")]
    NotAssigned {
        /// The kit.
        kit: KitId,
        /// The reporting cell.
        cell: CellId,
    },
    /// The report is for an earlier assignment.
    #[error("kit {kit}: report for epoch {reported}, current epoch is {current}")]
    OldEpoch {
        /// The kit.
        kit: KitId,
        /// The epoch in the report.
        reported: u32,
        /// The kit's epoch.
        current: u32,
    },
}

/// How a completion report was taken.
#[derive(Clone, Debug, PartialEq)]
pub enum Completion {
    /// The assigned cell finished the kit: recorded.
    Recorded,
    /// A cell that had lost the kit finished it after all: recorded, and the cell now holding it
    /// (if it had been dispatched) must drop it.
    Reconciled {
        /// The cell to revoke the kit from.
        revoked: Option<CellId>,
    },
    /// The kit was already done: nothing changes.
    Duplicate,
    /// The reporting cell never held the kit at that epoch: ignored.
    NeverHeld,
    /// The schedule has no such kit.
    Unknown,
}

/// The next kit a cell should build.
#[derive(Clone, Debug, PartialEq)]
pub struct Dispatch {
    /// The kit.
    pub kit: KitId,
    /// Its design.
    pub design: String,
    /// The epoch the cell must quote in its reports.
    pub epoch: u32,
}

/// Sort key of kits awaiting placement and of a batch: high first, then submission order.
type Rank = (u8, KitId);

fn rank(kit: &Kit) -> Rank {
    let class = match kit.priority {
        Priority::High => 0,
        Priority::Normal => 1,
    };
    (class, kit.id)
}

struct DesignSlot {
    design: KitDesign,
    /// (SKU index, count per kit).
    needs: Vec<(usize, u32)>,
}

struct CellSlot {
    id: CellId,
    /// `None` for a cell known only from kits restored after a restart.
    report: Option<CellReport>,
    alive: bool,
    /// Bumped whenever the report's stock or capabilities change.
    revision: u64,
    /// Stock by SKU index.
    stock: Vec<u32>,
    /// Reserved for queued kits not yet started, by SKU index.
    reserved: Vec<u32>,
    /// Estimated seconds per design, `None` where the cell is not capable.
    secs: Vec<Option<f64>>,
    /// Execution order: `[dispatched..][high..][normal..]`.
    queue: Vec<KitId>,
    dispatched: usize,
    high: usize,
    dispatched_secs: f64,
    high_secs: f64,
    normal_secs: f64,
    breaker: Breaker,
}

impl CellSlot {
    fn new(id: CellId, skus: usize, designs: usize) -> CellSlot {
        CellSlot {
            id,
            report: None,
            alive: false,
            revision: 0,
            stock: vec![0; skus],
            reserved: vec![0; skus],
            secs: vec![None; designs],
            queue: Vec::new(),
            dispatched: 0,
            high: 0,
            dispatched_secs: 0.0,
            high_secs: 0.0,
            normal_secs: 0.0,
            breaker: Breaker::default(),
        }
    }

    /// Whether a kit may be placed on the cell now: alive, and not quarantined; on probation,
    /// only while it holds no kit (its one probe).
    fn takes_kits(&self) -> bool {
        self.alive
            && match self.breaker.health() {
                Health::Healthy { .. } => true,
                Health::Probation => self.queue.is_empty(),
                Health::Quarantined { .. } => false,
            }
    }

    /// Estimated work the cell runs before a new kit of `priority` (the cost's `ahead`).
    fn ahead(&self, priority: Priority) -> f64 {
        match priority {
            Priority::High => self.dispatched_secs + self.high_secs,
            Priority::Normal => self.dispatched_secs + self.high_secs + self.normal_secs,
        }
    }

    fn has_free(&self, needs: &[(usize, u32)]) -> bool {
        needs
            .iter()
            .all(|&(s, n)| self.stock[s].saturating_sub(self.reserved[s]) >= n)
    }

    fn overcommitted(&self, needs: &[(usize, u32)]) -> bool {
        needs.iter().any(|&(s, _)| self.reserved[s] > self.stock[s])
    }
}

struct KitSlot {
    kit: Kit,
    design: usize,
    /// Estimated seconds on the cell holding it.
    secs: f64,
    /// Whether its parts are reserved on the cell holding it.
    reserved: bool,
    /// Cells that reported it blocked, with their revision at the time.
    blocked_at: Vec<(usize, u64)>,
    /// Each cell's try at it that ended, oldest first.
    attempts: Vec<Attempt>,
    /// Every (cell, epoch) it was assigned under since this schedule started (and the one it
    /// held when restored): only those cells' late completions are reconciled.
    held_by: Vec<(CellId, u32)>,
}

impl KitSlot {
    /// Whether cell `ci` reported this kit blocked and has not changed since (same revision):
    /// such a cell is not offered the kit again, so a blocked kit does not loop.
    fn blocked_on(&self, ci: usize, revision: u64) -> bool {
        self.blocked_at
            .iter()
            .any(|&(b, rev)| b == ci && rev == revision)
    }

    /// Whether `cell` has failed this kit before: it goes elsewhere when it can.
    fn failed_on(&self, cell: &CellId) -> bool {
        self.attempts
            .iter()
            .any(|a| a.outcome == Outcome::Failed && &a.cell == cell)
    }

    fn failures(&self) -> usize {
        self.attempts
            .iter()
            .filter(|a| a.outcome == Outcome::Failed)
            .count()
    }
}

/// The assignment policy a schedule places kits with; quickest finish unless set.
#[derive(Debug)]
struct Placement(Box<dyn AssignPolicy>);

impl Default for Placement {
    fn default() -> Self {
        Placement(PolicyName::default().build())
    }
}

/// The assignment state: designs, cells, kits and per-cell queues.
#[derive(Default)]
pub struct Schedule {
    designs: Vec<DesignSlot>,
    design_index: HashMap<String, usize>,
    skus: HashMap<String, usize>,
    cells: Vec<CellSlot>,
    cell_index: HashMap<CellId, usize>,
    kits: HashMap<KitId, KitSlot>,
    /// Kits queued or blocked, awaiting placement.
    pending: BTreeSet<Rank>,
    policy: FailurePolicy,
    /// Which eligible cell takes a kit.
    placement: Placement,
    /// A probe was built since the last [`Schedule::tick`]: waiting kits may go to its cell.
    probe_built: bool,
}

impl Schedule {
    /// A schedule that knows `designs` and no cell yet.
    pub fn new(designs: impl IntoIterator<Item = KitDesign>) -> Schedule {
        let mut schedule = Schedule::default();
        for design in designs {
            schedule.add_design(design);
        }
        schedule
    }

    /// Set which eligible cell takes each kit placed from now on.
    pub fn set_assign_policy(&mut self, policy: Box<dyn AssignPolicy>) {
        self.placement = Placement(policy);
    }

    /// The assignment policy's name.
    pub fn assign_policy(&self) -> &'static str {
        self.placement.0.name()
    }

    /// Set how failed kits are retried and when a cell is quarantined (default: 3 attempts, a
    /// breaker at 2 consecutive failures).
    pub fn set_policy(&mut self, policy: FailurePolicy) {
        self.policy = FailurePolicy {
            max_attempts: policy.max_attempts.max(1),
            ..policy
        };
    }

    /// Learn a kit design, or replace one of the same name (queued kits keep their estimates).
    pub fn add_design(&mut self, design: KitDesign) {
        let needs = design
            .needs()
            .into_iter()
            .map(|(sku, n)| (self.sku(sku), n))
            .collect();
        let slot = DesignSlot { design, needs };
        match self.design_index.get(&slot.design.name) {
            Some(&d) => self.designs[d] = slot,
            None => {
                self.design_index
                    .insert(slot.design.name.clone(), self.designs.len());
                self.designs.push(slot);
            }
        }
        for ci in 0..self.cells.len() {
            self.refresh_cell(ci);
        }
    }

    fn sku(&mut self, name: &str) -> usize {
        if let Some(&s) = self.skus.get(name) {
            return s;
        }
        let s = self.skus.len();
        self.skus.insert(name.to_string(), s);
        for cell in &mut self.cells {
            cell.stock.push(0);
            cell.reserved.push(0);
        }
        s
    }

    /// Recompute a cell's stock vector and per-design estimates from its report.
    fn refresh_cell(&mut self, ci: usize) {
        let cell = &mut self.cells[ci];
        cell.secs.resize(self.designs.len(), None);
        let Some(report) = &cell.report else { return };
        for (name, &s) in &self.skus {
            cell.stock[s] = report.stock.get(name).copied().unwrap_or(0);
        }
        for (d, slot) in self.designs.iter().enumerate() {
            cell.secs[d] = cost::capable(&slot.design, report)
                .ok()
                .map(|()| cost::estimate_secs(&slot.design, report));
        }
    }

    /// Whether an order for `quantity` kits of `design` can be accepted, with the reason if not.
    ///
    /// Stock is checked for one kit, without reservations: kits already queued release theirs.
    pub fn check(&self, design: &str, quantity: u32) -> Result<(), Refusal> {
        if quantity == 0 {
            return Err(Refusal::ZeroQuantity);
        }
        let Some(&d) = self.design_index.get(design) else {
            return Err(Refusal::UnknownDesign {
                design: design.to_string(),
            });
        };
        let slot = &self.designs[d];
        let mut reasons = Vec::new();
        for cell in &self.cells {
            let verdict = match (&cell.report, cell.alive) {
                (Some(report), true) => cost::capable(&slot.design, report)
                    .and_then(|()| cost::stocked(&slot.design, report, |_| 0)),
                _ => Err(Ineligible::Lost),
            };
            match verdict {
                Ok(()) => return Ok(()),
                Err(why) => reasons.push((cell.id.clone(), why)),
            }
        }
        Err(Refusal::NoCapableCell {
            design: design.to_string(),
            reasons,
        })
    }

    /// Take the kits of accepted orders and place them; kits already known are ignored.
    ///
    /// A batch is placed longest kit first within each priority class (LPT), which keeps the
    /// cells' finish times level; the queues still run in priority and submission order.
    pub fn submit(&mut self, kits: Vec<Kit>) -> Result<Vec<Change>, Refusal> {
        if let Some(kit) = kits
            .iter()
            .find(|k| !self.design_index.contains_key(&k.design))
        {
            return Err(Refusal::UnknownDesign {
                design: kit.design.clone(),
            });
        }
        let mut batch = Vec::with_capacity(kits.len());
        for kit in kits {
            if self.kits.contains_key(&kit.id) {
                continue;
            }
            let design = self.design_index[&kit.design];
            let nominal = self.designs[design].design.nominal_secs();
            batch.push((rank(&kit), nominal));
            self.insert(kit, design);
        }
        batch.sort_by(|(ra, na), (rb, nb)| ra.0.cmp(&rb.0).then(nb.total_cmp(na)).then(ra.cmp(rb)));
        let mut changes = Vec::new();
        for (r, _) in batch {
            self.place(r.1, &mut changes);
        }
        Ok(changes)
    }

    fn insert(&mut self, kit: Kit, design: usize) {
        let slot = KitSlot {
            design,
            secs: 0.0,
            reserved: false,
            blocked_at: Vec::new(),
            attempts: Vec::new(),
            held_by: kit
                .state
                .cell()
                .map(|c| (c.clone(), kit.epoch))
                .into_iter()
                .collect(),
            kit,
        };
        if matches!(slot.kit.state, KitState::Queued | KitState::Blocked { .. }) {
            self.pending.insert(rank(&slot.kit));
        }
        self.kits.insert(slot.kit.id, slot);
    }

    /// Rebuild the schedule from the store after a restart.
    ///
    /// Queued, blocked and assigned-but-not-started kits wait to be placed again (under a new
    /// epoch) as cells report; building kits stay on their cell, which must report or be declared
    /// lost ([`Schedule::cells_awaiting_report`]); finished kits are kept to recognise duplicates.
    pub fn restore(&mut self, kits: Vec<Kit>) {
        for mut kit in kits {
            let Some(&design) = self.design_index.get(&kit.design) else {
                tracing::warn!(kit = %kit.id, design = %kit.design, "restored kit of unknown design");
                continue;
            };
            let was_assigned = match &kit.state {
                KitState::Assigned { cell } => Some((cell.clone(), kit.epoch)),
                _ => None,
            };
            if was_assigned.is_some() {
                kit.state = KitState::Queued;
            }
            let building_on = match &kit.state {
                KitState::Building { cell, .. } => Some(cell.clone()),
                _ => None,
            };
            let id = kit.id;
            self.insert(kit, design);
            if let (Some(held), Some(slot)) = (was_assigned, self.kits.get_mut(&id)) {
                slot.held_by.push(held);
            }
            if let Some(cell) = building_on {
                let ci = self.cell_slot(&cell);
                let c = &mut self.cells[ci];
                c.queue.insert(c.dispatched, id);
                c.dispatched += 1;
            }
        }
    }

    /// Give restored kits their recorded attempts, in order; kits not held are skipped.
    pub fn restore_attempts(&mut self, attempts: Vec<(KitId, Attempt)>) {
        for (kit, attempt) in attempts {
            if let Some(slot) = self.kits.get_mut(&kit) {
                slot.attempts.push(attempt);
            }
        }
    }

    fn cell_slot(&mut self, id: &CellId) -> usize {
        if let Some(&ci) = self.cell_index.get(id) {
            return ci;
        }
        let ci = self.cells.len();
        self.cells.push(CellSlot::new(
            id.clone(),
            self.skus.len(),
            self.designs.len(),
        ));
        self.cell_index.insert(id.clone(), ci);
        ci
    }

    /// Cells that hold restored kits but have not reported since the restart.
    pub fn cells_awaiting_report(&self) -> Vec<CellId> {
        self.cells
            .iter()
            .filter(|c| c.report.is_none() && !c.queue.is_empty())
            .map(|c| c.id.clone())
            .collect()
    }

    /// Take a cell's report: a new cell joins, a changed one updates, a faulted one is emptied.
    ///
    /// An unchanged report of a live cell changes nothing, so periodic status is cheap.
    pub fn report_cell(&mut self, report: CellReport) -> Vec<Change> {
        let ci = self.cell_slot(&report.cell);
        let cell = &mut self.cells[ci];
        let was_alive = cell.alive;
        let unchanged = cell.report.as_ref() == Some(&report);
        if unchanged && was_alive {
            return Vec::new();
        }
        if !unchanged {
            cell.revision += 1;
        }
        cell.alive = true;
        let faulted = report.fault.is_some();
        cell.report = Some(report);
        self.refresh_cell(ci);
        let mut changes = Vec::new();
        let shed = if faulted {
            self.evict(ci, true, &mut changes)
        } else {
            self.shed(ci)
        };
        self.replace(shed, &mut changes);
        self.place_pending(&mut changes);
        changes
    }

    /// A cell's liveliness is gone: its unfinished kits are placed again under new epochs.
    pub fn cell_lost(&mut self, cell: &CellId) -> Vec<Change> {
        let Some(&ci) = self.cell_index.get(cell) else {
            return Vec::new();
        };
        self.cells[ci].alive = false;
        let mut changes = Vec::new();
        let kits = self.evict(ci, false, &mut changes);
        self.replace(kits, &mut changes);
        changes
    }

    /// A cell reports a fault: like a loss, but the cell stays known and is told to drop its kits.
    pub fn cell_fault(&mut self, cell: &CellId, reason: &str) -> Vec<Change> {
        let Some(&ci) = self.cell_index.get(cell) else {
            return Vec::new();
        };
        let Some(mut report) = self.cells[ci].report.clone() else {
            return self.cell_lost(cell);
        };
        report.fault = Some(reason.to_string());
        self.report_cell(report)
    }

    /// Take every kit off a cell; with `revoke`, dispatched ones are revoked from it.
    fn evict(&mut self, ci: usize, revoke: bool, changes: &mut Vec<Change>) -> Vec<KitId> {
        let queue = self.cells[ci].queue.clone();
        for (i, &id) in queue.iter().enumerate() {
            if revoke && i < self.cells[ci].dispatched {
                changes.push(Change::Revoked {
                    kit: id,
                    cell: self.cells[ci].id.clone(),
                });
            }
            self.dequeue(id);
        }
        queue
    }

    /// Take off a cell the undispatched kits it can no longer build or stock, last first.
    fn shed(&mut self, ci: usize) -> Vec<KitId> {
        let mut shed = Vec::new();
        let start = self.cells[ci].dispatched;
        for i in (start..self.cells[ci].queue.len()).rev() {
            let id = self.cells[ci].queue[i];
            let d = self.kits[&id].design;
            let cell = &self.cells[ci];
            if cell.secs[d].is_none() || cell.overcommitted(&self.designs[d].needs) {
                self.dequeue(id);
                shed.push(id);
            }
        }
        shed
    }

    /// Place kits taken off a cell again, in rank order.
    fn replace(&mut self, mut kits: Vec<KitId>, changes: &mut Vec<Change>) {
        kits.sort_by_key(|id| rank(&self.kits[id].kit));
        for id in kits {
            if let Some(slot) = self.kits.get_mut(&id) {
                slot.kit.state = KitState::Queued;
                self.pending.insert(rank(&slot.kit));
            }
            self.place(id, changes);
        }
    }

    /// Try every queued or blocked kit again, in rank order.
    fn place_pending(&mut self, changes: &mut Vec<Change>) {
        let waiting: Vec<KitId> = self.pending.iter().map(|r| r.1).collect();
        for id in waiting {
            self.place(id, changes);
        }
    }

    /// Place one pending kit on the eligible cell the assignment policy chooses, or mark it
    /// blocked.
    fn place(&mut self, id: KitId, changes: &mut Vec<Change>) {
        let Some(slot) = self.kits.get(&id) else {
            return;
        };
        let needs = &self.designs[slot.design].needs;
        let mut candidates = Vec::new();
        for (ci, cell) in self.cells.iter().enumerate() {
            let Some(secs) = cell.secs[slot.design] else {
                continue;
            };
            if !cell.takes_kits() || !cell.has_free(needs) || slot.blocked_on(ci, cell.revision) {
                continue;
            }
            candidates.push(Candidate {
                cell: ci,
                failed_here: slot.failed_on(&cell.id),
                finish_secs: cell.ahead(slot.kit.priority) + secs,
            });
        }
        let chosen = (!candidates.is_empty())
            .then(|| candidates[self.placement.0.choose(&candidates)].cell)
            .and_then(|ci| Some((ci, self.cells[ci].secs[slot.design]?)));
        match chosen {
            Some((ci, secs)) => self.enqueue(id, ci, secs, changes),
            None if !self.cells.iter().any(|c| c.alive) => {
                let was_queued = matches!(slot.kit.state, KitState::Queued);
                self.set_state(id, KitState::Queued);
                if !was_queued {
                    changes.push(Change::Queued { kit: id });
                }
            }
            None => {
                let was_blocked = matches!(slot.kit.state, KitState::Blocked { .. });
                let reason = self.why_unplaceable(id);
                self.set_state(
                    id,
                    KitState::Blocked {
                        reason: reason.clone(),
                    },
                );
                if !was_blocked {
                    changes.push(Change::Blocked { kit: id, reason });
                }
            }
        }
    }

    fn set_state(&mut self, id: KitId, state: KitState) {
        if let Some(slot) = self.kits.get_mut(&id) {
            slot.kit.state = state;
        }
    }

    /// Every cell's reason for not taking a kit, for a blocked kit's reason.
    fn why_unplaceable(&self, id: KitId) -> String {
        let slot = &self.kits[&id];
        let design = &self.designs[slot.design].design;
        let mut reasons = Vec::new();
        for (ci, cell) in self.cells.iter().enumerate() {
            let why = match (&cell.report, cell.alive) {
                (Some(report), true) => {
                    let blocked = slot.blocked_on(ci, cell.revision);
                    let reserved = |sku: &str| self.skus.get(sku).map_or(0, |&s| cell.reserved[s]);
                    match cost::capable(design, report)
                        .and_then(|()| cost::stocked(design, report, reserved))
                    {
                        Err(why) => why,
                        Ok(()) if blocked => Ineligible::BlockedHere,
                        Ok(()) => match cell.breaker.health() {
                            Health::Quarantined { until_ms } => {
                                Ineligible::Quarantined { until_ms }
                            }
                            Health::Probation if !cell.queue.is_empty() => Ineligible::Probing,
                            _ => continue,
                        },
                    }
                }
                _ => Ineligible::Lost,
            };
            reasons.push((cell.id.clone(), why));
        }
        format!("no cell can build it now: {}", explain(&reasons))
    }

    /// Put a pending kit at its place in a cell's queue, reserve its parts, bump its epoch.
    fn enqueue(&mut self, id: KitId, ci: usize, secs: f64, changes: &mut Vec<Change>) {
        let Some(slot) = self.kits.get_mut(&id) else {
            return;
        };
        self.pending.remove(&rank(&slot.kit));
        let cell = &mut self.cells[ci];
        for &(s, n) in &self.designs[slot.design].needs {
            cell.reserved[s] += n;
        }
        let at = match slot.kit.priority {
            Priority::High => {
                cell.high += 1;
                cell.high_secs += secs;
                cell.dispatched + cell.high - 1
            }
            Priority::Normal => {
                cell.normal_secs += secs;
                cell.queue.len()
            }
        };
        cell.queue.insert(at, id);
        slot.secs = secs;
        slot.reserved = true;
        slot.kit.epoch += 1;
        slot.kit.state = KitState::Assigned {
            cell: cell.id.clone(),
        };
        slot.held_by.push((cell.id.clone(), slot.kit.epoch));
        changes.push(Change::Assigned {
            kit: id,
            cell: cell.id.clone(),
            epoch: slot.kit.epoch,
        });
    }

    /// Take a kit out of whichever cell queue holds it; returns the cell and whether it had been
    /// dispatched.
    fn dequeue(&mut self, id: KitId) -> Option<(usize, bool)> {
        let slot = self.kits.get_mut(&id)?;
        let ci = *self.cell_index.get(slot.kit.state.cell()?)?;
        let cell = &mut self.cells[ci];
        let at = cell.queue.iter().position(|&k| k == id)?;
        cell.queue.remove(at);
        let dispatched = at < cell.dispatched;
        if dispatched {
            cell.dispatched -= 1;
            cell.dispatched_secs -= slot.secs;
        } else if at < cell.dispatched + cell.high {
            cell.high -= 1;
            cell.high_secs -= slot.secs;
        } else {
            cell.normal_secs -= slot.secs;
        }
        if slot.reserved {
            for &(s, n) in &self.designs[slot.design].needs {
                cell.reserved[s] -= n;
            }
            slot.reserved = false;
        }
        Some((ci, dispatched))
    }

    /// Level the cells' finish times by moving undispatched kits off the cell that finishes last.
    ///
    /// Quickest finish places kits one at a time, so a burst ends with the last cell up to one
    /// kit late. While some undispatched kit of the last-finishing cell would finish earlier on
    /// another eligible cell than that cell now finishes, the move that leaves the lower of the
    /// two finish times is made; when no such move exists, an exchange with a kit of another
    /// design on another cell is tried. Moved kits get a new epoch; nothing had been sent to the
    /// cell. Stops when neither shortens the makespan. Call it when a burst of orders is placed.
    pub fn rebalance(&mut self) -> Vec<Change> {
        if !self.placement.0.levels_finish_times() {
            return Vec::new();
        }
        let mut moved: Vec<Change> = Vec::new();
        // Greedy placement leaves each cell at most about one kit off level, so a few moves per
        // cell do the work; the cap keeps a burst of 10,000 kits well inside a second.
        let alive = self.cells.iter().filter(|c| c.alive).count();
        for _ in 0..4 * alive {
            if let Some((id, to, secs)) = self.best_move() {
                self.relocate(id, to, secs, &mut moved);
            } else if let Some(((k, to, k_secs), (m, from, m_secs))) = self.best_swap() {
                self.relocate(k, to, k_secs, &mut moved);
                self.relocate(m, from, m_secs, &mut moved);
            } else {
                break;
            }
        }
        // Persist only the last assignment of a kit moved more than once.
        let mut last = HashMap::new();
        for (i, change) in moved.iter().enumerate() {
            if let Change::Assigned { kit, .. } = change {
                last.insert(*kit, i);
            }
        }
        moved
            .into_iter()
            .enumerate()
            .filter(|(i, c)| matches!(c, Change::Assigned { kit, .. } if last[kit] == *i))
            .map(|(_, c)| c)
            .collect()
    }

    /// The move of an undispatched kit off the last-finishing cell that shortens it most:
    /// (kit, to, seconds on `to`).
    fn best_move(&self) -> Option<(KitId, usize, f64)> {
        let (from, latest) = self
            .cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.alive)
            .map(|(ci, c)| (ci, c.ahead(Priority::Normal)))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        let cell = &self.cells[from];
        let mut best: Option<(f64, KitId, usize, f64)> = None;
        let mut tried = vec![false; self.designs.len()];
        for &id in &cell.queue[cell.dispatched..] {
            let slot = &self.kits[&id];
            // Kits of one design never refused anywhere are interchangeable: try one of them.
            if slot.blocked_at.is_empty() && std::mem::replace(&mut tried[slot.design], true) {
                continue;
            }
            let needs = &self.designs[slot.design].needs;
            for (to, target) in self.cells.iter().enumerate() {
                if to == from || !target.takes_kits() {
                    continue;
                }
                let Some(secs) = target.secs[slot.design] else {
                    continue;
                };
                let finish = target.ahead(Priority::Normal) + secs;
                // Only a strict improvement, by more than rounding, counts.
                if finish >= latest - 1e-6 || !target.has_free(needs) {
                    continue;
                }
                if slot.blocked_on(to, target.revision) {
                    continue;
                }
                let worst = finish.max(latest - slot.secs);
                if best.is_none_or(|(w, ..)| worst < w) {
                    best = Some((worst, id, to, secs));
                }
            }
        }
        best.map(|(_, id, to, secs)| (id, to, secs))
    }

    /// Move an undispatched kit to cell `to` under a new epoch.
    fn relocate(&mut self, id: KitId, to: usize, secs: f64, changes: &mut Vec<Change>) {
        self.dequeue(id);
        if let Some(slot) = self.kits.get_mut(&id) {
            slot.kit.state = KitState::Queued;
        }
        self.enqueue(id, to, secs, changes);
    }

    /// When no single move helps: the exchange of an undispatched kit of the last-finishing cell
    /// with one of another design on another cell that leaves both below the current maximum.
    /// Returns ((kit, its new cell, seconds there), (other kit, its new cell, seconds there)).
    #[allow(clippy::type_complexity)]
    fn best_swap(&self) -> Option<((KitId, usize, f64), (KitId, usize, f64))> {
        let (from, latest) = self
            .cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.alive)
            .map(|(ci, c)| (ci, c.ahead(Priority::Normal)))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        let source = &self.cells[from];
        let refused = |slot: &KitSlot, ci: usize| slot.blocked_on(ci, self.cells[ci].revision);
        // One candidate per design and cell: every kit of a design costs the same on a cell.
        let reps: Vec<Vec<Option<KitId>>> = self
            .cells
            .iter()
            .map(|c| {
                let mut reps = vec![None; self.designs.len()];
                for &m in &c.queue[c.dispatched..] {
                    reps[self.kits[&m].design].get_or_insert(m);
                }
                reps
            })
            .collect();
        let mut best: Option<(f64, (KitId, usize, f64), (KitId, usize, f64))> = None;
        let mut tried = vec![false; self.designs.len()];
        for &k in &source.queue[source.dispatched..] {
            let ks = &self.kits[&k];
            // Kits of one design never refused anywhere are interchangeable: try one of them.
            if ks.blocked_at.is_empty() && std::mem::replace(&mut tried[ks.design], true) {
                continue;
            }
            for (to, target) in self.cells.iter().enumerate() {
                if to == from || !target.takes_kits() || refused(ks, to) {
                    continue;
                }
                let Some(k_there) = target.secs[ks.design] else {
                    continue;
                };
                if !target.has_free(&self.designs[ks.design].needs) {
                    continue;
                }
                let finish_to = target.ahead(Priority::Normal);
                for &m in reps[to].iter().flatten() {
                    let ms = &self.kits[&m];
                    if ms.design == ks.design {
                        continue;
                    }
                    let Some(m_here) = source.secs[ms.design] else {
                        continue;
                    };
                    if refused(ms, from) || !source.has_free(&self.designs[ms.design].needs) {
                        continue;
                    }
                    let worst = (latest - ks.secs + m_here).max(finish_to - ms.secs + k_there);
                    if worst < latest - 1e-6 && best.as_ref().is_none_or(|b| worst < b.0) {
                        best = Some((worst, (k, to, k_there), (m, from, m_here)));
                    }
                }
            }
        }
        best.map(|(_, a, b)| (a, b))
    }

    /// The next kit `cell` should build, marked dispatched; `None` when its queue is empty.
    pub fn next_kit(&mut self, cell: &CellId) -> Option<Dispatch> {
        let &ci = self.cell_index.get(cell)?;
        let c = &mut self.cells[ci];
        if !c.alive || c.queue.len() <= c.dispatched {
            return None;
        }
        let id = c.queue[c.dispatched];
        let slot = self.kits.get(&id)?;
        if c.high > 0 {
            c.high -= 1;
            c.high_secs -= slot.secs;
        } else {
            c.normal_secs -= slot.secs;
        }
        c.dispatched += 1;
        c.dispatched_secs += slot.secs;
        Some(Dispatch {
            kit: id,
            design: slot.kit.design.clone(),
            epoch: slot.kit.epoch,
        })
    }

    /// Check a cell's report about a kit against the current assignment.
    fn current(&self, kit: KitId, cell: &CellId, epoch: u32) -> Result<(), Stale> {
        let slot = self.kits.get(&kit).ok_or(Stale::UnknownKit(kit))?;
        let on_cell = matches!(
            &slot.kit.state,
            KitState::Assigned { cell: c } | KitState::Building { cell: c, .. } if c == cell
        );
        if !on_cell {
            return Err(Stale::NotAssigned {
                kit,
                cell: cell.clone(),
            });
        }
        if slot.kit.epoch != epoch {
            return Err(Stale::OldEpoch {
                kit,
                reported: epoch,
                current: slot.kit.epoch,
            });
        }
        Ok(())
    }

    /// The cell started (or moved on to) `action` of a kit; its parts are now the cell's to count.
    pub fn kit_started(
        &mut self,
        kit: KitId,
        cell: &CellId,
        epoch: u32,
        action: &str,
    ) -> Result<(), Stale> {
        self.current(kit, cell, epoch)?;
        let ci = self.cell_index[cell];
        let c = &mut self.cells[ci];
        let Some(slot) = self.kits.get_mut(&kit) else {
            return Err(Stale::UnknownKit(kit));
        };
        if slot.reserved {
            for &(s, n) in &self.designs[slot.design].needs {
                c.reserved[s] -= n;
            }
            slot.reserved = false;
        }
        // A cell that starts a kit it was never dispatched (a restart lost the dispatch) runs it
        // now, so move it into the dispatched part of the queue.
        if let Some(at) = c.queue.iter().position(|&k| k == kit)
            && at >= c.dispatched
        {
            c.queue.remove(at);
            if at < c.dispatched + c.high {
                c.high -= 1;
                c.high_secs -= slot.secs;
            } else {
                c.normal_secs -= slot.secs;
            }
            c.queue.insert(c.dispatched, kit);
            c.dispatched += 1;
            c.dispatched_secs += slot.secs;
        }
        slot.kit.state = KitState::Building {
            cell: cell.clone(),
            action: action.to_string(),
        };
        Ok(())
    }

    /// A cell finished a kit at `now_ms`. Counted once: a stale completion from a cell that had
    /// lost the kit is reconciled (the kit is done, whoever holds it now drops it); a repeat is a
    /// duplicate. The build is the kit's last attempt, and makes the cell healthy.
    pub fn kit_done(
        &mut self,
        kit: KitId,
        cell: &CellId,
        epoch: u32,
        verified: bool,
        now_ms: i64,
    ) -> Completion {
        let Some(slot) = self.kits.get(&kit) else {
            return Completion::Unknown;
        };
        if matches!(slot.kit.state, KitState::Done { .. }) {
            return Completion::Duplicate;
        }
        let current = self.current(kit, cell, epoch).is_ok();
        if !current && !slot.held_by.contains(&(cell.clone(), epoch)) {
            return Completion::NeverHeld;
        }
        let holder = slot.kit.state.cell().cloned();
        let dequeued = self.dequeue(kit);
        if let Some(slot) = self.kits.get_mut(&kit) {
            self.pending.remove(&rank(&slot.kit));
            slot.kit.state = KitState::Done {
                cell: cell.clone(),
                verified,
            };
            slot.attempts.push(Attempt {
                cell: cell.clone(),
                epoch,
                outcome: Outcome::Built,
                reason: if verified {
                    String::new()
                } else {
                    "not verified".into()
                },
                at_ms: now_ms,
            });
        }
        if let Some(&ci) = self.cell_index.get(cell) {
            let breaker = &mut self.cells[ci].breaker;
            self.probe_built |= breaker.health() == Health::Probation;
            breaker.built();
        }
        if current {
            return Completion::Recorded;
        }
        let revoked = match dequeued {
            Some((_, true)) => holder.filter(|h| h != cell),
            _ => None,
        };
        Completion::Reconciled { revoked }
    }

    /// BuildKit on `cell` found the kit blocked (not enough parts): place it on another cell, or
    /// leave it blocked with the reason. The cell is not offered it again until its report changes.
    pub fn kit_blocked(
        &mut self,
        kit: KitId,
        cell: &CellId,
        epoch: u32,
        reason: &str,
    ) -> Result<Vec<Change>, Stale> {
        self.current(kit, cell, epoch)?;
        let ci = self.cell_index[cell];
        self.dequeue(kit);
        let revision = self.cells[ci].revision;
        if let Some(slot) = self.kits.get_mut(&kit) {
            slot.blocked_at.push((ci, revision));
            slot.kit.state = KitState::Queued;
            self.pending.insert(rank(&slot.kit));
        }
        let mut changes = Vec::new();
        self.place(kit, &mut changes);
        for change in &mut changes {
            if let Change::Blocked {
                kit: k,
                reason: why,
            } = change
                && *k == kit
            {
                *why = format!("{cell} reported: {reason}; {why}");
                self.set_state(
                    kit,
                    KitState::Blocked {
                        reason: why.clone(),
                    },
                );
            }
        }
        Ok(changes)
    }

    /// The cell gave up on a kit at `now_ms` (BuildKit failed past recovery): the attempt is
    /// recorded and the kit placed again like a lost cell's, unless its attempts are used up.
    /// The failure counts on the cell's breaker; a cell it quarantines sheds its queued kits.
    pub fn kit_failed(
        &mut self,
        kit: KitId,
        cell: &CellId,
        epoch: u32,
        reason: &str,
        now_ms: i64,
    ) -> Result<Vec<Change>, Stale> {
        self.current(kit, cell, epoch)?;
        let ci = self.cell_index[cell];
        self.dequeue(kit);
        let Some(slot) = self.kits.get_mut(&kit) else {
            return Err(Stale::UnknownKit(kit));
        };
        // A report taken before a restart that lost the kit's new placement comes again with the
        // same epoch: one attempt, not two.
        if !slot
            .attempts
            .iter()
            .any(|a| &a.cell == cell && a.epoch == epoch)
        {
            slot.attempts.push(Attempt {
                cell: cell.clone(),
                epoch,
                outcome: Outcome::Failed,
                reason: reason.to_string(),
                at_ms: now_ms,
            });
        }
        let exhausted = slot.failures() >= self.policy.max_attempts as usize;
        let mut changes = Vec::new();
        let mut again = Vec::new();
        if exhausted {
            let reason = attempt::exhausted(&slot.attempts);
            slot.kit.state = KitState::Failed {
                reason: reason.clone(),
            };
            changes.push(Change::Failed { kit, reason });
        } else {
            again.push(kit);
        }
        if self.cells[ci].breaker.failed(&self.policy.breaker, now_ms) {
            again.extend(self.release_queued(ci));
        }
        self.replace(again, &mut changes);
        Ok(changes)
    }

    /// Take a cell's undispatched kits off it, for placing elsewhere.
    fn release_queued(&mut self, ci: usize) -> Vec<KitId> {
        let start = self.cells[ci].dispatched;
        let queued = self.cells[ci].queue[start..].to_vec();
        for &id in &queued {
            self.dequeue(id);
        }
        queued
    }

    /// Let the time pass (call it regularly): cells whose quarantine ended at `now_ms` go on
    /// probation, and, when one did or a probe was built since, waiting kits are placed again.
    pub fn tick(&mut self, now_ms: i64) -> Vec<Change> {
        let mut ended = std::mem::take(&mut self.probe_built);
        for cell in &mut self.cells {
            ended |= cell.breaker.tick(now_ms);
        }
        let mut changes = Vec::new();
        if ended {
            self.place_pending(&mut changes);
        }
        changes
    }

    /// An operator's reset of a cell's breaker: healthy at once, and waiting kits are placed
    /// again. `None` for a cell the schedule does not know.
    pub fn reset_cell(&mut self, cell: &CellId) -> Option<Vec<Change>> {
        let &ci = self.cell_index.get(cell)?;
        self.cells[ci].breaker.reset();
        let mut changes = Vec::new();
        self.place_pending(&mut changes);
        Some(changes)
    }

    /// Every cell's standing with its breaker, and whether it is alive.
    pub fn health(&self) -> Vec<(CellId, bool, Health)> {
        self.cells
            .iter()
            .map(|c| (c.id.clone(), c.alive, c.breaker.health()))
            .collect()
    }

    /// A kit's attempts that ended, oldest first (empty for an unknown kit).
    pub fn attempts(&self, kit: KitId) -> &[Attempt] {
        self.kits.get(&kit).map_or(&[], |s| &s.attempts)
    }

    /// A kit as the schedule holds it.
    pub fn kit(&self, id: KitId) -> Option<&Kit> {
        self.kits.get(&id).map(|s| &s.kit)
    }

    /// Every kit, in no particular order.
    pub fn kits(&self) -> impl Iterator<Item = &Kit> {
        self.kits.values().map(|s| &s.kit)
    }

    /// A cell's queue in execution order (dispatched kits first).
    pub fn queue(&self, cell: &CellId) -> Vec<KitId> {
        self.cell_index
            .get(cell)
            .map(|&ci| self.cells[ci].queue.clone())
            .unwrap_or_default()
    }

    /// Each cell's estimated time to finish its whole queue, in seconds.
    pub fn finish_secs(&self) -> Vec<(CellId, f64)> {
        self.cells
            .iter()
            .map(|c| (c.id.clone(), c.ahead(Priority::Normal)))
            .collect()
    }

    /// The estimated seconds of a kit on the cell holding it (0 when it is on none).
    pub fn kit_secs(&self, id: KitId) -> f64 {
        self.kits
            .get(&id)
            .filter(|s| s.kit.state.cell().is_some())
            .map_or(0.0, |s| s.secs)
    }
}

/// `cell: reason; cell: reason`, or a note that no cell has reported.
fn explain(reasons: &[(CellId, Ineligible)]) -> String {
    if reasons.is_empty() {
        return "no cell has reported".to_string();
    }
    reasons
        .iter()
        .map(|(cell, why)| format!("{cell}: {why}"))
        .collect::<Vec<_>>()
        .join("; ")
}
