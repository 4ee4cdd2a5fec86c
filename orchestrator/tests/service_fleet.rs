//! The orchestrator on real Zenoh (peers on loopback) with real SQL stores, with the cells of the
//! [`fleet`] harness: what only the whole service shows (refusals reaching a client, a cell lost
//! by its liveliness token and its late report reconciled in the store, restarts, the client on
//! the service's own session, request ids). The protocol's rules themselves (priority,
//! capability, faults, blocked kits) are plain-function tests in `dispatch.rs` and `assign.rs`.
//! Timeouts are generous and only guard against hangs; nothing asserts how fast anything is.

mod fleet;

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use fleet::*;
use orchestrator::KitState;
use test_peers::postgres::PgServer;
use wire::msg;

// -------------------------------------------------------------------------------------------

#[test]
fn a2b1c1_from_the_goal_workstation() {
    let d = a2b1c1();
    assert_eq!(d.name, "kit_design_a2b1c1");
    assert_eq!(d.tray_sku, TRAY);
    assert_eq!(d.parts, [PART_A, PART_A, PART_B, PART_C]);
    let shipped: BTreeSet<String> = shipped_skills().into_iter().collect();
    for s in &d.skills {
        assert!(shipped.contains(s), "{s} is not a shipped action");
    }
    assert!(!d.skills.contains("inspect-part"));
    let places = d.plan.iter().filter(|s| s.action == "place-part").count();
    assert_eq!(places, 4);
    assert!(d.nominal_secs() > 0.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn submissions_are_refused_with_a_reason() {
    let fleet = Fleet::sqlite("svc-refuse").await;
    let orch = fleet.start(vec![a2b1c1(), a2b1d1()]).await;
    let why = fleet.refused("kit_design_nope", 1).await;
    assert!(why.contains("unknown kit design"), "{why}");
    assert!(
        why.contains("kit_design_a2b1c1") && why.contains("kit_design_a2b1d1"),
        "{why}"
    );
    let why = fleet.refused("kit_design_a2b1c1", 1).await;
    assert!(why.contains("no cell"), "{why}");
    let _cell = fleet.cell("c1", &stock_without_d()).await;
    eventually("c1 to be known", || async {
        fleet.client_submit_ok("kit_design_a2b1c1").await
    })
    .await;
    let why = fleet.refused("kit_design_a2b1c1", 0).await;
    assert!(why.contains("quantity"), "{why}");
    let why = fleet.refused("kit_design_a2b1d1", 1).await;
    assert!(why.contains("c1") && why.contains(PART_D), "{why}");
    orch.stop().await;
}

impl Fleet {
    /// Whether a one-kit order of `design` is accepted now.
    async fn client_submit_ok(&self, design: &str) -> bool {
        orchestrator::client::submit(
            &self.client,
            &self.keys,
            order(design, 1, msg::Priority::Normal),
            ASK,
        )
        .await
        .is_ok()
    }
}

/// A cell lost mid-kit: its kit goes to the other cell under a new epoch and is revoked from
/// it; when the lost cell reports the kit built after all, that completion is reconciled (the
/// other cell is told to drop it) and the other cell's later report is not counted again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lost_cells_kit_is_reassigned_and_completed_once() {
    let fleet = Fleet::sqlite("svc-loss").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    let id = loop {
        match orchestrator::client::submit(
            &fleet.client,
            &fleet.keys,
            order("kit_design_a2b1c1", 2, msg::Priority::Normal),
            ASK,
        )
        .await
        {
            Ok(id) => break id,
            Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
        }
    };
    let on_a = a.next_assignment().await;
    let on_b = b.next_assignment().await;
    assert_eq!(
        (on_a.order_id.as_str(), on_b.order_id.as_str()),
        (id.as_str(), id.as_str())
    );
    assert_ne!(on_a.kit_index, on_b.kit_index);
    a.report(&on_a, msg::KitPhase::Building, "take-kitTray")
        .await;
    b.report(&on_b, msg::KitPhase::Building, "take-kitTray")
        .await;
    eventually("both building", || async {
        fleet
            .kits()
            .await
            .iter()
            .all(|k| k.phase == msg::KitPhase::Building as i32)
    })
    .await;

    a.lose().await;
    let revoked = a.next().await;
    assert!(
        revoked.revoked && seen(&revoked) == seen(&on_a),
        "{revoked:?}"
    );
    // Reassigned at once (the requirement is 2 s; the bound here only says "seconds").
    tokio::time::timeout(Duration::from_secs(10), async {
        loop {
            let moved =
                fleet.kits().await.iter().any(|k| {
                    k.kit_index == on_a.kit_index && k.cell == "b" && k.epoch > on_a.epoch
                });
            if moved {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await
    .expect("a's kit reassigned to b within seconds");
    b.report(&on_b, msg::KitPhase::Built, "").await;
    let moved = b.next_assignment().await;
    assert_eq!(kit_of(&moved), kit_of(&on_a));
    assert!(moved.epoch > on_a.epoch);
    b.report(&moved, msg::KitPhase::Building, "take-kitTray")
        .await;

    // The lost cell finished the kit after all.
    a.report(&on_a, msg::KitPhase::Built, "").await;
    let dropped = b.next().await;
    assert!(
        dropped.revoked && seen(&dropped) == seen(&moved),
        "{dropped:?}"
    );
    b.report(&moved, msg::KitPhase::Built, "").await;
    eventually("both kits built", || fleet.all_built(2)).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let completions = orch.store().completions().await.unwrap();
    assert_eq!(completions.len(), 2, "{completions:?}");
    let reconciled = completions
        .iter()
        .find(|c| c.kit.index == on_a.kit_index)
        .unwrap();
    assert_eq!(reconciled.cell.0, "a");
    assert!(reconciled.reconciled);
    let kits = fleet.kits().await;
    assert!(kits.iter().all(|k| k.verified), "{kits:?}");
    let stats = orch.stats().await;
    assert_eq!(
        (stats.completed, stats.reconciled, stats.duplicates),
        (2, 1, 1),
        "{stats:?}"
    );
    assert!(stats.revoked >= 2, "{stats:?}");
    orch.stop().await;
}

/// Stop the orchestrator mid-batch (cells finish kits while it is down), start a new one on the
/// same store: nothing lost, nothing duplicated, the batch completes.
async fn restart_mid_batch(fleet: Fleet) {
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    a.auto(Duration::from_millis(100));
    b.auto(Duration::from_millis(100));
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    let mut ids = Vec::new();
    for _ in 0..3 {
        ids.push(
            fleet
                .submit("kit_design_a2b1c1", 2, msg::Priority::Normal)
                .await,
        );
    }
    ids.push(
        fleet
            .submit("kit_design_a2b1c1", 2, msg::Priority::High)
            .await,
    );
    eventually("two kits built", || async {
        orch.store().completions().await.unwrap().len() >= 2
    })
    .await;
    orch.stop().await;
    // Down for a while: the cells finish what they hold and publish it to nobody.
    tokio::time::sleep(Duration::from_millis(800)).await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    eventually("every kit built", || fleet.all_built(8)).await;
    let store = orch.store();
    let orders = store.orders().await.unwrap();
    let got: Vec<String> = orders.iter().map(|o| o.id.to_string()).collect();
    assert_eq!(got, ids);
    assert_eq!(store.kits().await.unwrap().len(), 8);
    let completions = store.completions().await.unwrap();
    assert_eq!(completions.len(), 8, "{completions:?}");
    let distinct: BTreeSet<_> = completions.iter().map(|c| c.kit).collect();
    assert_eq!(distinct.len(), 8);
    let snapshot = orch.snapshot().await;
    assert!(
        snapshot
            .iter()
            .all(|k| matches!(k.state, KitState::Done { verified: true, .. })),
        "{snapshot:?}"
    );
    let per_cell: BTreeMap<String, usize> = completions.iter().fold(BTreeMap::new(), |mut m, c| {
        *m.entry(c.cell.0.clone()).or_default() += 1;
        m
    });
    assert_eq!(per_cell.values().sum::<usize>(), 8, "{per_cell:?}");
    orch.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sqlite_restart_mid_batch_loses_and_duplicates_nothing() {
    restart_mid_batch(Fleet::sqlite("svc-restart-sqlite").await).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_restart_mid_batch_loses_and_duplicates_nothing() {
    let server = PgServer::start();
    restart_mid_batch(Fleet::on("svc-restart-pg", server.url(), None).await).await;
}

/// The demo runs the client in the orchestrator's own process and session: that works too.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_client_works_on_the_orchestrators_own_session() {
    let fleet = Fleet::sqlite("svc-same-session").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut cell = fleet.cell("c1", &full_stock()).await;
    cell.auto(Duration::from_millis(10));
    eventually("c1 known", || fleet.knows(&["c1"])).await;
    let session = &fleet.session;
    let id = orchestrator::client::submit(
        session,
        &fleet.keys,
        order("kit_design_a2b1c1", 2, msg::Priority::High),
        ASK,
    )
    .await
    .unwrap();
    eventually("both kits built", || async {
        let listing = orchestrator::client::list(session, &fleet.keys, Some(&id), ASK)
            .await
            .unwrap();
        listing.orders.len() == 1
            && listing.orders[0]
                .kits
                .iter()
                .all(|k| k.phase == msg::KitPhase::Built as i32 && k.verified)
    })
    .await;
    let unknown = orchestrator::client::list(session, &fleet.keys, Some("424242"), ASK).await;
    assert!(
        matches!(&unknown, Err(orchestrator::client::ClientError::Refused { reason }) if reason.contains("unknown order 424242")),
        "{unknown:?}"
    );
    let kits = orch.snapshot().await;
    assert_eq!(kits.len(), 2);
    assert!(kits.iter().all(|k| k.state.is_final()));
    orch.stop().await;
    // Stopped: nobody answers.
    let gone = orchestrator::client::list(session, &fleet.keys, None, Duration::from_secs(1)).await;
    assert!(
        matches!(
            gone,
            Err(orchestrator::client::ClientError::NoOrchestrator { .. })
        ),
        "{gone:?}"
    );
}

/// A submit sent again under its request id (a retry after a lost reply) is one order.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_submit_repeated_under_its_request_id_is_one_order() {
    let fleet = Fleet::sqlite("svc-request-id").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let cell = fleet.cell("c1", &full_stock()).await;
    eventually("c1 known", || fleet.knows(&["c1"])).await;
    let session = &fleet.session;
    let request_id = orchestrator::client::new_request_id(session);
    let submit = |quantity| {
        orchestrator::client::submit_with_id(
            session,
            &fleet.keys,
            order("kit_design_a2b1c1", quantity, msg::Priority::Normal),
            &request_id,
            ASK,
        )
    };
    let first = submit(2).await.unwrap();
    let again = submit(2).await.unwrap();
    assert_eq!(first, again, "the retry names the first order");
    let listing = orchestrator::client::list(session, &fleet.keys, None, ASK)
        .await
        .unwrap();
    assert_eq!(listing.orders.len(), 1, "{listing:?}");
    assert_eq!(listing.orders[0].kits.len(), 2, "{listing:?}");
    assert_eq!(orch.snapshot().await.len(), 2);

    // The same id for another order is refused, naming the order it was used for.
    let other = submit(3).await;
    assert!(
        matches!(&other, Err(orchestrator::client::ClientError::Refused { reason })
            if reason.contains("already used for order") && reason.contains(&first)),
        "{other:?}"
    );
    // Without the id, the same order again is a second order.
    let second = orchestrator::client::submit(
        session,
        &fleet.keys,
        order("kit_design_a2b1c1", 2, msg::Priority::Normal),
        ASK,
    )
    .await
    .unwrap();
    assert_ne!(second, first);
    assert_eq!(orch.snapshot().await.len(), 4);
    drop(cell);
    orch.stop().await;
}
