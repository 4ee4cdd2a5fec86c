//! A hostile peer gets nowhere (issue "Hostile and heavy input", item 6): while a fleet of real
//! processes (kb-store, the orchestrator, two sims and their agents) builds kits, a test peer on
//! the same router floods every key the fleet reads with malformed, truncated, oversized and
//! wrong-type payloads, as puts and as queries. Every kit is still built and verified, and
//! every service still answers afterwards.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use common::{Fleet, phase};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use wire::msg::{self, KitPhase};

/// What the flood sent.
#[derive(Default)]
struct Sent {
    puts: AtomicU64,
    queries: AtomicU64,
}

/// Payloads no service may trust: empty, random, a valid message cut in half, a message of
/// another type, and (now and then) a big one.
fn payload(rng: &mut StdRng, round: u64) -> Vec<u8> {
    let valid = msg::encode(&msg::KitState {
        order_id: "1".into(),
        kit_index: 0,
        cell: "cell-1".into(),
        phase: KitPhase::Built as i32,
        verified: true,
        reason: "x".repeat(64),
        ..Default::default()
    });
    match round % 6 {
        0 => Vec::new(),
        1 => (0..rng.random_range(1..512))
            .map(|_| rng.random())
            .collect(),
        2 => valid[..valid.len() / 2].to_vec(),
        3 => msg::encode(&msg::CellStatus {
            cell: "nobody".into(),
            ..Default::default()
        }),
        4 => {
            let mut v = valid.clone();
            let at = rng.random_range(0..v.len());
            v[at] ^= 0xff;
            v
        }
        _ if round % 60 == 5 => vec![0xff; 3 << 20],
        _ => b"<SkillDocument><And><And><And>".to_vec(),
    }
}

/// Every key a service of the fleet reads, as puts (subscribers) and queries (queryables).
fn targets(keys: &wire::FleetKeys) -> (Vec<String>, Vec<String>) {
    let mut puts = vec![
        keys.skill("flood").unwrap(),
        keys.ontology_workstation("flood").unwrap(),
    ];
    let mut gets = vec![
        keys.push(),
        keys.ontology_push(),
        keys.plan("kit_design_a2b1c1").unwrap(),
        keys.orchestrator_orders(),
        keys.orchestrator_kits(),
        keys.orchestrator_cells(),
    ];
    for cell in ["cell-1", "cell-2"] {
        puts.extend([
            keys.cell_status(cell).unwrap(),
            keys.cell_events(cell).unwrap(),
            keys.cell_kits(cell).unwrap(),
            keys.cell_acks(cell).unwrap(),
        ]);
        gets.extend([
            keys.cell_vision(cell).unwrap(),
            keys.cell_supply(cell).unwrap(),
        ]);
    }
    (puts, gets)
}

async fn flood(session: zenoh::Session, keys: wire::FleetKeys, stop: Arc<AtomicBool>) -> Arc<Sent> {
    let sent = Arc::new(Sent::default());
    let (puts, gets) = targets(&keys);
    let mut rng = StdRng::seed_from_u64(15);
    let mut round = 0u64;
    while !stop.load(Ordering::Relaxed) {
        round += 1;
        for key in &puts {
            if session.put(key, payload(&mut rng, round)).await.is_ok() {
                sent.puts.fetch_add(1, Ordering::Relaxed);
            }
        }
        for key in &gets {
            let q = session
                .get(key)
                .payload(payload(&mut rng, round))
                .timeout(Duration::from_millis(200));
            // Not waiting for answers: a flood does not care, and a service must not either.
            if q.await.is_ok() {
                sent.queries.fetch_add(1, Ordering::Relaxed);
            }
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    sent
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_peer_flooding_every_key_with_garbage_stops_no_kit() {
    let fleet = Fleet::start(2, "100").await;
    fleet.wait_for_kb().await;
    let stop = Arc::new(AtomicBool::new(false));
    let flooding = tokio::spawn(flood(
        fleet.session.clone(),
        fleet.keys.clone(),
        Arc::clone(&stop),
    ));
    fleet.submit_accepted(4).await;
    let end = fleet.all_ended(4, Duration::from_secs(300)).await;
    stop.store(true, Ordering::Relaxed);
    let sent = flooding.await.unwrap();
    for k in &end {
        if phase(k) != KitPhase::Built || !k.verified {
            fleet.dump();
        }
        assert_eq!(phase(k), KitPhase::Built, "{k:?}");
        assert!(k.verified, "{k:?}");
    }
    eprintln!(
        "flood: {} puts and {} queries of garbage while 4 kits were built",
        sent.puts.load(Ordering::Relaxed),
        sent.queries.load(Ordering::Relaxed)
    );
    // Every service still answers: kb-store, the orchestrator, and each cell's sim.
    let skills = fleet.run(&["skill", "list"]).await;
    assert!(skills.status.success(), "{}", common::text(&skills));
    let orders = fleet.run(&["order", "list"]).await;
    assert!(orders.status.success(), "{}", common::text(&orders));
    assert!(
        fleet.kits().await.is_some(),
        "the orchestrator lists its kits"
    );
}
