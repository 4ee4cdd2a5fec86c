//! The ontology on the bus: workstation files pushed, versioned, published and caught up by a
//! late joiner, kept across a restart on the same SQLite file; an invalid push stores nothing.
//! The store part runs on SQLite and PostgreSQL alike.

mod common;

use std::time::Duration;

use common::*;
use kb_client::{Catalog, KbClient, OntologyFeed};
use kb_store::Store;
use kb_store::ontology::apply::{self, Refused};
use wire::msg;

const DESIGN: &str = "kit_design_a2b1c1";

fn init1() -> String {
    std::fs::read_to_string(nist_ws("kittingInstancesInit1.xml")).unwrap()
}

fn goal1() -> String {
    std::fs::read_to_string(nist_ws("kittingInstancesGoal1.xml")).unwrap()
}

/// Init1 with a comment added: a valid change, so a new version.
fn init1_v2() -> String {
    format!("{}\n<!-- moved the parts tray -->\n", init1().trim_end())
}

/// Init1 cut short: malformed, with a position.
fn broken() -> String {
    let text = init1();
    text[..text.len() / 2].to_string()
}

fn push(files: &[(&str, String)], cells: &[&str]) -> msg::OntologyPush {
    msg::OntologyPush {
        sources: files
            .iter()
            .map(|(file, xml)| msg::OntologySource {
                file: file.to_string(),
                xml: xml.clone(),
            })
            .collect(),
        origin: "test".into(),
        cells: cells.iter().map(|c| c.to_string()).collect(),
        ..Default::default()
    }
}

fn accepted(reply: &msg::OntologyPushReply) -> &msg::OntologyPushAccepted {
    match &reply.outcome {
        Some(msg::ontology_push_reply::Outcome::Accepted(a)) => a,
        other => panic!("push not accepted: {other:?}"),
    }
}

fn rejected(reply: &msg::OntologyPushReply) -> &[msg::ValidationError] {
    match &reply.outcome {
        Some(msg::ontology_push_reply::Outcome::Rejected(r)) => &r.errors,
        other => panic!("push not rejected: {other:?}"),
    }
}

/// (name, version, cells) of every document, by name.
fn summary(c: &Catalog) -> Vec<(String, u64, Vec<String>)> {
    c.documents
        .values()
        .map(|d| (d.name.clone(), d.version, d.cells.clone()))
        .collect()
}

/// Push, bump, re-push unchanged and refuse an invalid push straight on a store.
async fn store_cycle(url: &str) {
    let store = Store::open(url).await.unwrap();
    let empty = apply::load(&store).await.unwrap();
    let first = apply::apply(&store, &empty, &push(&[("a/Init1.xml", init1())], &["c1"]))
        .await
        .unwrap();
    assert_eq!(first.reply.stored[0].version, 1);
    assert_eq!(first.reply.stored[0].cells, ["c1"]);
    let goal = apply::apply(
        &store,
        &first.catalog,
        &push(&[("Goal1.xml", goal1())], &[]),
    )
    .await
    .unwrap();
    assert_eq!(goal.reply.stored[0].kind(), msg::OntologyKind::Goal);
    assert_eq!(goal.reply.stored[0].designs, [DESIGN]);
    let bumped = apply::apply(
        &store,
        &goal.catalog,
        &push(&[("Init1.xml", init1_v2())], &[]),
    )
    .await
    .unwrap();
    assert_eq!(bumped.reply.stored[0].version, 2);
    assert_eq!(
        bumped.reply.stored[0].cells,
        ["c1"],
        "a new version keeps its cells"
    );
    let same = apply::apply(
        &store,
        &bumped.catalog,
        &push(&[("Init1.xml", init1_v2())], &[]),
    )
    .await
    .unwrap();
    assert!(same.reply.stored.is_empty() && same.changed.is_empty());
    assert_eq!(same.reply.unchanged[0].version, 2);
    let bad = push(&[("Goal1.xml", goal1() + " "), ("bad.xml", broken())], &[]);
    let Err(Refused::Invalid(errors)) = apply::apply(&store, &same.catalog, &bad).await else {
        panic!("an invalid push was accepted");
    };
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0].file, "bad.xml");
    assert!(errors[0].line > 0 && errors[0].column > 0, "{errors:?}");
    store.close().await;

    let reopened = Store::open(url).await.unwrap();
    let back = apply::load(&reopened).await.unwrap();
    assert_eq!(summary(&back), summary(&same.catalog));
    assert_eq!(reopened.ontology_versions("Goal1").await.unwrap().len(), 1);
    assert_eq!(reopened.ontology_versions("Init1").await.unwrap().len(), 2);
    assert_eq!(back.cell_model("c1").unwrap().document.name, "Init1");
    assert!(back.goal(DESIGN).is_some());
    reopened.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ontology_store_cycle_on_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    store_cycle(&sqlite_url(dir.path())).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ontology_store_cycle_on_postgres() {
    let pg = test_peers::postgres::PgServer::start();
    store_cycle(&pg.url()).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pushes_reach_a_late_joiner_live_and_survive_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let url = sqlite_url(dir.path());
    let keys = keys("ontology-bus");
    let (kb_session, endpoint) = listener().await;
    let kb = serve(&kb_session, &keys, &url).await;
    let operator = connector(&endpoint).await;
    let client = KbClient::new(operator.clone(), keys.clone());

    let reply = client
        .push_ontology(&push(&[("Init1.xml", init1())], &["cell-7"]))
        .await
        .unwrap();
    assert_eq!(accepted(&reply).stored[0].version, 1);
    let reply = client
        .push_ontology(&push(&[("Init1.xml", init1_v2())], &[]))
        .await
        .unwrap();
    assert_eq!(accepted(&reply).stored[0].version, 2);
    let reply = client
        .push_ontology(&push(&[("Init1.xml", init1_v2())], &[]))
        .await
        .unwrap();
    assert!(accepted(&reply).stored.is_empty());
    assert_eq!(accepted(&reply).unchanged[0].version, 2);

    // A late joiner: started after the pushes, it catches up from kb-store's queryable.
    let cell = connector(&endpoint).await;
    let feed = OntologyFeed::start(&cell, &keys).await.unwrap();
    let caught = within("the late joiner's catalog", async {
        feed.wait_for(WAIT, |c| c.cell_model("cell-7").is_some())
            .await
    })
    .await
    .unwrap();
    assert_eq!(caught.cell_model("cell-7").unwrap().document.version, 2);
    assert!(caught.designs.is_empty());

    // Live: a kit design pushed now reaches it without a restart.
    let bad = push(&[("Goal1.xml", goal1()), ("bad.xml", broken())], &[]);
    let errors = rejected(&client.push_ontology(&bad).await.unwrap()).to_vec();
    assert_eq!(errors[0].file, "bad.xml");
    assert!(errors[0].line > 0, "{errors:?}");
    let listed: Vec<String> = client
        .ontology_list()
        .await
        .unwrap()
        .into_iter()
        .map(|d| d.name)
        .collect();
    assert_eq!(listed, ["Init1"], "the refused push stored nothing");
    let reply = client
        .push_ontology(&push(&[("Goal1.xml", goal1())], &[]))
        .await
        .unwrap();
    assert_eq!(accepted(&reply).stored[0].designs, [DESIGN]);
    let live = within("the new design", async {
        feed.wait_for(WAIT, |c| c.goal(DESIGN).is_some()).await
    })
    .await
    .unwrap();
    assert_eq!(live.designs[DESIGN], "Goal1");
    assert_eq!(kb.catalog().await.designs.len(), 1);
    let first = client
        .ontology_show("Init1", Some(1))
        .await
        .unwrap()
        .unwrap();
    assert_eq!((first.version, first.xml), (1, init1()));

    // Restart on the same file: everything is still there.
    kb.stop().await;
    let kb = serve(&kb_session, &keys, &url).await;
    let after = kb.catalog().await;
    assert_eq!(summary(&after), summary(&live));
    // The new queryable takes a moment to reach the operator's session.
    within("the restarted kb-store's answer", async {
        while client.ontology_list().await.unwrap().len() != 2 {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
    .await;
    drop(feed);
    kb.stop().await;
    tokio::time::sleep(Duration::from_millis(10)).await;
    for s in [cell, operator, kb_session] {
        s.close().await.unwrap();
    }
}

/// What `kitfleet demo` and `kb serve --ontology` push: NIST's whole folder, where goals of
/// two stations share a design.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nists_whole_folder_pushes_as_one() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&sqlite_url(dir.path())).await.unwrap();
    let folder = test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles");
    let names = kb_store::server::register_dir(&store, &folder)
        .await
        .unwrap();
    assert!(names.len() >= 10, "{names:?}");
    let catalog = apply::load(&store).await.unwrap();
    assert_eq!(catalog.designs[DESIGN], "kittingInstancesGoal1");
    let again = kb_store::server::register_dir(&store, &folder)
        .await
        .unwrap();
    assert_eq!(
        again.len(),
        names.len(),
        "a second start stores nothing new"
    );
    assert_eq!(
        store
            .ontology_versions("kittingInstancesGoal1")
            .await
            .unwrap()
            .len(),
        1
    );
}
