//! What each page shows, computed from a [`FleetView`] and serialised as JSON. Tables are
//! paged here, on the server, so that a page of 100 cells or 10,000 kits sends one page.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use wire::msg;

use crate::layout::{Footprint, Layout};
use crate::model::{CellRecord, EventRecord, FleetView, is_final};

/// Rows a table page holds unless the page asks for another size.
pub const PAGE_SIZE: usize = 50;
/// The most rows a page may ask for.
pub const MAX_PAGE_SIZE: usize = 500;
/// Events one snapshot carries at most.
pub const EVENTS_SHOWN: usize = 200;

/// What a page asks for: which view, which page of it, and its filters.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct Ask {
    /// `fleet`, `cell`, `orders`, `skills`, `events`.
    #[serde(default)]
    pub view: String,
    /// 0-based page.
    #[serde(default)]
    pub page: usize,
    /// Rows per page.
    pub size: Option<usize>,
    /// The cell (cell page; a filter on the events page).
    pub cell: Option<String>,
    /// Kit state (orders) or event phase (events) to show only.
    pub state: Option<String>,
    /// Text that an event's action, arguments or reason must contain.
    pub q: Option<String>,
    /// Only failures and recoveries (events).
    #[serde(default)]
    pub problems: bool,
    /// A skill (skills page: the diff's skill).
    pub skill: Option<String>,
    /// Diff from this version.
    pub from: Option<u64>,
    /// Diff to this version.
    pub to: Option<u64>,
}

impl Ask {
    fn size(&self) -> usize {
        self.size.unwrap_or(PAGE_SIZE).clamp(1, MAX_PAGE_SIZE)
    }
}

/// The JSON of the view `ask` names, at console time `now_ms`.
pub fn view(v: &FleetView, ask: &Ask, now_ms: i64) -> Value {
    let body = match ask.view.as_str() {
        "cell" => cell_page(v, ask.cell.as_deref().unwrap_or_default()),
        "orders" => orders_page(v, ask, now_ms),
        "skills" => skills_page(v, ask),
        "events" => events_page(v, ask),
        _ => fleet_page(v, ask),
    };
    json!({ "fleet": v.fleet, "now_ms": now_ms, "view": body })
}

/// One row of the fleet table.
#[derive(Debug, Serialize)]
pub struct CellRow {
    /// The cell.
    pub cell: String,
    /// `alive`, `lost` or `unknown` (no token seen either way yet).
    pub liveness: &'static str,
    /// When its token went, console time.
    pub lost_at_ms: Option<i64>,
    /// The orchestrator's breaker: `healthy`, `quarantined`, `probe` or `-`.
    pub health: &'static str,
    /// For a quarantined cell.
    pub quarantined_until_ms: i64,
    /// Breaker failures in a row.
    pub consecutive_failures: u32,
    /// `idle`, `building`, `faulted`, `blocked`, `offline`, `?`.
    pub state: &'static str,
    /// `design order#kit`, or empty.
    pub kit: String,
    /// The action being run.
    pub action: String,
    /// The last verified action and its result.
    pub verification: Option<Verification>,
    /// Recoveries seen in its events.
    pub recoveries: u64,
    /// Failed phases seen in its events.
    pub failures: u64,
    /// SKU -> parts in stock.
    pub stock: BTreeMap<String, u32>,
    /// The skill set's hash.
    pub skill_set_hash: String,
    /// Skill -> version applied.
    pub skill_versions: BTreeMap<String, u64>,
    /// Kits built, as the cell counts them.
    pub kits_built: u64,
    /// The last finished kit: `order#kit built 4/4 ok`.
    pub last_kit: String,
    /// When the cell last said anything, console time.
    pub last_heard_ms: i64,
    /// When the cell stamped its last status.
    pub status_at_ms: i64,
}

/// The last verification of a cell.
#[derive(Debug, Serialize)]
pub struct Verification {
    /// The action.
    pub action: String,
    /// Whether every precondition and effect held.
    pub passed: bool,
    /// Why not.
    pub reason: String,
}

fn cell_state(s: msg::CellState) -> &'static str {
    match s {
        msg::CellState::Unspecified => "?",
        msg::CellState::Idle => "idle",
        msg::CellState::Building => "building",
        msg::CellState::Faulted => "faulted",
        msg::CellState::Blocked => "blocked",
        msg::CellState::Offline => "offline",
    }
}

fn health_name(h: Option<&msg::CellHealth>) -> &'static str {
    match h.map(msg::CellHealth::breaker) {
        Some(msg::CellBreaker::Closed) => "healthy",
        Some(msg::CellBreaker::Open) => "quarantined",
        Some(msg::CellBreaker::HalfOpen) => "probe",
        _ => "-",
    }
}

/// A cell's row.
pub fn cell_row(name: &str, c: &CellRecord) -> CellRow {
    let status = c.status.clone().unwrap_or_default();
    let verification = status.last_verification.as_ref().map(|v| Verification {
        action: v.action.clone(),
        passed: v.passed,
        reason: v.reason.clone(),
    });
    let kit = if status.kit_design.is_empty() {
        String::new()
    } else {
        format!(
            "{} {}#{}",
            status.kit_design, status.order_id, status.kit_index
        )
    };
    CellRow {
        cell: name.to_string(),
        liveness: match c.alive {
            Some(true) => "alive",
            Some(false) => "lost",
            None => "unknown",
        },
        lost_at_ms: c.lost_at_ms,
        health: health_name(c.health.as_ref()),
        quarantined_until_ms: c.health.as_ref().map_or(0, |h| h.quarantined_until_ms),
        consecutive_failures: c.health.as_ref().map_or(0, |h| h.consecutive_failures),
        state: if c.status.is_some() {
            cell_state(status.state())
        } else {
            "?"
        },
        kit,
        action: status.current_action.clone(),
        verification,
        recoveries: c.recoveries,
        failures: c.failures,
        stock: status.stock.clone(),
        skill_set_hash: status.skill_set_hash.clone(),
        skill_versions: status.skill_versions.clone(),
        kits_built: status.kits_built.max(c.built.len() as u64),
        last_kit: c.last_kit.as_ref().map(last_kit_text).unwrap_or_default(),
        last_heard_ms: c.last_heard_ms,
        status_at_ms: status.updated_at_ms,
    }
}

fn last_kit_text(k: &msg::KitState) -> String {
    let ended = match k.phase() {
        msg::KitPhase::Built => "built",
        msg::KitPhase::Blocked => "blocked",
        _ => "FAILED",
    };
    let good = k
        .slots
        .iter()
        .filter(|s| s.issue() == msg::SlotIssue::None)
        .count();
    let check = if k.slots.is_empty() {
        String::new()
    } else if good == k.slots.len() {
        format!(" {good}/{} ok", k.slots.len())
    } else {
        format!(" {good}/{} slots ok", k.slots.len())
    };
    format!("{}#{} {ended}{check}", k.order_id, k.kit_index)
}

fn page_of<T>(items: Vec<T>, ask: &Ask) -> (Vec<T>, Value) {
    let size = ask.size();
    let total = items.len();
    let pages = total.div_ceil(size).max(1);
    let page = ask.page.min(pages - 1);
    let rows = items.into_iter().skip(page * size).take(size).collect();
    (
        rows,
        json!({ "page": page, "pages": pages, "size": size, "total": total }),
    )
}

/// A name's order as people count: `cell-2` before `cell-10`.
fn natural_key(name: &str) -> (String, u64, String) {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (stem, number) = name.split_at(name.len() - digits);
    (
        stem.to_string(),
        number.parse().unwrap_or(0),
        name.to_string(),
    )
}

fn fleet_page(v: &FleetView, ask: &Ask) -> Value {
    let mut rows: Vec<CellRow> = v.cells.iter().map(|(n, c)| cell_row(n, c)).collect();
    rows.sort_by_cached_key(|r| natural_key(&r.cell));
    let count = |f: &dyn Fn(&CellRow) -> bool| rows.iter().filter(|r| f(r)).count();
    let totals = json!({
        "cells": rows.len(),
        "alive": count(&|r| r.liveness == "alive"),
        "lost": count(&|r| r.liveness == "lost"),
        "quarantined": count(&|r| r.health == "quarantined" || r.health == "probe"),
        "kits_built": rows.iter().map(|r| r.kits_built).sum::<u64>(),
    });
    let (rows, paging) = page_of(rows, ask);
    json!({ "kind": "fleet", "totals": totals, "paging": paging, "rows": rows })
}

/// Where a part is drawn now.
#[derive(Debug, Serialize)]
struct PartNow {
    name: String,
    sku: Option<String>,
    x: f64,
    y: f64,
    hx: f64,
    hy: f64,
    /// `start`, `held`, `in-kit`, `set-aside`.
    place: &'static str,
}

/// A slot of the kit being built, where it is drawn and what fills it.
#[derive(Debug, Serialize)]
struct SlotNow {
    slot: String,
    sku: String,
    x: f64,
    y: f64,
    part: Option<String>,
    /// ARIAC's issue once the kit was checked, else empty.
    issue: &'static str,
}

fn issue_name(i: msg::SlotIssue) -> &'static str {
    match i {
        msg::SlotIssue::None => "ok",
        msg::SlotIssue::MissingPart => "missing part",
        msg::SlotIssue::FlippedPart => "flipped part",
        msg::SlotIssue::FaultyPart => "faulty part",
        msg::SlotIssue::WrongType => "wrong type",
    }
}

fn cell_page(v: &FleetView, name: &str) -> Value {
    let Some(record) = v.cells.get(name) else {
        return json!({ "kind": "cell", "cell": name, "known": false });
    };
    let events: Vec<&EventRecord> = record
        .events
        .iter()
        .rev()
        .take(EVENTS_SHOWN)
        .map(|e| e.as_ref())
        .collect();
    let drawing = v
        .workstation_of(name)
        .and_then(|(doc, bound)| Some((v.layout_of(doc)?, bound)))
        .map(|(layout, bound)| drawing(layout, bound, record));
    let last_kit = record.last_kit.as_ref().map(|k| {
        let slots: Vec<Value> = k
            .slots
            .iter()
            .map(|s| {
                json!({ "slot": s.slot, "sku": s.sku, "part": s.part,
                        "issue": issue_name(s.issue()), "offset_m": s.offset_m })
            })
            .collect();
        json!({ "kit": last_kit_text(k), "reason": k.reason, "verified": k.verified,
                "recoveries": k.recoveries, "actions_verified": k.actions_verified, "slots": slots })
    });
    json!({
        "kind": "cell", "cell": name, "known": true,
        "row": cell_row(name, record),
        "drawing": drawing,
        "last_kit": last_kit,
        "events": events,
    })
}

/// The cell drawn now: its start layout moved along by its current kit's events.
fn drawing(layout: &Layout, bound: bool, c: &CellRecord) -> Value {
    let p = &c.progress;
    let tray = layout.first_of("kit-tray");
    // Where the tray rests: where the cell starts it, else the centre of what it was put on
    // (the sim knows the exact spot; the bus does not say it).
    let rest = p
        .tray_rests_on
        .as_deref()
        .and_then(|n| layout.object(n))
        .or(tray)
        .map(|o| (o.x, o.y));
    let robot_at = robot_position(layout, c, rest);
    let tray_at = if p.tray_held { robot_at.or(rest) } else { rest };
    let mut slots = slots_at(layout, c, tray_at);
    fill_slots(&mut slots, layout, c);
    let parts: Vec<PartNow> = layout
        .objects
        .iter()
        .filter(|o| o.class == "part")
        .map(|o| part_now(o, &slots, p, robot_at))
        .collect();
    let statics: Vec<&Footprint> = layout
        .objects
        .iter()
        .filter(|o| o.class != "part")
        .collect();
    json!({
        "document": layout.document, "version": layout.version, "bound": bound,
        "bounds": layout.bounds, "objects": statics, "parts": parts, "slots": slots,
        "kit_tray": tray.map(|k| json!({ "name": k.name, "x": tray_at.map_or(k.x, |t| t.0),
            "y": tray_at.map_or(k.y, |t| t.1), "hx": k.hx, "hy": k.hy,
            "rests_on": p.tray_rests_on, "held": p.tray_held })),
        "robot": robot_at.map(|(x, y)| json!({ "x": x, "y": y, "at": p.robot_at, "action": p.action,
            "held": p.held })),
    })
}

/// The robot at the object its action addresses; a kit (not an object of the layout) or the
/// kit tray is where the tray rests; the robot's base when it has no action yet.
fn robot_position(layout: &Layout, c: &CellRecord, rest: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let base = layout.first_of("robot").map(|r| (r.x, r.y));
    let Some(target) = c.progress.robot_at.as_deref() else {
        return base;
    };
    let is_tray = layout.object(target).is_some_and(|o| o.class == "kit-tray");
    if is_tray || !layout.knows(target) {
        return rest.or(base);
    }
    if layout.object(target).is_some_and(|o| o.class == "robot") {
        return base;
    }
    layout.object(target).map(|o| (o.x, o.y)).or(base)
}

/// The slots of the design the cell builds, around the tray.
fn slots_at(layout: &Layout, c: &CellRecord, tray_at: Option<(f64, f64)>) -> Vec<SlotNow> {
    let design = c
        .status
        .as_ref()
        .map(|s| s.kit_design.clone())
        .filter(|d| !d.is_empty())
        .or_else(|| layout.designs.keys().next().cloned());
    let (Some(d), Some((tx, ty))) = (design, tray_at) else {
        return Vec::new();
    };
    layout
        .designs
        .get(&d)
        .into_iter()
        .flatten()
        .map(|s| SlotNow {
            slot: s.slot.clone(),
            sku: s.sku.clone(),
            x: tx + s.dx,
            y: ty + s.dy,
            part: None,
            issue: "",
        })
        .collect()
}

/// Slots filled: by the last kit's check when it is the kit drawn, else each placed part in
/// the first empty slot of its SKU.
fn fill_slots(slots: &mut [SlotNow], layout: &Layout, c: &CellRecord) {
    let p = &c.progress;
    let checked = c
        .last_kit
        .as_ref()
        .filter(|k| Some((k.order_id.clone(), k.kit_index)) == p.kit);
    if let Some(k) = checked {
        for s in slots.iter_mut() {
            if let Some(q) = k.slots.iter().find(|q| q.slot == s.slot) {
                s.part = (!q.part.is_empty()).then(|| q.part.clone());
                s.issue = issue_name(q.issue());
            }
        }
        return;
    }
    for part in &p.placed {
        let sku = layout.object(part).and_then(|o| o.sku.clone());
        let slot = slots
            .iter_mut()
            .find(|s| s.part.is_none() && sku.as_deref().is_none_or(|k| k == s.sku));
        if let Some(s) = slot {
            s.part = Some(part.clone());
        }
    }
}

fn part_now(
    o: &Footprint,
    slots: &[SlotNow],
    p: &crate::model::KitProgress,
    robot: Option<(f64, f64)>,
) -> PartNow {
    let (x, y, place) = if let Some(s) = slots.iter().find(|s| s.part.as_deref() == Some(&o.name)) {
        (s.x, s.y, "in-kit")
    } else if p.held.as_deref() == Some(&o.name) {
        let (x, y) = robot.unwrap_or((o.x, o.y));
        (x, y, "held")
    } else if p.set_aside.contains(&o.name) {
        (o.x, o.y, "set-aside")
    } else {
        (o.x, o.y, "start")
    };
    PartNow {
        name: o.name.clone(),
        sku: o.sku.clone(),
        x,
        y,
        hx: o.hx,
        hy: o.hy,
        place,
    }
}

/// One kit row of the orders table.
#[derive(Debug, Serialize)]
struct KitRow {
    order_id: String,
    kit_index: u32,
    design: String,
    priority: &'static str,
    state: &'static str,
    cell: String,
    attempts: usize,
    submitted_ms: i64,
    started_ms: Option<i64>,
    finished_ms: Option<i64>,
    due_ms: i64,
    /// How late, ms: finished (or now, if open) minus due; `None` without a due time or
    /// while not late.
    late_ms: Option<i64>,
    reason: String,
    missing: BTreeMap<String, u32>,
    /// 1-based place among the kits waiting, for queued and assigned kits.
    queue_position: Option<usize>,
}

fn kit_phase(p: msg::KitPhase) -> &'static str {
    match p {
        msg::KitPhase::Unspecified => "?",
        msg::KitPhase::Queued => "queued",
        msg::KitPhase::Assigned => "assigned",
        msg::KitPhase::Building => "building",
        msg::KitPhase::Built => "built",
        msg::KitPhase::Failed => "failed",
        msg::KitPhase::Cancelled => "cancelled",
        msg::KitPhase::Blocked => "blocked",
    }
}

fn orders_page(v: &FleetView, ask: &Ask, now_ms: i64) -> Value {
    let Some(listing) = &v.orders else {
        return json!({ "kind": "orders", "answered": false, "designs": v.known_designs() });
    };
    let mut rows: Vec<KitRow> = Vec::new();
    for o in &listing.orders {
        let order = o.order.clone().unwrap_or_default();
        for k in &o.kits {
            rows.push(kit_row(v, &order, k, now_ms));
        }
    }
    queue_positions(&mut rows);
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &rows {
        *counts.entry(r.state).or_default() += 1;
    }
    let state = ask
        .state
        .as_deref()
        .filter(|s| !s.is_empty() && *s != "all");
    let shown: Vec<KitRow> = rows
        .into_iter()
        .filter(|r| state.is_none_or(|s| r.state == s))
        .collect();
    let (rows, paging) = page_of(shown, ask);
    json!({ "kind": "orders", "answered": true, "listed_at_ms": v.orders_at_ms,
            "orders": listing.orders.len(), "counts": counts, "paging": paging, "rows": rows,
            "designs": v.known_designs() })
}

fn kit_row(v: &FleetView, order: &msg::KitOrder, k: &msg::KitState, now_ms: i64) -> KitRow {
    let times = v
        .kit_times
        .get(&(k.order_id.clone(), k.kit_index))
        .copied()
        .unwrap_or_default();
    let ended = is_final(k.phase());
    let late_ms = (order.due_at_ms > 0)
        .then(|| times.finished_ms.filter(|_| ended).unwrap_or(now_ms) - order.due_at_ms)
        .filter(|late| *late > 0);
    KitRow {
        order_id: k.order_id.clone(),
        kit_index: k.kit_index,
        design: if k.kit_design.is_empty() {
            order.kit_design.clone()
        } else {
            k.kit_design.clone()
        },
        priority: if order.priority() == msg::Priority::High {
            "high"
        } else {
            "normal"
        },
        state: kit_phase(k.phase()),
        cell: k.cell.clone(),
        attempts: k.attempts.len() + usize::from(!ended && !k.cell.is_empty()),
        submitted_ms: order.submitted_at_ms,
        started_ms: times.started_ms,
        finished_ms: times.finished_ms.filter(|_| ended),
        due_ms: order.due_at_ms,
        late_ms,
        reason: k.reason.clone(),
        missing: k.missing.clone(),
        queue_position: None,
    }
}

/// Queued kits in the order the orchestrator takes them: high priority first, then by
/// submission (order, then kit); assigned kits likewise, per cell.
fn queue_positions(rows: &mut [KitRow]) {
    let key = |r: &KitRow| {
        (
            r.priority != "high",
            r.submitted_ms,
            r.order_id.parse::<u64>().unwrap_or(u64::MAX),
            r.order_id.clone(),
            r.kit_index,
        )
    };
    let mut waiting: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].state == "queued" || rows[i].state == "assigned")
        .collect();
    waiting.sort_by_key(|&i| {
        (
            rows[i].state != "queued",
            rows[i].cell.clone(),
            key(&rows[i]),
        )
    });
    let mut place: BTreeMap<(bool, String), usize> = BTreeMap::new();
    for i in waiting {
        let group = (rows[i].state == "queued", rows[i].cell.clone());
        let n = place.entry(group).or_default();
        *n += 1;
        rows[i].queue_position = Some(*n);
    }
}

fn skills_page(v: &FleetView, ask: &Ask) -> Value {
    let skills: Vec<Value> = v
        .skills
        .iter()
        .map(|(name, versions)| {
            let list: Vec<Value> = versions
                .values()
                .rev()
                .map(|s| {
                    let d = &s.doc;
                    json!({ "version": d.version, "content_hash": d.content_hash, "origin": d.origin,
                            "pushed_at_ms": d.pushed_at_ms, "signer": d.signer, "lines": d.xml.lines().count() })
                })
                .collect();
            let cells: BTreeMap<&String, Value> = v
                .cells
                .iter()
                .map(|(cell, c)| {
                    let version = c.status.as_ref().and_then(|s| s.skill_versions.get(name)).copied();
                    let ack = v.acks.get(&(cell.clone(), name.clone())).map(|a| a.applied_at_ms);
                    (cell, json!({ "version": version, "acked_at_ms": ack }))
                })
                .collect();
            json!({ "name": name, "versions": list, "cells": cells })
        })
        .collect();
    let diff = ask.skill.as_deref().and_then(|name| {
        let versions = v.skills.get(name)?;
        let to = ask.to.or_else(|| versions.keys().next_back().copied())?;
        let from = ask.from.unwrap_or(to.saturating_sub(1));
        let text = |n: u64| versions.get(&n).map_or("", |s| s.doc.xml.as_str());
        Some(json!({ "skill": name, "from": from, "to": to,
                     "lines": crate::diff::lines(text(from), text(to)) }))
    });
    json!({ "kind": "skills", "skills": skills, "diff": diff })
}

fn events_page(v: &FleetView, ask: &Ask) -> Value {
    let q = ask.q.as_deref().unwrap_or_default().to_lowercase();
    let cell = ask.cell.as_deref().filter(|c| !c.is_empty());
    let phase = ask
        .state
        .as_deref()
        .filter(|p| !p.is_empty() && *p != "all");
    let wanted = |e: &EventRecord| {
        cell.is_none_or(|c| e.cell == c)
            && phase.is_none_or(|p| e.phase == p)
            && (!ask.problems || !e.highlight.is_empty())
            && (q.is_empty() || event_text(e).contains(&q))
    };
    let size = ask.size.unwrap_or(EVENTS_SHOWN).clamp(1, MAX_PAGE_SIZE);
    let events: Vec<&EventRecord> = v
        .events
        .iter()
        .rev()
        .map(|e| e.as_ref())
        .filter(|e| wanted(e))
        .take(size)
        .collect();
    json!({ "kind": "events", "kept": v.events.len(), "dropped": v.dropped_events,
            "cells": v.cells.keys().collect::<Vec<_>>(), "events": events })
}

fn event_text(e: &EventRecord) -> String {
    format!(
        "{} {} {} {} {}",
        e.action,
        e.args.join(" "),
        e.failure,
        e.order_id,
        e.failed_predicates.join(" ")
    )
    .to_lowercase()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Input;

    fn kit(order: &str, index: u32, phase: msg::KitPhase, cell: &str) -> msg::KitState {
        msg::KitState {
            order_id: order.into(),
            kit_index: index,
            phase: phase as i32,
            cell: cell.into(),
            ..Default::default()
        }
    }

    #[test]
    fn ten_thousand_kits_come_one_page_at_a_time_with_queue_places() {
        let mut v = FleetView::new("f");
        let kits: Vec<msg::KitState> = (0..10_000)
            .map(|i| kit("1", i, msg::KitPhase::Queued, ""))
            .collect();
        v.apply(
            Input::Orders(msg::OrderListing {
                orders: vec![msg::OrderSummary {
                    order: Some(msg::KitOrder {
                        order_id: "1".into(),
                        ..Default::default()
                    }),
                    kits,
                }],
                error: String::new(),
            }),
            5,
        );
        let ask = Ask {
            view: "orders".into(),
            page: 3,
            ..Ask::default()
        };
        let out = view(&v, &ask, 10);
        let rows = out["view"]["rows"].as_array().expect("rows");
        assert_eq!(rows.len(), PAGE_SIZE);
        assert_eq!(rows[0]["queue_position"], 3 * PAGE_SIZE + 1);
        assert_eq!(out["view"]["paging"]["pages"], 10_000 / PAGE_SIZE);
    }

    /// 100 cells with full event logs and 10,000 kits: each page's snapshot stays far under
    /// a frame, so ten a second per page is affordable.
    #[test]
    fn a_hundred_cells_and_ten_thousand_kits_snapshot_within_a_frame() {
        let mut v = FleetView::new("f");
        for c in 0..100 {
            let cell = format!("cell-{c}");
            v.apply(
                Input::Status(msg::CellStatus {
                    cell: cell.clone(),
                    state: msg::CellState::Building as i32,
                    ..Default::default()
                }),
                1,
            );
            for step in 0..crate::model::CELL_EVENTS as u32 {
                let e = msg::BuildKitEvent {
                    cell: cell.clone(),
                    order_id: "1".into(),
                    step_index: step,
                    action: "take-part".into(),
                    args: vec!["robot_1".into(), "part_a_1".into()],
                    phase: msg::EventPhase::Done as i32,
                    ..Default::default()
                };
                v.apply(Input::Event(e), 1);
            }
        }
        let kits = (0..10_000)
            .map(|i| {
                kit(
                    "1",
                    i,
                    msg::KitPhase::Building,
                    &format!("cell-{}", i % 100),
                )
            })
            .collect();
        v.apply(
            Input::Orders(msg::OrderListing {
                orders: vec![msg::OrderSummary {
                    order: Some(msg::KitOrder::default()),
                    kits,
                }],
                error: String::new(),
            }),
            2,
        );
        for page in ["fleet", "orders", "events", "cell"] {
            let ask = Ask {
                view: page.into(),
                cell: Some("cell-7".into()),
                ..Ask::default()
            };
            let started = std::time::Instant::now();
            let json = view(&v, &ask, 3).to_string();
            let took = started.elapsed();
            println!("{page}: {} bytes in {took:?}", json.len());
            assert!(took < crate::FRAME, "{page} took {took:?}");
        }
    }

    #[test]
    fn cells_are_listed_as_people_count_and_a_quarantine_shows() {
        let mut v = FleetView::new("f");
        for c in ["cell-10", "cell-2", "cell-1"] {
            v.apply(
                Input::Alive {
                    cell: c.into(),
                    alive: true,
                },
                1,
            );
        }
        v.apply(
            Input::Health(msg::CellHealthListing {
                cells: vec![msg::CellHealth {
                    cell: "cell-2".into(),
                    alive: true,
                    breaker: msg::CellBreaker::Open as i32,
                    consecutive_failures: 2,
                    quarantined_until_ms: 99,
                }],
                error: String::new(),
            }),
            2,
        );
        let out = view(&v, &Ask::default(), 3);
        let rows = &out["view"]["rows"];
        let names: Vec<&str> = (0..3).filter_map(|i| rows[i]["cell"].as_str()).collect();
        assert_eq!(names, ["cell-1", "cell-2", "cell-10"]);
        assert_eq!(rows[1]["health"], "quarantined");
        assert_eq!(rows[1]["quarantined_until_ms"], 99);
        assert_eq!(out["view"]["totals"]["quarantined"], 1);
    }

    #[test]
    fn a_lost_cell_row_says_lost() {
        let mut v = FleetView::new("f");
        v.apply(
            Input::Alive {
                cell: "cell-2".into(),
                alive: false,
            },
            7,
        );
        let out = view(&v, &Ask::default(), 8);
        assert_eq!(out["view"]["rows"][0]["liveness"], "lost");
        assert_eq!(out["view"]["totals"]["lost"], 1);
    }
}
