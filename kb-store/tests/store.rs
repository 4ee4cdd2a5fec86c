//! The store on a real SQLite file and a real PostgreSQL server: the same cycle on both.

mod common;

use common::*;
use kb_client::KbClient;
use kb_store::Store;
use kb_store::store::{NewVersion, StoredPlan};

/// Seed, version, record sets, register workstations and keep plans; then reopen.
async fn store_cycle(url: &str) {
    let store = Store::open(url).await.unwrap();
    let seeded = kb_store::server::seed(&store).await.unwrap();
    assert!(
        seeded
            .iter()
            .all(|s| s.version == 1 && s.origin == "shipped")
    );
    assert!(seeded.iter().any(|s| s.name == "robot-actions"));
    assert!(
        kb_store::server::seed(&store).await.unwrap().is_empty(),
        "seeded once"
    );
    let xml = constants_v2();
    let new = NewVersion {
        name: "constants".into(),
        content_hash: kb_client::skillset::content_hash(&xml),
        xml: xml.clone(),
    };
    let members = vec![("constants".to_string(), 0), ("isrs".to_string(), 1)];
    let stored = store
        .insert(&[new], "op@host", "set-b", &members)
        .await
        .unwrap();
    assert_eq!(stored[0].version, 2);
    let latest = store.latest().await.unwrap();
    assert_eq!(latest.len(), seeded.len());
    let c = latest.iter().find(|s| s.name == "constants").unwrap();
    assert_eq!(
        (c.version, c.xml.as_str(), c.origin.as_str()),
        (2, xml.as_str(), "op@host")
    );
    assert_eq!(
        store.skill_set("set-b").await.unwrap().unwrap(),
        [("constants".to_string(), 2), ("isrs".to_string(), 1)]
    );
    assert!(store.skill_set("nope").await.unwrap().is_none());
    assert_eq!(
        store.version("constants", 1).await.unwrap().unwrap().origin,
        "shipped"
    );
    assert!(store.version("constants", 3).await.unwrap().is_none());

    store.put_workstation("init1", "<a/>").await.unwrap();
    store.put_workstation("init1", "<b/>").await.unwrap();
    assert_eq!(
        store.workstations().await.unwrap(),
        [("init1".to_string(), "<b/>".to_string())]
    );
    let plan = StoredPlan {
        steps: vec![
            vec!["init-robot".into(), "robot_1".into()],
            vec!["x".into()],
        ],
        planner_us: 1234,
    };
    store.put_plan("d", "s", "set-b", &plan).await.unwrap();
    store.put_plan("d", "s", "set-b", &plan).await.unwrap();
    assert_eq!(store.plan("d", "s", "set-b").await.unwrap().unwrap(), plan);
    assert!(store.plan("d", "s", "set-a").await.unwrap().is_none());
    store.close().await;

    let reopened = Store::open(url).await.unwrap();
    assert_eq!(reopened.versions("constants").await.unwrap().len(), 2);
    assert_eq!(reopened.plan_count().await.unwrap(), 1);
    reopened.close().await;
}

/// Valid and invalid pushes through Zenoh on a kb-store over `url`.
async fn push_cycle(url: &str, fleet: &str) {
    let keys = keys(fleet);
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, url).await;
    let operator = connector(&endpoint).await;
    let client = KbClient::new(operator.clone(), keys.clone());
    let (broken, line) = inspect_part_broken();
    let reply = client
        .push(&push_of(&[("inspect-part.xml", broken)]))
        .await
        .unwrap();
    assert_eq!(rejected(&reply)[0].line, line);
    let reply = client
        .push(&push_of(&[("constants.xml", constants_v2())]))
        .await
        .unwrap();
    assert_eq!(accepted(&reply)[0].version, 2);
    assert_eq!(kb.store().versions("constants").await.unwrap().len(), 2);
    assert!(
        kb.store()
            .versions("inspect-part")
            .await
            .unwrap()
            .is_empty()
    );
    kb.stop().await;
    operator.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn store_cycle_on_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    store_cycle(&sqlite_url(dir.path())).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn store_cycle_on_postgres() {
    let pg = test_peers::postgres::PgServer::start();
    store_cycle(&pg.url()).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pushes_on_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    push_cycle(&sqlite_url(dir.path()), "push-sqlite").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pushes_on_postgres() {
    let pg = test_peers::postgres::PgServer::start();
    push_cycle(&pg.url(), "push-pg").await;
}
