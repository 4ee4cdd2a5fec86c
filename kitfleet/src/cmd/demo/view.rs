//! What the demo shows, fed only by Zenoh: a progress bar per cell from `cells/*/kits`,
//! `cells/*/events` and the cells' liveliness, and the tallies of the summary table.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use tokio::task::JoinHandle;
use wire::msg::{self, BuildKitEvent, EventPhase, KitPhase, KitState};
use wire::{FleetKey, FleetKeys};
use zenoh::sample::SampleKind;

/// What one cell did, as the fleet saw it.
#[derive(Debug, Clone, Default)]
pub struct CellTally {
    /// Kits built and verified.
    pub built: u32,
    /// Kits reported blocked or failed.
    pub not_built: u32,
    /// Actions whose preconditions and effects verified.
    pub actions_verified: u32,
    /// Recoveries made.
    pub recoveries: u32,
    /// Whether its liveliness token went away.
    pub lost: bool,
    /// The kit it is building, if any.
    pub building: Option<(String, u32)>,
}

/// Everything seen so far.
#[derive(Debug, Default)]
pub struct Seen {
    /// Per cell.
    pub cells: BTreeMap<String, CellTally>,
    /// (order, kit) → the cells that reported building it.
    pub builders: BTreeMap<(String, u32), BTreeSet<String>>,
    /// (order, kit) → the actions verified while building it.
    pub actions: BTreeMap<(String, u32), BTreeSet<String>>,
    /// Kits reported built, verified.
    pub done: BTreeSet<(String, u32)>,
    /// Skill-applied acknowledgements: (cell, skill) → version.
    pub acks: BTreeMap<(String, String), u64>,
    /// Recoveries by their cause, as the cells' events report them.
    pub causes: BTreeMap<String, u32>,
    /// Cells whose status says FAULTED, with the controller's StateDescription.
    pub faults: BTreeMap<String, String>,
}

/// The live view: progress bars and the tallies behind them.
pub struct View {
    /// What was seen.
    pub seen: Arc<Mutex<Seen>>,
    bars: BTreeMap<String, ProgressBar>,
    total: ProgressBar,
    tasks: Vec<JoinHandle<()>>,
}

impl Drop for View {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

pub fn lock(seen: &Mutex<Seen>) -> std::sync::MutexGuard<'_, Seen> {
    // A panic while holding it leaves counters, never a broken invariant.
    seen.lock().unwrap_or_else(|e| e.into_inner())
}

impl View {
    /// Subscribe on `session` and draw a bar for each of `cells` and one for all `kits`.
    pub async fn start(
        session: &zenoh::Session,
        keys: &FleetKeys,
        cells: &[String],
        kits: u64,
    ) -> anyhow::Result<View> {
        let multi = MultiProgress::new();
        let style = ProgressStyle::with_template("{prefix:>8} {spinner} {msg}")
            .expect("the template is valid");
        let bars: BTreeMap<String, ProgressBar> = cells
            .iter()
            .map(|c| {
                let bar = multi.add(ProgressBar::new_spinner().with_style(style.clone()));
                bar.set_prefix(c.clone());
                bar.set_message("idle");
                (c.clone(), bar)
            })
            .collect();
        let total = multi.add(
            ProgressBar::new(kits).with_style(
                ProgressStyle::with_template("{prefix:>8} [{bar:40}] {pos}/{len} kits  {msg}")
                    .expect("the template is valid")
                    .progress_chars("=> "),
            ),
        );
        total.set_prefix("fleet");
        let seen = Arc::new(Mutex::new(Seen::default()));
        let mut view = View {
            seen,
            bars,
            total,
            tasks: Vec::new(),
        };
        view.follow(session, keys).await?;
        Ok(view)
    }

    async fn follow(&mut self, session: &zenoh::Session, keys: &FleetKeys) -> anyhow::Result<()> {
        let kits = session
            .declare_subscriber(keys.cells_kits())
            .await
            .map_err(|e| anyhow::anyhow!("subscribing to cells/*/kits: {e}"))?;
        let events = session
            .declare_subscriber(keys.cells_events())
            .await
            .map_err(|e| anyhow::anyhow!("subscribing to cells/*/events: {e}"))?;
        let acks = session
            .declare_subscriber(keys.cells_acks())
            .await
            .map_err(|e| anyhow::anyhow!("subscribing to cells/*/acks: {e}"))?;
        let statuses = session
            .declare_subscriber(keys.cells_status())
            .await
            .map_err(|e| anyhow::anyhow!("subscribing to cells/*/status: {e}"))?;
        let seen = Arc::clone(&self.seen);
        self.tasks.push(tokio::spawn(async move {
            while let Ok(s) = statuses.recv_async().await {
                if let Ok(st) = msg::decode::<msg::CellStatus>(&s.payload().to_bytes())
                    && st.state() == msg::CellState::Faulted
                {
                    let why = st.last_verification.map(|v| v.reason).unwrap_or_default();
                    lock(&seen).faults.insert(st.cell, why);
                }
            }
        }));
        let alive = session
            .liveliness()
            .declare_subscriber(keys.alive_cells())
            .await
            .map_err(|e| anyhow::anyhow!("subscribing to cell liveliness: {e}"))?;
        let (seen, bars, total) = (
            Arc::clone(&self.seen),
            self.bars.clone(),
            self.total.clone(),
        );
        self.tasks.push(tokio::spawn(async move {
            while let Ok(s) = kits.recv_async().await {
                if let Ok(k) = msg::decode::<KitState>(&s.payload().to_bytes()) {
                    on_kit(&seen, &bars, &total, &k);
                }
            }
        }));
        let (seen, bars) = (Arc::clone(&self.seen), self.bars.clone());
        self.tasks.push(tokio::spawn(async move {
            while let Ok(s) = events.recv_async().await {
                if let Ok(e) = msg::decode::<BuildKitEvent>(&s.payload().to_bytes()) {
                    on_event(&seen, &bars, &e);
                }
            }
        }));
        let seen = Arc::clone(&self.seen);
        self.tasks.push(tokio::spawn(async move {
            while let Ok(s) = acks.recv_async().await {
                if let Ok(a) = msg::decode::<msg::SkillApplied>(&s.payload().to_bytes()) {
                    lock(&seen).acks.insert((a.cell, a.skill), a.version);
                }
            }
        }));
        let (seen, bars, keys) = (Arc::clone(&self.seen), self.bars.clone(), keys.clone());
        self.tasks.push(tokio::spawn(async move {
            while let Ok(s) = alive.recv_async().await {
                let Ok(FleetKey::AliveCell(cell)) = keys.parse(s.key_expr().as_str()) else {
                    continue;
                };
                if s.kind() == SampleKind::Delete {
                    lock(&seen).cells.entry(cell.clone()).or_default().lost = true;
                    if let Some(bar) = bars.get(&cell) {
                        bar.finish_with_message("LOST (liveliness token gone)");
                    }
                }
            }
        }));
        Ok(())
    }

    /// A line above the bars.
    pub fn say(&self, line: &str) {
        // Bars are hidden when stderr is not a terminal, and their println with them.
        if self.total.is_hidden() {
            println!("{line}");
        } else {
            self.total.println(line);
        }
    }

    /// Kits built and verified so far.
    pub fn done(&self) -> usize {
        lock(&self.seen).done.len()
    }

    /// The cells building a kit right now, with the kit.
    pub fn building(&self) -> Vec<(String, (String, u32))> {
        lock(&self.seen)
            .cells
            .iter()
            .filter(|(_, t)| !t.lost)
            .filter_map(|(c, t)| Some((c.clone(), t.building.clone()?)))
            .collect()
    }

    /// Stop drawing.
    pub fn finish(&self) {
        for bar in self.bars.values() {
            if !bar.is_finished() {
                bar.finish();
            }
        }
        self.total.finish();
    }
}

fn on_kit(
    seen: &Mutex<Seen>,
    bars: &BTreeMap<String, ProgressBar>,
    total: &ProgressBar,
    k: &KitState,
) {
    let mut seen = lock(seen);
    let kit = (k.order_id.clone(), k.kit_index);
    let phase = KitPhase::try_from(k.phase).unwrap_or(KitPhase::Unspecified);
    let bar = bars.get(&k.cell);
    let done_before = seen.done.len();
    let tally = seen.cells.entry(k.cell.clone()).or_default();
    match phase {
        KitPhase::Building => {
            tally.building = Some(kit.clone());
            if let Some(bar) = bar {
                bar.set_message(format!(
                    "order {} kit {}: {}",
                    k.order_id, k.kit_index, k.current_action
                ));
                bar.tick();
            }
            seen.builders.entry(kit).or_default().insert(k.cell.clone());
        }
        KitPhase::Built | KitPhase::Blocked | KitPhase::Failed => {
            if tally.building.as_ref() == Some(&kit) {
                tally.building = None;
            }
            let first = !seen.done.contains(&kit);
            let tally = seen.cells.entry(k.cell.clone()).or_default();
            if phase == KitPhase::Built && k.verified {
                if first {
                    tally.built += 1;
                    tally.recoveries += k.recoveries;
                }
                seen.done.insert(kit);
            } else {
                tally.not_built += 1;
            }
            let line = match phase {
                KitPhase::Built => format!("built order {} kit {}", k.order_id, k.kit_index),
                KitPhase::Blocked => format!("blocked: {}", k.reason),
                _ => format!("failed: {}", k.reason),
            };
            if let Some(bar) = bar {
                bar.set_message(line);
            }
        }
        _ => {}
    }
    let done = seen.done.len();
    if done != done_before {
        total.set_position(done as u64);
    }
}

fn on_event(seen: &Mutex<Seen>, bars: &BTreeMap<String, ProgressBar>, e: &BuildKitEvent) {
    // A rebind is late binding at work, not a recovery (the proto says none is counted).
    let rebind = EventPhase::try_from(e.phase) == Ok(EventPhase::Rebind);
    if let Some(r) = e.recovery.as_ref().filter(|r| r.cause != 0 && !rebind) {
        let cause = r.cause().label();
        *lock(seen).causes.entry(cause.to_string()).or_insert(0) += 1;
    }
    if EventPhase::try_from(e.phase) != Ok(EventPhase::Done) {
        return;
    }
    let mut seen = lock(seen);
    seen.cells
        .entry(e.cell.clone())
        .or_default()
        .actions_verified += 1;
    seen.actions
        .entry((e.order_id.clone(), e.kit_index))
        .or_default()
        .insert(e.action.clone());
    if let Some(bar) = bars.get(&e.cell) {
        bar.set_message(format!(
            "order {} kit {}: {} verified",
            e.order_id, e.kit_index, e.action
        ));
    }
}
