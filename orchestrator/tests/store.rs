//! The store against real databases: a SQLite file, and a PostgreSQL server started for the test.
//!
//! Each scenario is one async function over a URL, run once per database.

mod common;

use common::*;
use orchestrator::store::{Completed, Dialect, Store, StoreError};
use orchestrator::{
    Attempt, CellId, Change, KitId, KitState, OrderRequest, Outcome, Priority, Schedule,
};
use test_peers::postgres::PgServer;

fn request(id: &str, design: &str, quantity: u32, priority: Priority) -> OrderRequest {
    OrderRequest {
        request_id: id.into(),
        design: design.into(),
        quantity,
        priority,
        due_ms: Some(1_700_000_000_000),
    }
}

/// Submitting the same request twice creates one order; reusing its id for another is refused.
async fn submit_is_idempotent(url: &str) {
    let store = Store::open(url).await.unwrap();
    let first = store
        .submit(&request("r-1", "kit-m2l1", 3, Priority::High))
        .await
        .unwrap();
    assert!(first.fresh);
    assert_eq!(first.kits.len(), 3);
    let again = store
        .submit(&request("r-1", "kit-m2l1", 3, Priority::High))
        .await
        .unwrap();
    assert!(!again.fresh);
    assert_eq!(again.order, first.order);
    assert_eq!(again.kits, first.kits);
    let conflict = store
        .submit(&request("r-1", "kit-m2l1", 4, Priority::High))
        .await;
    assert!(
        matches!(conflict, Err(StoreError::RequestConflict { .. })),
        "{conflict:?}"
    );
    let other = store
        .submit(&request("r-2", "kit-m2l1", 1, Priority::Normal))
        .await
        .unwrap();
    assert_ne!(other.order.id, first.order.id);
    assert_eq!(store.orders().await.unwrap().len(), 2);
    assert_eq!(store.kits().await.unwrap().len(), 4);
    store.close().await;
}

/// Close mid-batch and reopen: every order, kit state and completion is there once, and a
/// restored schedule carries on without duplicating anything.
async fn restart_loses_and_duplicates_nothing(url: &str) {
    let (a, b) = (CellId("a".into()), CellId("b".into()));
    let store = Store::open(url).await.unwrap();
    let mut schedule = Schedule::new([m2l1()]);
    schedule.report_cell(cell("a", 100));
    schedule.report_cell(cell("b", 100));
    for n in 0..4 {
        let req = request(&format!("r-{n}"), "kit-m2l1", 2, Priority::Normal);
        schedule.check(&req.design, req.quantity).unwrap();
        let submitted = store.submit(&req).await.unwrap();
        let changes = schedule.submit(submitted.kits).unwrap();
        store.apply(&changes).await.unwrap();
    }
    // a builds one kit to the end, b is mid-kit when the orchestrator stops.
    let done = schedule.next_kit(&a).unwrap();
    schedule
        .kit_started(done.kit, &a, done.epoch, "take-part")
        .unwrap();
    assert_eq!(
        store
            .complete(done.kit, &a, done.epoch, true)
            .await
            .unwrap(),
        Completed::First { reconciled: false }
    );
    schedule.kit_done(done.kit, &a, done.epoch, true, 0);
    let building = schedule.next_kit(&b).unwrap();
    schedule
        .kit_started(building.kit, &b, building.epoch, "put-part")
        .unwrap();
    store
        .save_kit(schedule.kit(building.kit).unwrap())
        .await
        .unwrap();
    let before = store.kits().await.unwrap();
    store.close().await;

    let store = Store::open(url).await.unwrap();
    assert_eq!(store.kits().await.unwrap(), before);
    assert_eq!(store.orders().await.unwrap().len(), 4);
    // A client retrying its submission after the restart gets the same order.
    let retried = store
        .submit(&request("r-0", "kit-m2l1", 2, Priority::Normal))
        .await
        .unwrap();
    assert!(!retried.fresh);
    assert_eq!(store.kits().await.unwrap().len(), 8);

    let mut schedule = Schedule::new([m2l1()]);
    schedule.restore(store.kits().await.unwrap());
    assert_eq!(schedule.cells_awaiting_report(), vec![b.clone()]);
    let mut changes = schedule.report_cell(cell("a", 100));
    changes.extend(schedule.report_cell(cell("b", 100)));
    store.apply(&changes).await.unwrap();
    // b carries on with its kit under the same epoch; a repeated completion is not counted.
    assert_eq!(schedule.queue(&b).first(), Some(&building.kit));
    schedule
        .kit_started(building.kit, &b, building.epoch, "put-part")
        .expect("the restored kit keeps its epoch");
    assert_eq!(
        store
            .complete(building.kit, &b, building.epoch, true)
            .await
            .unwrap(),
        Completed::First { reconciled: false }
    );
    assert!(matches!(
        store
            .complete(done.kit, &a, done.epoch, true)
            .await
            .unwrap(),
        Completed::Duplicate { .. }
    ));
    let kits = store.kits().await.unwrap();
    assert_eq!(kits.len(), 8);
    let unfinished = kits
        .iter()
        .filter(|k| !matches!(k.state, KitState::Done { .. }))
        .count();
    assert_eq!(unfinished, 6);
    assert!(
        kits.iter()
            .filter(|k| matches!(k.state, KitState::Assigned { .. }))
            .all(|k| k.epoch == 2),
        "restored queued kits are placed under a new epoch: {kits:?}"
    );
    assert_eq!(store.completions().await.unwrap().len(), 2);
    store.close().await;
}

/// A stale cell's completion counts once (reconciled); the current cell's later one is a duplicate.
async fn completion_is_recorded_once(url: &str) {
    let store = Store::open(url).await.unwrap();
    let submitted = store
        .submit(&request("r-1", "kit-m2l1", 1, Priority::Normal))
        .await
        .unwrap();
    let mut kit = submitted.kits[0].clone();
    let id: KitId = kit.id;
    let (a, b) = (CellId("a".into()), CellId("b".into()));
    for (cell, epoch) in [(&a, 1), (&b, 2)] {
        kit.epoch = epoch;
        kit.state = KitState::Assigned { cell: cell.clone() };
        assert!(store.save_kit(&kit).await.unwrap());
    }
    // An older epoch's write does not overwrite the newer assignment.
    kit.epoch = 1;
    kit.state = KitState::Building {
        cell: a.clone(),
        action: "put-part".into(),
    };
    assert!(!store.save_kit(&kit).await.unwrap());
    assert_eq!(
        store.kit(id).await.unwrap().unwrap().state,
        KitState::Assigned { cell: b.clone() }
    );

    assert_eq!(
        store.complete(id, &a, 1, true).await.unwrap(),
        Completed::First { reconciled: true }
    );
    assert_eq!(
        store.complete(id, &b, 2, false).await.unwrap(),
        Completed::Duplicate {
            cell: a.clone(),
            epoch: 1
        }
    );
    let stored = store.kit(id).await.unwrap().unwrap();
    assert_eq!(
        stored.state,
        KitState::Done {
            cell: a.clone(),
            verified: true
        }
    );
    // Done is final: no later save rewrites it.
    kit.epoch = 3;
    kit.state = KitState::Queued;
    assert!(!store.save_kit(&kit).await.unwrap());
    let completions = store.completions().await.unwrap();
    assert_eq!(completions.len(), 1);
    assert!(completions[0].reconciled);
    assert!(matches!(
        store.complete(KitId { index: 9, ..id }, &a, 1, true).await,
        Err(StoreError::UnknownKit(_))
    ));
    store.close().await;
}

/// Attempts are written once each and read back in order after a reopen, with a kit failed for
/// good by a schedule change.
async fn attempts_survive_a_reopen(url: &str) {
    let store = Store::open(url).await.unwrap();
    let order = store
        .submit(&request("r-att", "kit-m2l1", 1, Priority::Normal))
        .await
        .unwrap();
    let kit = order.kits[0].id;
    let attempt = |cell: &str, epoch, outcome, reason: &str| Attempt {
        cell: CellId(cell.into()),
        epoch,
        outcome,
        reason: reason.into(),
        at_ms: 1_700_000_000_000 + i64::from(epoch),
    };
    let tries = [
        attempt("a", 1, Outcome::Failed, "dropped part_a_1"),
        attempt("b", 2, Outcome::Failed, "flipped part_c_1"),
    ];
    for (n, a) in (1..).zip(&tries) {
        store.add_attempt(kit, n, a).await.unwrap();
    }
    // A write repeated after a lost reply changes nothing.
    store.add_attempt(kit, 1, &tries[1]).await.unwrap();
    let reason = "failed on every one of 2 attempt(s)".to_string();
    store
        .apply(&[Change::Failed {
            kit,
            reason: reason.clone(),
        }])
        .await
        .unwrap();
    store.close().await;
    let store = Store::open(url).await.unwrap();
    let got: Vec<Attempt> = store
        .attempts()
        .await
        .unwrap()
        .into_iter()
        .map(|(k, a)| {
            assert_eq!(k, kit);
            a
        })
        .collect();
    assert_eq!(got, tries);
    let stored = store.kit(kit).await.unwrap().unwrap();
    assert_eq!(stored.state, KitState::Failed { reason });
    store.close().await;
}

fn sqlite_url(dir: &tempfile::TempDir) -> String {
    dir.path().join("orders.db").display().to_string()
}

#[tokio::test]
async fn sqlite_submit_is_idempotent() {
    let dir = tempfile::tempdir().unwrap();
    submit_is_idempotent(&sqlite_url(&dir)).await;
}

#[tokio::test]
async fn sqlite_restart_loses_and_duplicates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    restart_loses_and_duplicates_nothing(&sqlite_url(&dir)).await;
}

#[tokio::test]
async fn sqlite_completion_is_recorded_once() {
    let dir = tempfile::tempdir().unwrap();
    completion_is_recorded_once(&format!("sqlite://{}", sqlite_url(&dir))).await;
}

#[tokio::test]
async fn urls_select_the_dialect_and_unknown_schemes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&format!("sqlite:{}", sqlite_url(&dir)))
        .await
        .unwrap();
    assert_eq!(store.dialect(), Dialect::Sqlite);
    let refused = Store::open("mysql://localhost/x").await;
    assert!(matches!(
        refused,
        Err(StoreError::Sql(sql_store::StoreError::Open(
            sql_store::OpenError::UnsupportedUrl { .. }
        )))
    ));
}

#[tokio::test]
async fn postgres_submit_is_idempotent() {
    let server = PgServer::start();
    submit_is_idempotent(&server.url()).await;
}

#[tokio::test]
async fn postgres_restart_loses_and_duplicates_nothing() {
    let server = PgServer::start();
    restart_loses_and_duplicates_nothing(&server.url()).await;
}

#[tokio::test]
async fn postgres_completion_is_recorded_once() {
    let server = PgServer::start();
    let store = Store::open(&server.url()).await.unwrap();
    assert_eq!(store.dialect(), Dialect::Postgres);
    store.close().await;
    completion_is_recorded_once(&server.url()).await;
}

#[tokio::test]
async fn sqlite_attempts_survive_a_reopen() {
    let dir = tempfile::tempdir().unwrap();
    attempts_survive_a_reopen(&sqlite_url(&dir)).await;
}

#[tokio::test]
async fn postgres_attempts_survive_a_reopen() {
    let server = PgServer::start();
    attempts_survive_a_reopen(&server.url()).await;
}
