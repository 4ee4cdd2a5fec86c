//! The pure core: [`FleetView`] folds what the bus says ([`Input`]) into the console's state.
//! No I/O here; the snapshots it gives are in [`crate::snapshot`].

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::Arc;

use wire::msg;

use crate::layout::Layout;

/// How many events each cell keeps for its log.
pub const CELL_EVENTS: usize = 500;
/// How many events the fleet keeps for the events page.
pub const FLEET_EVENTS: usize = 10_000;

/// One thing the bus said, decoded.
#[derive(Debug, Clone)]
pub enum Input {
    /// A cell's liveliness token appeared (`true`) or went away (`false`).
    Alive {
        /// The cell.
        cell: String,
        /// Whether its token is there now.
        alive: bool,
    },
    /// `cells/<cell>/status`.
    Status(msg::CellStatus),
    /// `cells/<cell>/events`.
    Event(msg::BuildKitEvent),
    /// `cells/<cell>/kits`.
    Kit(msg::KitState),
    /// `cells/<cell>/acks`.
    Ack(msg::SkillApplied),
    /// A skill document (`kb/skills/**`, live or queried).
    Skill(msg::SkillDocument),
    /// A workstation document (`kb/ontology/workstations/*`, live or queried).
    Workstation(msg::OntologyDocument),
    /// The orchestrator's answer on `orchestrator/kits`.
    Orders(msg::OrderListing),
    /// The orchestrator's answer on `orchestrator/cells`.
    Health(msg::CellHealthListing),
    /// Events the feed dropped because the console fell behind.
    Dropped(u64),
}

/// A BuildKitEvent as the console keeps it: what a person reads, not the whole record.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EventRecord {
    /// Arrival order, fleet-wide.
    pub seq: u64,
    /// When the cell says it happened.
    pub at_ms: i64,
    /// The cell.
    pub cell: String,
    /// The order and kit.
    pub order_id: String,
    /// The kit's index in its order.
    pub kit_index: u32,
    /// The plan step.
    pub step: u32,
    /// The action and its arguments.
    pub action: String,
    /// The action's arguments.
    pub args: Vec<String>,
    /// `precondition`, `execute`, `effect`, `done`, `failed`, `rebind`.
    pub phase: &'static str,
    /// Why it failed; empty otherwise.
    pub failure: String,
    /// The predicates that did not hold, as `name(args): reason`.
    pub failed_predicates: Vec<String>,
    /// What the agent did about it, when it did anything.
    pub recovery: Option<RecoveryRecord>,
    /// `failure`, `recovery` or empty: how the log highlights it.
    pub highlight: &'static str,
}

/// A recovery, as the log shows it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RecoveryRecord {
    /// `dropped part`, `flipped part`, ...
    pub cause: &'static str,
    /// `replan`, `wait` or `rebind`.
    pub strategy: &'static str,
    /// Which attempt it was.
    pub attempt: u32,
    /// Whether it worked (known once it ended).
    pub succeeded: bool,
    /// What the agent said.
    pub detail: String,
    /// The part it was about.
    pub part: String,
}

/// Where the current kit of a cell stands, derived from its events (nothing publishes it).
#[derive(Debug, Clone, Default)]
pub struct KitProgress {
    /// `(order, kit)` being built.
    pub kit: Option<(String, u32)>,
    /// Parts placed in the kit tray so far, in order, with their SKU when known.
    pub placed: Vec<String>,
    /// The part the robot holds.
    pub held: Option<String>,
    /// What the kit tray was last put on (the work table, then the finished-kit receiver);
    /// `None` while it is where the cell starts it.
    pub tray_rests_on: Option<String>,
    /// Whether the robot holds the kit tray (with its kit).
    pub tray_held: bool,
    /// Parts set aside (flipped or faulty), for the drawing.
    pub set_aside: BTreeSet<String>,
    /// The object the current action addresses: where the robot is drawn.
    pub robot_at: Option<String>,
    /// The current action.
    pub action: String,
}

/// Everything known of one cell.
#[derive(Debug, Clone, Default)]
pub struct CellRecord {
    /// Its last status.
    pub status: Option<msg::CellStatus>,
    /// Whether its token is there; `None` until liveliness said anything.
    pub alive: Option<bool>,
    /// When the console saw its token go.
    pub lost_at_ms: Option<i64>,
    /// The orchestrator's breaker for it.
    pub health: Option<msg::CellHealth>,
    /// When the console last heard anything of it.
    pub last_heard_ms: i64,
    /// Its last events, oldest first.
    pub events: VecDeque<Arc<EventRecord>>,
    /// Recoveries seen in its events.
    pub recoveries: u64,
    /// Failed phases seen in its events.
    pub failures: u64,
    /// The last kit it finished (built, blocked, failed), with ARIAC's slot check.
    pub last_kit: Option<msg::KitState>,
    /// Kits it reported BUILT on `cells/<cell>/kits`.
    pub built: BTreeSet<(String, u32)>,
    /// The current kit, as its events tell.
    pub progress: KitProgress,
}

/// One skill version as kb-store published it (the XML kept for diffs).
#[derive(Debug, Clone)]
pub struct SkillVersion {
    /// The document.
    pub doc: msg::SkillDocument,
}

/// When the console saw a kit start and end (the orchestrator's listing has neither).
#[derive(Debug, Clone, Copy, Default)]
pub struct KitTimes {
    /// First seen BUILDING.
    pub started_ms: Option<i64>,
    /// First seen in a final phase.
    pub finished_ms: Option<i64>,
}

/// The console's whole state.
#[derive(Debug, Default)]
pub struct FleetView {
    /// The fleet's name.
    pub fleet: String,
    /// Cells by name.
    pub cells: BTreeMap<String, CellRecord>,
    /// Fleet-wide events, oldest first.
    pub events: VecDeque<Arc<EventRecord>>,
    next_seq: u64,
    /// Events dropped by the feed.
    pub dropped_events: u64,
    /// Skill name -> version -> document.
    pub skills: BTreeMap<String, BTreeMap<u64, SkillVersion>>,
    /// (cell, skill) -> the last ack.
    pub acks: BTreeMap<(String, String), msg::SkillApplied>,
    /// Workstation documents by name, latest version.
    pub workstations: BTreeMap<String, msg::OntologyDocument>,
    /// Parsed layouts by (document, version); `None` when it did not parse.
    pub layouts: BTreeMap<(String, u64), Option<Arc<Layout>>>,
    /// The orchestrator's last listing.
    pub orders: Option<msg::OrderListing>,
    /// When the listing came.
    pub orders_at_ms: i64,
    /// Kit start and end times as the console saw them.
    pub kit_times: BTreeMap<(String, u32), KitTimes>,
}

impl FleetView {
    /// Every kit design the fleet has shown: in a workstation document or layout, or an
    /// order.
    pub fn known_designs(&self) -> std::collections::BTreeSet<String> {
        let named = self.workstations.values().flat_map(|d| d.designs.clone());
        let laid_out = self
            .layouts
            .values()
            .flatten()
            .flat_map(|l| l.designs.keys().cloned());
        let ordered = self
            .orders
            .iter()
            .flat_map(|l| &l.orders)
            .filter_map(|o| o.order.as_ref())
            .map(|o| o.kit_design.clone())
            .filter(|d| !d.is_empty());
        named.chain(laid_out).chain(ordered).collect()
    }

    /// An empty view of fleet `fleet`.
    pub fn new(fleet: &str) -> FleetView {
        FleetView {
            fleet: fleet.to_string(),
            ..FleetView::default()
        }
    }

    /// Fold one input in, at console time `now_ms`.
    pub fn apply(&mut self, input: Input, now_ms: i64) {
        match input {
            Input::Alive { cell, alive } => self.alive(&cell, alive, now_ms),
            Input::Status(s) => self.status(s, now_ms),
            Input::Event(e) => self.event(e, now_ms),
            Input::Kit(k) => self.kit(k, now_ms),
            Input::Ack(a) => {
                self.acks.insert((a.cell.clone(), a.skill.clone()), a);
            }
            Input::Skill(doc) => self.skill(doc),
            Input::Workstation(doc) => self.workstation(doc),
            Input::Orders(listing) => self.listing(listing, now_ms),
            Input::Health(h) => self.health(h),
            Input::Dropped(n) => self.dropped_events += n,
        }
    }

    fn cell_mut(&mut self, cell: &str) -> &mut CellRecord {
        self.cells.entry(cell.to_string()).or_default()
    }

    fn alive(&mut self, cell: &str, alive: bool, now_ms: i64) {
        let record = self.cell_mut(cell);
        record.alive = Some(alive);
        record.lost_at_ms = (!alive).then_some(now_ms);
        record.last_heard_ms = now_ms;
    }

    fn status(&mut self, status: msg::CellStatus, now_ms: i64) {
        if status.cell.is_empty() {
            return;
        }
        let cell = status.cell.clone();
        let record = self.cell_mut(&cell);
        record.last_heard_ms = now_ms;
        record.status = Some(status);
    }

    fn event(&mut self, e: msg::BuildKitEvent, now_ms: i64) {
        if e.cell.is_empty() {
            return;
        }
        self.next_seq += 1;
        let record = Arc::new(event_record(self.next_seq, &e));
        let cell = self.cell_mut(&e.cell);
        cell.last_heard_ms = now_ms;
        if record.recovery.is_some() {
            cell.recoveries += 1;
        }
        if record.phase == "failed" {
            cell.failures += 1;
        }
        follow_progress(&mut cell.progress, &e);
        push_bounded(&mut cell.events, Arc::clone(&record), CELL_EVENTS);
        push_bounded(&mut self.events, record, FLEET_EVENTS);
    }

    fn kit(&mut self, k: msg::KitState, now_ms: i64) {
        self.time_kit(&k, now_ms);
        if k.cell.is_empty() {
            return;
        }
        let name = k.cell.clone();
        let cell = self.cell_mut(&name);
        cell.last_heard_ms = now_ms;
        match k.phase() {
            msg::KitPhase::Built => {
                cell.built.insert((k.order_id.clone(), k.kit_index));
                cell.last_kit = Some(k);
            }
            msg::KitPhase::Blocked | msg::KitPhase::Failed => cell.last_kit = Some(k),
            _ => {}
        }
    }

    /// Note when a kit was first seen building and first seen ended.
    fn time_kit(&mut self, k: &msg::KitState, now_ms: i64) {
        let times = self
            .kit_times
            .entry((k.order_id.clone(), k.kit_index))
            .or_default();
        if k.phase() == msg::KitPhase::Building && times.started_ms.is_none() {
            times.started_ms = Some(now_ms);
        }
        if is_final(k.phase()) && times.finished_ms.is_none() {
            let at = if k.updated_at_ms > 0 {
                k.updated_at_ms
            } else {
                now_ms
            };
            times.finished_ms = Some(at);
        }
    }

    fn skill(&mut self, doc: msg::SkillDocument) {
        if doc.name.is_empty() || doc.version == 0 {
            return;
        }
        let versions = self.skills.entry(doc.name.clone()).or_default();
        versions.insert(doc.version, SkillVersion { doc });
    }

    fn workstation(&mut self, doc: msg::OntologyDocument) {
        if doc.name.is_empty() {
            return;
        }
        let newer = self
            .workstations
            .get(&doc.name)
            .is_none_or(|d| doc.version > d.version || doc.cells != d.cells);
        if newer && !doc.xml.is_empty() {
            let key = (doc.name.clone(), doc.version);
            self.layouts
                .entry(key)
                .or_insert_with(|| crate::layout::from_document(&doc).map(Arc::new));
            self.workstations.insert(doc.name.clone(), doc);
        }
    }

    fn listing(&mut self, listing: msg::OrderListing, now_ms: i64) {
        if !listing.error.is_empty() {
            tracing::debug!("the orchestrator's listing: {}", listing.error);
            return;
        }
        let mut listed = BTreeSet::new();
        for kit in listing.orders.iter().flat_map(|o| &o.kits) {
            listed.insert((kit.order_id.clone(), kit.kit_index));
            self.time_kit(kit, now_ms);
        }
        // Times of kits the orchestrator no longer lists would only grow the map.
        self.kit_times.retain(|k, _| listed.contains(k));
        self.orders = Some(listing);
        self.orders_at_ms = now_ms;
    }

    fn health(&mut self, listing: msg::CellHealthListing) {
        if !listing.error.is_empty() {
            return;
        }
        for h in listing.cells {
            if h.cell.is_empty() {
                continue;
            }
            let cell = h.cell.clone();
            self.cell_mut(&cell).health = Some(h);
        }
    }

    /// The workstation document a cell's drawing comes from, and whether kb-store binds it to
    /// the cell (otherwise it is the best guess from what the cell has said).
    pub fn workstation_of(&self, cell: &str) -> Option<(&msg::OntologyDocument, bool)> {
        if let Some(doc) = self
            .workstations
            .values()
            .find(|d| d.cells.iter().any(|c| c == cell))
        {
            return Some((doc, true));
        }
        let record = self.cells.get(cell);
        let names = record.map(mentioned_names).unwrap_or_default();
        let rank = |d: &msg::OntologyDocument| {
            let kind = u8::from(d.kind() == msg::OntologyKind::Workstation);
            let hits = self
                .layout_of(d)
                .map_or(0, |l| names.iter().filter(|n| l.knows(n)).count());
            (hits, kind)
        };
        // max_by_key keeps the last of equals; reversed, the first by name wins a tie.
        self.workstations
            .values()
            .rev()
            .max_by_key(|d| rank(d))
            .map(|d| (d, false))
    }

    /// The parsed layout of a document, if it parsed.
    pub fn layout_of(&self, doc: &msg::OntologyDocument) -> Option<&Arc<Layout>> {
        self.layouts
            .get(&(doc.name.clone(), doc.version))
            .and_then(Option::as_ref)
    }
}

/// The names a cell's status and events mention: its SKUs and the objects its actions used.
fn mentioned_names(record: &CellRecord) -> BTreeSet<String> {
    let mut names: BTreeSet<String> = record
        .status
        .iter()
        .flat_map(|s| s.stock.keys().cloned())
        .collect();
    for e in record.events.iter().rev().take(100) {
        names.extend(e.args.iter().cloned());
    }
    names
}

fn push_bounded<T>(ring: &mut VecDeque<T>, item: T, cap: usize) {
    if ring.len() == cap {
        ring.pop_front();
    }
    ring.push_back(item);
}

/// Whether a kit's phase is an end.
pub fn is_final(phase: msg::KitPhase) -> bool {
    matches!(
        phase,
        msg::KitPhase::Built
            | msg::KitPhase::Blocked
            | msg::KitPhase::Failed
            | msg::KitPhase::Cancelled
    )
}

/// An event phase as the pages name it.
pub fn phase_name(phase: msg::EventPhase) -> &'static str {
    match phase {
        msg::EventPhase::Unspecified => "?",
        msg::EventPhase::Precondition => "precondition",
        msg::EventPhase::Execute => "execute",
        msg::EventPhase::Effect => "effect",
        msg::EventPhase::Done => "done",
        msg::EventPhase::Failed => "failed",
        msg::EventPhase::Rebind => "rebind",
    }
}

fn event_record(seq: u64, e: &msg::BuildKitEvent) -> EventRecord {
    let phase = phase_name(e.phase());
    // A rebind is late binding at work, not a recovery (the proto says none is counted).
    let recovery = e
        .recovery
        .as_ref()
        .filter(|r| r.attempted && e.phase() != msg::EventPhase::Rebind)
        .map(|r| RecoveryRecord {
            cause: r.cause().label(),
            strategy: r.strategy_kind().label(),
            attempt: r.attempt,
            succeeded: r.succeeded,
            detail: r.detail.clone(),
            part: r.part.clone(),
        });
    let failed_predicates = e
        .predicates
        .iter()
        .filter(|p| !p.holds)
        .map(|p| format!("{}({}): {}", p.predicate, p.args.join(", "), p.reason))
        .collect();
    let highlight = match (phase, &recovery) {
        ("failed", _) => "failure",
        (_, Some(_)) => "recovery",
        _ => "",
    };
    EventRecord {
        seq,
        at_ms: e.at_ms,
        cell: e.cell.clone(),
        order_id: e.order_id.clone(),
        kit_index: e.kit_index,
        step: e.step_index,
        action: e.action.clone(),
        args: e.args.clone(),
        phase,
        failure: e.failure_reason.clone(),
        failed_predicates,
        recovery,
        highlight,
    }
}

/// Move the drawing's state along with one event: the robot goes where its action points,
/// a taken part is held, a placed part is in the kit; a new kit starts from the cell's start
/// layout again (the cell is shipped out and restocked between kits).
fn follow_progress(p: &mut KitProgress, e: &msg::BuildKitEvent) {
    let kit = (e.order_id.clone(), e.kit_index);
    if p.kit.as_ref() != Some(&kit) {
        *p = KitProgress {
            kit: Some(kit),
            ..KitProgress::default()
        };
    }
    p.action = e.action.clone();
    p.robot_at = robot_target(&e.action, &e.args);
    if e.phase() != msg::EventPhase::Done {
        return;
    }
    let arg = |i: usize| e.args.get(i).cloned();
    match e.action.as_str() {
        "take-kitTray" | "take-kit" => p.tray_held = true,
        "place-kitTray" | "place-kit" => {
            p.tray_held = false;
            p.tray_rests_on = robot_target(&e.action, &e.args);
        }
        "take-part" | "retrieve-part" => p.held = arg(1),
        "place-part" => {
            if let Some(part) = arg(1) {
                p.placed.retain(|q| q != &part);
                p.placed.push(part);
            }
            p.held = None;
        }
        "set-aside-part" => {
            if let Some(part) = arg(1) {
                p.placed.retain(|q| q != &part);
                p.set_aside.insert(part);
            }
            p.held = None;
        }
        _ => {}
    }
}

/// The object an action takes the robot to, by the shipped skills' parameters (robot first):
/// where the robot is drawn, since no message carries its pose.
fn robot_target(action: &str, args: &[String]) -> Option<String> {
    let at = match action {
        // (robot, part, sku, kit, effector): to the kit.
        "place-part" => 3,
        // (robot, kit, effector, receiver): to the receiver.
        "place-kit" => 3,
        // (robot, tray, table, effector): to the table.
        "place-kitTray" => 2,
        // (robot, sku, kit).
        "look-for-slot" => 2,
        // (robot, effector, holder, station): to the holder.
        "attach-endEffector" | "detach-endEffector" | "look-for-endEffector" => 2,
        "init-robot" => 0,
        _ => 1,
    };
    args.get(at).or_else(|| args.first()).cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn designs_are_known_from_workstations_and_orders() {
        let mut v = FleetView::new("f");
        v.workstations.insert(
            "goal1".into(),
            msg::OntologyDocument {
                name: "goal1".into(),
                designs: vec!["kit_a".into()],
                ..Default::default()
            },
        );
        v.orders = Some(msg::OrderListing {
            orders: vec![msg::OrderSummary {
                order: Some(msg::KitOrder {
                    kit_design: "kit_b".into(),
                    ..Default::default()
                }),
                ..Default::default()
            }],
            ..Default::default()
        });
        let known: Vec<String> = v.known_designs().into_iter().collect();
        assert_eq!(known, ["kit_a", "kit_b"]);
    }

    fn event(action: &str, args: &[&str], phase: msg::EventPhase) -> msg::BuildKitEvent {
        msg::BuildKitEvent {
            cell: "cell-1".into(),
            order_id: "1".into(),
            kit_index: 0,
            action: action.into(),
            args: args.iter().map(|a| a.to_string()).collect(),
            phase: phase as i32,
            ..Default::default()
        }
    }

    #[test]
    fn a_lost_token_marks_the_cell_lost_with_the_time() {
        let mut view = FleetView::new("f");
        view.apply(
            Input::Alive {
                cell: "cell-1".into(),
                alive: true,
            },
            10,
        );
        assert_eq!(view.cells["cell-1"].alive, Some(true));
        view.apply(
            Input::Alive {
                cell: "cell-1".into(),
                alive: false,
            },
            20,
        );
        assert_eq!(view.cells["cell-1"].alive, Some(false));
        assert_eq!(view.cells["cell-1"].lost_at_ms, Some(20));
    }

    #[test]
    fn events_move_parts_into_the_kit_and_reset_on_the_next_kit() {
        let mut view = FleetView::new("f");
        let done = msg::EventPhase::Done;
        for e in [
            event("take-kitTray", &["robot_1", "kit_tray_1", "box_1"], done),
            event(
                "place-kitTray",
                &["robot_1", "kit_tray_1", "work_table_1"],
                done,
            ),
            event("take-part", &["robot_1", "part_a_1", "sku_part_a"], done),
            event("place-part", &["robot_1", "part_a_1", "sku_part_a"], done),
            event(
                "take-part",
                &["robot_1", "part_b_1"],
                msg::EventPhase::Execute,
            ),
        ] {
            view.apply(Input::Event(e), 1);
        }
        let p = &view.cells["cell-1"].progress;
        assert_eq!(p.tray_rests_on.as_deref(), Some("work_table_1"));
        assert!(!p.tray_held);
        assert_eq!(p.placed, vec!["part_a_1".to_string()]);
        assert_eq!(p.robot_at.as_deref(), Some("part_b_1"));
        let mut next = event("init-robot", &["robot_1"], done);
        next.kit_index = 1;
        view.apply(Input::Event(next), 2);
        assert!(view.cells["cell-1"].progress.placed.is_empty());
    }

    #[test]
    fn failures_and_recoveries_are_counted_and_highlighted() {
        let mut view = FleetView::new("f");
        let mut failed = event(
            "take-part",
            &["robot_1", "part_a_1"],
            msg::EventPhase::Failed,
        );
        failed.failure_reason = "part-is-upright does not hold".into();
        failed.recovery = Some(msg::RecoveryInfo {
            attempted: true,
            cause: msg::RecoveryCause::FlippedPart as i32,
            ..Default::default()
        });
        view.apply(Input::Event(failed), 1);
        let cell = &view.cells["cell-1"];
        assert_eq!((cell.failures, cell.recoveries), (1, 1));
        assert_eq!(cell.events[0].highlight, "failure");
        assert_eq!(
            cell.events[0].recovery.as_ref().map(|r| r.cause),
            Some("flipped part")
        );
    }

    #[test]
    fn a_rebind_is_no_recovery() {
        let mut view = FleetView::new("f");
        let mut rebind = event(
            "take-part",
            &["robot_1", "part_a_1"],
            msg::EventPhase::Rebind,
        );
        rebind.recovery = Some(msg::RecoveryInfo {
            attempted: true,
            cause: msg::RecoveryCause::LateBinding as i32,
            ..Default::default()
        });
        view.apply(Input::Event(rebind), 1);
        assert_eq!(view.cells["cell-1"].recoveries, 0);
        assert_eq!(view.cells["cell-1"].events[0].highlight, "");
    }

    #[test]
    fn the_event_rings_are_bounded() {
        let mut view = FleetView::new("f");
        for i in 0..(CELL_EVENTS + 10) {
            let mut e = event("look-for-part", &["robot_1"], msg::EventPhase::Done);
            e.step_index = i as u32;
            view.apply(Input::Event(e), 1);
        }
        assert_eq!(view.cells["cell-1"].events.len(), CELL_EVENTS);
        assert_eq!(view.events.len(), CELL_EVENTS + 10);
    }
}
