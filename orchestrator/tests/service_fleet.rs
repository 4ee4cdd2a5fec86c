//! The orchestrator on real Zenoh (peers on loopback) with real SQL stores: priority,
//! capability, cell loss, blocked kits and restarts, with the cells of the [`fleet`] harness.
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

/// 10 normal orders, then a high one while the only cell is busy: the high kit is the next one
/// dispatched, ahead of all nine normal kits not yet started, which follow in submission order.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_high_priority_kit_goes_before_normal_kits_not_started() {
    let fleet = Fleet::sqlite("svc-priority").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut cell = fleet.cell("c1", &full_stock()).await;
    let mut normal = Vec::new();
    // The first submission can come before c1's status is in: retry until it is.
    loop {
        match orchestrator::client::submit(
            &fleet.client,
            &fleet.keys,
            order("kit_design_a2b1c1", 1, msg::Priority::Normal),
            ASK,
        )
        .await
        {
            Ok(id) => {
                normal.push(id);
                break;
            }
            Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
        }
    }
    let first = cell.next_assignment().await;
    assert_eq!(first.order_id, normal[0]);
    cell.report(&first, msg::KitPhase::Building, "take-kitTray")
        .await;
    for _ in 1..10 {
        normal.push(
            fleet
                .submit("kit_design_a2b1c1", 1, msg::Priority::Normal)
                .await,
        );
    }
    let high = fleet
        .submit("kit_design_a2b1c1", 1, msg::Priority::High)
        .await;
    cell.report(&first, msg::KitPhase::Built, "").await;
    let mut sequence = vec![first.order_id.clone()];
    while sequence.len() < 11 {
        let a = cell.next_assignment().await;
        assert_eq!(
            a.priority,
            if a.order_id == high {
                msg::Priority::High as i32
            } else {
                msg::Priority::Normal as i32
            }
        );
        cell.report(&a, msg::KitPhase::Building, "take-part").await;
        cell.report(&a, msg::KitPhase::Built, "").await;
        sequence.push(a.order_id);
    }
    let mut want = vec![normal[0].clone(), high.clone()];
    want.extend(normal[1..].iter().cloned());
    assert_eq!(sequence, want);
    eventually("every kit built", || fleet.all_built(11)).await;
    let completions = orch.store().completions().await.unwrap();
    assert_eq!(completions.len(), 11);
    orch.stop().await;
}

/// A cell without part_d never receives a kit that needs it; both designs still get built.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cell_without_a_sku_never_receives_a_kit_needing_it() {
    let fleet = Fleet::sqlite("svc-capability").await;
    let orch = fleet.start(vec![a2b1c1(), a2b1d1()]).await;
    let mut with_d = fleet.cell("with-d", &full_stock()).await;
    let mut without_d = fleet.cell("without-d", &stock_without_d()).await;
    with_d.auto(Duration::from_millis(30));
    without_d.auto(Duration::from_millis(30));
    eventually("both cells known", || async {
        // a2b1d1 is accepted once with-d reports; wait for without-d's status too.
        orch.snapshot().await.is_empty() && fleet.knows(&["with-d", "without-d"]).await
    })
    .await;
    fleet
        .submit("kit_design_a2b1d1", 4, msg::Priority::Normal)
        .await;
    fleet
        .submit("kit_design_a2b1c1", 4, msg::Priority::Normal)
        .await;
    fleet
        .submit("kit_design_a2b1d1", 2, msg::Priority::High)
        .await;
    eventually("every kit built", || fleet.all_built(10)).await;
    for a in without_d.received() {
        assert_ne!(
            a.kit_design, "kit_design_a2b1d1",
            "without-d was given {a:?}"
        );
    }
    let kits = fleet.kits().await;
    for k in kits.iter().filter(|k| k.kit_design == "kit_design_a2b1d1") {
        assert_eq!(k.cell, "with-d", "{k:?}");
    }
    assert_eq!(orch.store().completions().await.unwrap().len(), 10);
    // A design nobody can build is refused, naming the SKU.
    with_d.set_stock(&stock_without_d());
    eventually("with-d's stock change seen", || async {
        matches!(
            orchestrator::client::submit(
                &fleet.client,
                &fleet.keys,
                order("kit_design_a2b1d1", 1, msg::Priority::Normal),
                ASK
            )
            .await,
            Err(orchestrator::client::ClientError::Refused { .. })
        )
    })
    .await;
    let why = fleet.refused("kit_design_a2b1d1", 1).await;
    assert!(
        why.contains(PART_D) && why.contains("with-d") && why.contains("without-d"),
        "{why}"
    );
    orch.stop().await;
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

/// A cell that reports a fault mid-kit is told to drop it, and the kit goes to the other cell;
/// the faulted cell gets nothing while the fault lasts.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_faulted_cells_kit_goes_to_another_cell() {
    let fleet = Fleet::sqlite("svc-fault").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    fleet
        .submit("kit_design_a2b1c1", 1, msg::Priority::Normal)
        .await;
    let (first, on_a) = tokio::select! {
        x = a.next_assignment() => (x, true),
        x = b.next_assignment() => (x, false),
    };
    let (faulty, other) = if on_a {
        (&mut a, &mut b)
    } else {
        (&mut b, &mut a)
    };
    faulty
        .report(&first, msg::KitPhase::Building, "take-part")
        .await;
    faulty.set_fault(Some("part gripper jammed"));
    let revoked = faulty.next().await;
    assert!(
        revoked.revoked && seen(&revoked) == seen(&first),
        "{revoked:?}"
    );
    let moved = other.next_assignment().await;
    assert_eq!(kit_of(&moved), kit_of(&first));
    assert!(moved.epoch > first.epoch);
    // The faulted cell's late report of its old epoch changes nothing.
    faulty
        .report(&first, msg::KitPhase::Building, "place-part")
        .await;
    other
        .report(&moved, msg::KitPhase::Building, "take-kitTray")
        .await;
    other.report(&moved, msg::KitPhase::Built, "").await;
    eventually("the kit built", || fleet.all_built(1)).await;
    let kit = fleet.kits().await.remove(0);
    assert_eq!(kit.cell, other.name);
    let given: Vec<_> = faulty.drain().into_iter().filter(|x| !x.revoked).collect();
    assert!(given.is_empty(), "the faulted cell was given {given:?}");
    orch.stop().await;
}

/// Several kits on two self-building cells; one cell's token goes mid-batch: every kit is still
/// built, exactly once, and the lost cell builds nothing more.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_batch_survives_a_cell_loss() {
    let fleet = Fleet::sqlite("svc-loss-batch").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    a.auto(Duration::from_millis(80));
    b.auto(Duration::from_millis(80));
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    fleet
        .submit("kit_design_a2b1c1", 6, msg::Priority::Normal)
        .await;
    eventually("a building", || async {
        fleet
            .kits()
            .await
            .iter()
            .any(|k| k.cell == "a" && k.phase == msg::KitPhase::Building as i32)
    })
    .await;
    a.lose().await;
    let lost_ms = sql_now_ms();
    eventually("every kit built", || fleet.all_built(6)).await;
    let completions = orch.store().completions().await.unwrap();
    assert_eq!(completions.len(), 6);
    let kits: BTreeSet<(i64, u32)> = completions
        .iter()
        .map(|c| (c.kit.order.0, c.kit.index))
        .collect();
    assert_eq!(kits.len(), 6);
    // Anything dispatched to it once the loss was seen (a second is plenty of slack).
    let after: Vec<_> = a
        .received()
        .into_iter()
        .filter(|x| !x.revoked && x.assigned_at_ms > lost_ms + 1000)
        .collect();
    assert!(after.is_empty(), "the lost cell was given {after:?}");
    orch.stop().await;
}

/// Blocked on one cell: the kit goes to the other; blocked there too, it stays blocked with the
/// reason and is not dispatched again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_blocked_kit_moves_on_then_stays_blocked_without_a_loop() {
    let fleet = Fleet::sqlite("svc-blocked").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    let id = fleet
        .submit("kit_design_a2b1c1", 1, msg::Priority::Normal)
        .await;
    let (first, second) = tokio::select! {
        x = a.next_assignment() => (x, "b"),
        x = b.next_assignment() => (x, "a"),
    };
    assert_eq!(first.order_id, id);
    let (blocked_first, other) = if second == "b" {
        (&mut a, &mut b)
    } else {
        (&mut b, &mut a)
    };
    blocked_first
        .report(
            &first,
            msg::KitPhase::Blocked,
            "not enough parts: 1 of 2 stock_keeping_unit_part_a",
        )
        .await;
    let moved = other.next_assignment().await;
    assert_eq!(kit_of(&moved), kit_of(&first));
    assert!(moved.epoch > first.epoch);
    other
        .report(
            &moved,
            msg::KitPhase::Blocked,
            "not enough parts: 0 of 2 stock_keeping_unit_part_a",
        )
        .await;
    eventually("the kit blocked", || async {
        fleet
            .kits()
            .await
            .iter()
            .all(|k| k.phase == msg::KitPhase::Blocked as i32)
    })
    .await;
    let kit = fleet.kits().await.remove(0);
    assert!(
        kit.reason.contains("not enough parts") && kit.reason.contains(PART_A),
        "{kit:?}"
    );
    // Statuses keep coming, unchanged: nothing is dispatched again.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let again: Vec<_> = a
        .drain()
        .into_iter()
        .chain(b.drain())
        .filter(|x| !x.revoked)
        .collect();
    assert!(again.is_empty(), "dispatched again: {again:?}");
    assert_eq!(fleet.kits().await[0].phase, msg::KitPhase::Blocked as i32);
    // A stock change is new information: the kit is tried again.
    a.set_stock(&[(TRAY, 50), (PART_A, 80), (PART_B, 50), (PART_C, 50)]);
    let retried = within("a retry after the stock change", async {
        tokio::select! {
            x = a.next_assignment() => x,
            x = b.next_assignment() => x,
        }
    })
    .await;
    assert_eq!(kit_of(&retried), kit_of(&first));
    assert!(retried.epoch > moved.epoch);
    assert_eq!(retried.cell, "a", "only a's report changed");
    // A cell that answers the new assignment with its old blocked report (it remembers the
    // kit's final state) is not left holding the kit: it stays blocked, with the reason.
    let old_on_a = if second == "b" { &first } else { &moved };
    a.report(
        old_on_a,
        msg::KitPhase::Blocked,
        "not enough parts: 1 of 2 stock_keeping_unit_part_a",
    )
    .await;
    eventually("the kit blocked again", || async {
        fleet.kits().await[0].phase == msg::KitPhase::Blocked as i32
    })
    .await;
    assert_eq!(orch.stats().await.blocked, 3);
    // ... and the cell takes other kits.
    fleet
        .submit("kit_design_a2b1c1", 2, msg::Priority::Normal)
        .await;
    let next = a.next_assignment().await;
    assert_ne!(kit_of(&next), kit_of(&first));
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
