//! A skill rolled out to a working fleet of real processes: three agents, each on its own
//! sim-cell, build kits; `kitfleet skill push` of the paper's `inspect-part` mid-run reports
//! every cell's acknowledgement; kits started after a cell applied it plan, run and verify
//! `inspect-part`; no action is interrupted by the swap; every kit is built and verified.

mod common;

use std::collections::BTreeMap;
use std::time::Duration;

use common::{Fleet, path, phase};
use wire::msg::{self, BuildKitEvent, EventPhase, KitPhase};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inspect_part_pushed_mid_run_reaches_every_cell_and_its_next_kits() {
    let fleet = Fleet::start(3, "100").await;
    let events = fleet
        .collect::<BuildKitEvent>(fleet.keys.cells_events())
        .await;
    let acks = fleet
        .collect::<msg::SkillApplied>(fleet.keys.cells_acks())
        .await;

    // Half the kits before the push and half after it, so every cell has kits to start once it
    // applied the skill however the first half happened to be spread.
    for _ in 0..2 {
        fleet.submit_accepted(3).await;
    }
    fleet
        .wait_until("three kits built", Duration::from_secs(240), async || {
            let ks = fleet.kits().await?;
            (ks.iter().filter(|k| phase(k) == KitPhase::Built).count() >= 3).then_some(())
        })
        .await;
    let doc = ontology::skill::shipped_dir().join("extra/inspect-part.xml");
    let stdout = fleet.run_ok(&["skill", "push", &path(&doc), "--wait", "30"]);
    for cell in ["cell-1", "cell-2", "cell-3"] {
        assert!(
            stdout.contains(&format!("{cell}: applied inspect-part v1")),
            "{cell} acknowledged:\n{stdout}"
        );
    }

    for _ in 0..2 {
        fleet.submit_accepted(3).await;
    }
    let end = fleet.all_ended(12, Duration::from_secs(300)).await;
    for k in &end {
        assert_eq!(phase(k), KitPhase::Built, "{k:?}");
        assert!(k.verified, "{k:?}");
    }
    // The last events can trail the final kit report: wait until every action seen has ended.
    let deadline = std::time::Instant::now() + common::WAIT;
    while !unended(&events.lock().unwrap()).is_empty() && std::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let events = events.lock().unwrap().clone();
    let open = unended(&events);
    assert!(open.is_empty(), "actions started and never ended: {open:?}");
    // When each cell applied inspect-part (its last ack of it).
    let acks: BTreeMap<String, i64> = acks
        .lock()
        .unwrap()
        .iter()
        .filter(|a| a.skill == "inspect-part")
        .map(|a| (a.cell.clone(), a.applied_at_ms))
        .collect();

    // No action interrupted: every action that started ended, under one skill set.
    for (key, es) in &actions(&events) {
        let hashes: std::collections::BTreeSet<_> =
            es.iter().map(|e| e.skill_set_hash.as_str()).collect();
        assert_eq!(hashes.len(), 1, "action {key:?} ran under two skill sets");
    }

    // Kits a cell started after applying the skill use it.
    let mut kits: BTreeMap<(String, String, u32), Vec<&BuildKitEvent>> = BTreeMap::new();
    for e in &events {
        kits.entry((e.cell.clone(), e.order_id.clone(), e.kit_index))
            .or_default()
            .push(e);
    }
    let mut after_per_cell: BTreeMap<String, u32> = BTreeMap::new();
    for ((cell, order, kit), es) in &kits {
        let applied = acks[cell];
        let first = es.iter().map(|e| e.at_ms).min().unwrap();
        if first <= applied {
            continue;
        }
        *after_per_cell.entry(cell.clone()).or_default() += 1;
        let inspected = es.iter().any(|e| {
            e.action == "inspect-part" && EventPhase::try_from(e.phase) == Ok(EventPhase::Done)
        });
        assert!(
            inspected,
            "{cell} started order {order} kit {kit} after applying inspect-part, yet never ran it"
        );
    }
    for cell in ["cell-1", "cell-2", "cell-3"] {
        assert!(
            after_per_cell.get(cell).is_some_and(|n| *n > 0),
            "{cell} built a kit after applying the push: {after_per_cell:?}\nkits: {end:?}"
        );
    }
}

/// (cell, order, kit, step) of an action's events.
type ActionKey = (String, String, u32, u32);

/// Each action's events.
fn actions(events: &[BuildKitEvent]) -> BTreeMap<ActionKey, Vec<&BuildKitEvent>> {
    let mut actions: BTreeMap<ActionKey, Vec<&BuildKitEvent>> = BTreeMap::new();
    for e in events {
        let key = (
            e.cell.clone(),
            e.order_id.clone(),
            e.kit_index,
            e.step_index,
        );
        actions.entry(key).or_default().push(e);
    }
    actions
}

/// The actions that started and have not (yet) ended.
fn unended(events: &[BuildKitEvent]) -> Vec<ActionKey> {
    actions(events)
        .into_iter()
        .filter(|(_, es)| {
            !es.iter().any(|e| {
                matches!(
                    EventPhase::try_from(e.phase),
                    Ok(EventPhase::Done | EventPhase::Failed)
                )
            })
        })
        .map(|(key, _)| key)
        .collect()
}
