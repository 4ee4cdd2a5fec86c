//! `kitfleet watch`: a live table of every cell, fed only by Zenoh subscriptions to
//! `cells/*/status`, `cells/*/events` and `cells/*/kits` (the LAST KIT column, with ARIAC's
//! slot check) and by the cells' liveliness tokens; its header names the kit designs the
//! fleet knows (kb-store's ontology, through an `OntologyFeed`). The HEALTH
//! column is the orchestrator's circuit breaker of each cell (`orchestrator/cells`, asked every
//! second): `healthy`, `quarantined until ...`, or `quarantined (probe)`.

use super::security;
use std::collections::BTreeMap;
use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use clap::Args;
use tokio::sync::watch as latest;
use wire::{FleetKey, FleetKeys, msg};
use zenoh::sample::{Sample, SampleKind};

use super::fleet_args::{FleetArgs, runtime};

/// Arguments of `kitfleet watch`.
#[derive(Args)]
pub struct WatchArgs {
    /// Print the table only when it changes, without clearing the screen (for logs).
    #[arg(long)]
    pub plain: bool,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// What is known of one cell.
#[derive(Default)]
struct Row {
    status: Option<msg::CellStatus>,
    last_event: Option<msg::BuildKitEvent>,
    /// The last kit the cell finished (built, blocked or failed), with its slot check.
    last_kit: Option<msg::KitState>,
    alive: bool,
}

/// Run `kitfleet watch` until interrupted.
pub fn run(args: WatchArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(watch(args))
}

fn state_name(s: msg::CellState) -> &'static str {
    match s {
        msg::CellState::Unspecified => "?",
        msg::CellState::Idle => "idle",
        msg::CellState::Building => "building",
        msg::CellState::Faulted => "FAULTED",
        msg::CellState::Blocked => "BLOCKED",
        msg::CellState::Offline => "offline",
    }
}

fn verification(row: &Row) -> String {
    // A failed event is newer news than the status's summary, which lags by one publication.
    if let Some(e) = &row.last_event {
        match e.phase() {
            msg::EventPhase::Failed => return format!("FAIL {}: {}", e.action, e.failure_reason),
            // Late binding at work, not a failure: the action is verified next.
            msg::EventPhase::Rebind => return format!("rebind {}", e.action),
            _ => {}
        }
    }
    match row
        .status
        .as_ref()
        .and_then(|s| s.last_verification.as_ref())
    {
        Some(v) if v.passed => format!("ok {}", v.action),
        Some(v) => format!("FAIL {}: {}", v.action, v.reason),
        None => "-".into(),
    }
}

fn skills(status: &msg::CellStatus) -> String {
    let versions: Vec<String> = status
        .skill_versions
        .iter()
        .map(|(n, v)| format!("{n}@{v}"))
        .collect();
    let hash = &status.skill_set_hash[..status.skill_set_hash.len().min(8)];
    format!("{hash} {}", versions.join(","))
}

/// A cell's circuit breaker as operators read it; `-` when the orchestrator has not said.
pub fn health_text(health: Option<&msg::CellHealth>) -> String {
    let Some(h) = health else {
        return "-".into();
    };
    match h.breaker() {
        msg::CellBreaker::Open => format!(
            "quarantined until {}",
            orchestrator::breaker::clock(h.quarantined_until_ms)
        ),
        msg::CellBreaker::HalfOpen => "quarantined (probe)".into(),
        msg::CellBreaker::Closed if h.consecutive_failures > 0 => {
            format!("healthy ({} failed)", h.consecutive_failures)
        }
        msg::CellBreaker::Closed => "healthy".into(),
        msg::CellBreaker::Unspecified => "-".into(),
    }
}

/// Each cell's breaker by name, as the orchestrator last answered.
type HealthByCell = Arc<BTreeMap<String, msg::CellHealth>>;

/// Ask `orchestrator/cells` every second in the background; the receiver holds the last answer
/// (empty while no orchestrator answers), so the table never waits on it.
fn follow_health(session: &zenoh::Session, keys: &FleetKeys) -> latest::Receiver<HealthByCell> {
    let (tx, rx) = latest::channel(HealthByCell::default());
    let (session, keys) = (session.clone(), keys.clone());
    tokio::spawn(async move {
        loop {
            let listing =
                orchestrator::client::cells(&session, &keys, Duration::from_secs(1)).await;
            let by_cell = listing
                .map(|l| l.cells.into_iter().map(|c| (c.cell.clone(), c)).collect())
                .unwrap_or_default();
            if tx.send(Arc::new(by_cell)).is_err() {
                return;
            }
            tokio::time::sleep(Duration::from_secs(1)).await;
        }
    });
    rx
}

fn table(rows: &BTreeMap<String, Row>, health: &BTreeMap<String, msg::CellHealth>) -> String {
    let mut out = format!(
        "{:<12} {:<6} {:<30} {:<9} {:<22} {:<28} {:<30} {:<34} SKILLS\n",
        "CELL", "ALIVE", "HEALTH", "STATE", "KIT", "ACTION", "LAST VERIFICATION", "LAST KIT"
    );
    for (cell, row) in rows {
        let breaker = health_text(health.get(cell));
        let alive = if row.alive { "alive" } else { "LOST" };
        let (state, kit, action, skill) = match &row.status {
            Some(s) => (
                state_name(s.state()).to_string(),
                if s.kit_design.is_empty() {
                    "-".to_string()
                } else {
                    format!("{} {}#{}", s.kit_design, s.order_id, s.kit_index)
                },
                if s.current_action.is_empty() {
                    "-".to_string()
                } else {
                    s.current_action.clone()
                },
                skills(s),
            ),
            None => ("?".into(), "-".into(), "-".into(), "-".into()),
        };
        out.push_str(&format!(
            "{cell:<12} {alive:<6} {breaker:<30} {state:<9} {kit:<22} {action:<28} {:<30} {:<34} {skill}\n",
            verification(row),
            last_kit(row.last_kit.as_ref())
        ));
    }
    out
}

fn is_finished(k: &msg::KitState) -> bool {
    matches!(
        k.phase(),
        msg::KitPhase::Built | msg::KitPhase::Blocked | msg::KitPhase::Failed
    )
}

/// The last finished kit and ARIAC's check of its slots: `order#kit built 4/4 ok`, or the
/// first bad slot.
fn last_kit(kit: Option<&msg::KitState>) -> String {
    let Some(k) = kit else {
        return "-".into();
    };
    let ended = match k.phase() {
        msg::KitPhase::Built => "built",
        msg::KitPhase::Blocked => "blocked",
        _ => "FAILED",
    };
    let good = super::order::good_slots(k);
    let bad = k.slots.iter().find(|s| s.issue() != msg::SlotIssue::None);
    let check = match bad {
        _ if k.slots.is_empty() => String::new(),
        None => format!(" {good}/{} ok", k.slots.len()),
        Some(s) => format!(
            " {}: {}",
            short_slot(&s.slot),
            cell_agent::buildkit::issue_name(s.issue())
        ),
    };
    format!("{}#{} {ended}{check}", k.order_id, k.kit_index)
}

/// A design slot by its last two words (NIST's `part_ref_and_pose_kit_a2b1c1_c_1` is `c_1`).
fn short_slot(slot: &str) -> &str {
    let cut = slot.rmatch_indices('_').nth(1).map_or(0, |(i, _)| i + 1);
    &slot[cut..]
}

/// The kit designs of kb-store's ontology, for the header.
fn known_designs(catalog: Option<&kb_client::Catalog>) -> String {
    match catalog {
        None => "- (no answer from kb-store yet)".into(),
        Some(c) if c.designs.is_empty() => "none (push a goal: kitfleet ontology push)".into(),
        Some(c) => c.designs.keys().cloned().collect::<Vec<_>>().join(", "),
    }
}

/// Fold one sample into the rows; true when anything shown may have changed.
fn apply(keys: &FleetKeys, rows: &mut BTreeMap<String, Row>, sample: &Sample) -> bool {
    let Ok(key) = keys.parse(sample.key_expr().as_str()) else {
        return false;
    };
    let Some(cell) = key.cell().map(str::to_string) else {
        return false;
    };
    let row = rows.entry(cell).or_default();
    match key {
        FleetKey::AliveCell(_) => row.alive = sample.kind() == SampleKind::Put,
        FleetKey::CellStatus(_) => match msg::decode_payload(sample.payload()) {
            Ok(s) => row.status = Some(s),
            Err(e) => tracing::warn!("{e}"),
        },
        FleetKey::CellEvents(_) => match msg::decode_payload(sample.payload()) {
            Ok(e) => row.last_event = Some(e),
            Err(e) => tracing::warn!("{e}"),
        },
        FleetKey::CellKits(_) => match msg::decode_payload::<msg::KitState>(sample.payload()) {
            Ok(k) if is_finished(&k) => row.last_kit = Some(k),
            Ok(_) => return false,
            Err(e) => tracing::warn!("{e}"),
        },
        _ => return false,
    }
    true
}

async fn watch(args: WatchArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::monitor()).await?;
    let zerr = |what: String| move |e: zenoh::Error| anyhow::anyhow!("{what}: {e}");
    let status = session
        .declare_subscriber(keys.cells_status())
        .await
        .map_err(zerr(keys.cells_status()))?;
    let events = session
        .declare_subscriber(keys.cells_events())
        .await
        .map_err(zerr(keys.cells_events()))?;
    let kits = session
        .declare_subscriber(keys.cells_kits())
        .await
        .map_err(zerr(keys.cells_kits()))?;
    let alive = session
        .liveliness()
        .declare_subscriber(keys.alive_cells())
        .history(true)
        .await
        .map_err(zerr(keys.alive_cells()))?;
    let feed = kb_client::OntologyFeed::start(&session, &keys).await?;
    let mut catalogs = feed.subscribe();
    let mut health = follow_health(&session, &keys);
    let mut designs = "-".to_string();
    let mut rows: BTreeMap<String, Row> = BTreeMap::new();
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let mut dirty = true;
    loop {
        tokio::select! {
            s = status.recv_async() => if let Ok(s) = s { dirty |= apply(&keys, &mut rows, &s) },
            s = events.recv_async() => if let Ok(s) = s { dirty |= apply(&keys, &mut rows, &s) },
            s = kits.recv_async() => if let Ok(s) = s { dirty |= apply(&keys, &mut rows, &s) },
            s = alive.recv_async() => if let Ok(s) = s { dirty |= apply(&keys, &mut rows, &s) },
            Ok(()) = health.changed() => dirty = true,
            Ok(()) = catalogs.changed() => {
                designs = known_designs(catalogs.borrow_and_update().as_deref());
                dirty = true;
            }
            _ = tick.tick() => {
                if dirty {
                    let text = table(&rows, &health.borrow());
                    let mut out = std::io::stdout().lock();
                    if !args.plain {
                        // Clear the screen and home the cursor.
                        write!(out, "\x1b[2J\x1b[H")?;
                    }
                    write!(
                        out,
                        "fleet {}: {} cell(s); kit designs: {designs}\n{text}",
                        keys.fleet(),
                        rows.len()
                    )?;
                    out.flush()?;
                    dirty = false;
                }
            }
            _ = tokio::signal::ctrl_c() => break,
        }
    }
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn health(breaker: msg::CellBreaker, failures: u32, until_ms: i64) -> msg::CellHealth {
        msg::CellHealth {
            cell: "cell-1".into(),
            alive: true,
            breaker: breaker as i32,
            consecutive_failures: failures,
            quarantined_until_ms: until_ms,
        }
    }

    #[test]
    fn the_health_column_says_quarantined_until_when() {
        let open = health(msg::CellBreaker::Open, 0, ((20 * 60 + 31) * 60 + 5) * 1000);
        assert_eq!(health_text(Some(&open)), "quarantined until 20:31:05 UTC");
        let probe = health(msg::CellBreaker::HalfOpen, 0, 0);
        assert_eq!(health_text(Some(&probe)), "quarantined (probe)");
        let one = health(msg::CellBreaker::Closed, 1, 0);
        assert_eq!(health_text(Some(&one)), "healthy (1 failed)");
        assert_eq!(health_text(None), "-");
    }

    #[test]
    fn the_last_kit_column_names_the_first_bad_slot() {
        assert_eq!(short_slot("part_ref_and_pose_kit_a2b1c1_c_1"), "c_1");
        let slot = |issue: msg::SlotIssue| msg::SlotQuality {
            slot: "part_ref_and_pose_kit_a2b1c1_c_1".into(),
            issue: issue as i32,
            ..Default::default()
        };
        let mut k = msg::KitState {
            order_id: "3".into(),
            kit_index: 1,
            phase: msg::KitPhase::Built as i32,
            slots: vec![slot(msg::SlotIssue::None), slot(msg::SlotIssue::None)],
            ..Default::default()
        };
        assert_eq!(last_kit(Some(&k)), "3#1 built 2/2 ok");
        k.phase = msg::KitPhase::Failed as i32;
        k.slots[1] = slot(msg::SlotIssue::FaultyPart);
        assert_eq!(last_kit(Some(&k)), "3#1 FAILED c_1: faulty part");
    }
}
