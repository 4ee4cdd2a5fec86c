//! The fleet as separate processes of the real `kitfleet` binary on one host: kb-store (the
//! Zenoh router), the orchestrator, three sim-cells and three cell agents.

mod common;

use std::collections::BTreeSet;
use std::time::Duration;

use common::{Fleet, phase};
use wire::msg::{BuildKitEvent, KitPhase, KitState};

/// Each kit built and verified, and recorded completed exactly once in the order store.
async fn every_kit_built_once(fleet: &Fleet, n: usize) -> Vec<wire::msg::KitState> {
    let end = fleet.all_ended(n, Duration::from_secs(300)).await;
    for k in &end {
        if phase(k) != KitPhase::Built || !k.verified {
            fleet.dump();
        }
        assert_eq!(phase(k), KitPhase::Built, "{k:?}");
        assert!(k.verified, "{k:?}");
    }
    let url = format!("sqlite://{}", fleet.orders_db().display());
    let store = orchestrator::store::Store::open(&url).await.unwrap();
    let done = store.completions().await.unwrap();
    let distinct: BTreeSet<_> = done.iter().map(|c| c.kit).collect();
    assert_eq!(done.len(), n, "one completion per kit: {done:?}");
    assert_eq!(distinct.len(), n, "no kit completed twice: {done:?}");
    end
}

/// Twelve kits ordered; one agent SIGKILLed mid-kit: its kit is built elsewhere, every kit
/// completes, verified, and the order store records each exactly once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twelve_kits_over_three_cell_processes_survive_a_killed_agent() {
    let mut fleet = Fleet::start(3, "100").await;
    for _ in 0..3 {
        fleet.submit_accepted(4).await;
    }
    // Killed early in a kit, as soon as its own events say so (at most step 5; checked every
    // 20 ms on what the test's subscribers hold), so that the kill cannot race the kit's end.
    let events = fleet
        .collect::<BuildKitEvent>(fleet.keys.cell_events("cell-2").unwrap())
        .await;
    let states = fleet.collect::<KitState>(fleet.keys.cells_kits()).await;
    // Three minutes: on a loaded 2-core machine the first kit of two concurrent fleets can
    // take a while; a timeout dumps every process's log for the next person.
    let early = tokio::time::timeout(Duration::from_secs(180), async {
        loop {
            let built: BTreeSet<(String, u32)> = states
                .lock()
                .unwrap()
                .iter()
                .filter(|k| phase(k) == KitPhase::Built)
                .map(|k| (k.order_id.clone(), k.kit_index))
                .collect();
            let last = events.lock().unwrap().last().cloned();
            if let Some(e) = last {
                let kit = (e.order_id.clone(), e.kit_index);
                if !built.is_empty() && e.step_index <= 5 && !built.contains(&kit) {
                    break kit;
                }
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    let Ok(victim) = early else {
        fleet.dump();
        let seen: Vec<_> = events
            .lock()
            .unwrap()
            .iter()
            .map(|e| {
                (
                    e.order_id.clone(),
                    e.kit_index,
                    e.step_index,
                    e.action.clone(),
                )
            })
            .collect();
        panic!("cell-2 never seen early in an unbuilt kit; its events: {seen:?}");
    };
    fleet.kill("cell-2");
    let end = every_kit_built_once(&fleet, 12).await;
    let moved = end
        .iter()
        .find(|k| (k.order_id.as_str(), k.kit_index) == (victim.0.as_str(), victim.1))
        .expect("the killed cell's kit is listed");
    assert_ne!(
        moved.cell, "cell-2",
        "the killed cell's kit was built elsewhere"
    );
}

/// The orchestrator SIGKILLed mid-batch and restarted on the same SQLite file: no order lost,
/// no kit built twice, the batch completes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_orchestrator_killed_mid_batch_restarts_and_loses_nothing() {
    let mut fleet = Fleet::start(2, "100").await;
    fleet.submit_accepted(3).await;
    fleet.submit_accepted(3).await;
    fleet
        .wait_until("two kits built", Duration::from_secs(240), async || {
            let ks = fleet.kits().await?;
            (ks.iter().filter(|k| phase(k) == KitPhase::Built).count() >= 2).then_some(())
        })
        .await;
    fleet.kill("orchestrator");
    // The cells go on with the kits they hold while nobody hears them.
    tokio::time::sleep(Duration::from_secs(2)).await;
    fleet.start_orchestrator("orchestrator-2");
    every_kit_built_once(&fleet, 6).await;
}
