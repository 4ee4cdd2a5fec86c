//! `kitfleet skill push` against real cells: the binary, run as an operator runs it, reports
//! each cell's applied version, and names an invalid document's file:line:col with exit code 1
//! while the cells keep what they had.
//!
//! Topology: the test process is one Zenoh peer listening on a loopback port, holding kb-store
//! and two FleetLink cells (each its own link, liveliness token and acks publisher); the CLI is
//! another process connecting to that endpoint with `--connect`. Peers with gossip off do not
//! route for each other, so the cells live on the session the CLI talks to directly.

mod common;

use std::path::Path;
use std::sync::{Arc, RwLock};

use cell_agent::buildkit::SkillHandle;
use cell_agent::fleet::FleetLink;
use common::{kitfleet, text, within};
use kb_client::VersionedSet;
use kb_store::{KbServer, ServeOptions, Store};
use ontology::skill::SkillSet;
use test_peers::skills::shipped;
use wire::FleetKeys;
use zenoh::Session;

fn push_args(fleet: &str, endpoint: &str, file: &Path) -> Vec<String> {
    [
        "skill",
        "push",
        "--fleet",
        fleet,
        "--connect",
        endpoint,
        "--wait",
        "60",
        "--origin",
        "cli-test@loopback",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(std::iter::once(file.display().to_string()))
    .collect()
}

struct Cell {
    link: FleetLink,
    handle: SkillHandle,
}

impl Cell {
    async fn start(session: &Session, keys: &FleetKeys, name: &str) -> Cell {
        let handle: SkillHandle = Arc::new(RwLock::new(Arc::new(SkillSet::default())));
        let link = FleetLink::start(session, keys, name, Arc::clone(&handle))
            .await
            .unwrap();
        Cell { link, handle }
    }

    /// Wait until the applied set satisfies `done`, and return it.
    async fn applied_when(
        &self,
        what: &str,
        done: impl Fn(&VersionedSet) -> bool,
    ) -> Arc<VersionedSet> {
        let mut applied = self.link.watch_applied();
        within(what, applied.wait_for(|s| s.as_deref().is_some_and(&done)))
            .await
            .unwrap()
            .clone()
            .unwrap()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn push_reports_each_cells_applied_version_and_rejects_an_invalid_document() {
    let fleet = "cli-skill-push";
    let keys = FleetKeys::new(fleet).unwrap();
    let (session, endpoint) = test_peers::bus::listener().await;

    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&format!("sqlite://{}", dir.path().join("kb.db").display()))
        .await
        .unwrap();
    let kb = KbServer::start(
        session.clone(),
        keys.clone(),
        store,
        ServeOptions::default(),
    )
    .await
    .unwrap();
    let shipped_hash = kb.current().await.hash.clone();

    let cells = [
        Cell::start(&session, &keys, "c1").await,
        Cell::start(&session, &keys, "c2").await,
    ];
    // Both on the shipped set before the push, so the acks the CLI waits for are the push's.
    for cell in &cells {
        cell.applied_when("the shipped set", |s| s.hash == shipped_hash)
            .await;
    }

    // A valid push: the CLI names the new version and each cell that applied it.
    let good = dir.path().join("inspect-part.xml");
    std::fs::write(&good, shipped("extra/inspect-part.xml")).unwrap();
    let out = kitfleet(push_args(fleet, &endpoint, &good)).await;
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("accepted: inspect-part v1 "),
        "{}",
        text(&out)
    );
    assert!(
        stdout.contains("waiting up to 60 s for 2 alive cell(s)"),
        "{}",
        text(&out)
    );
    for cell in ["c1", "c2"] {
        assert!(
            stdout.contains(&format!("{cell}: applied inspect-part v1 after ")),
            "{}",
            text(&out)
        );
    }
    let pushed = kb.current().await;
    let pushed_doc = pushed.documents["inspect-part"].clone();
    assert_eq!(pushed_doc.origin, "cli-test@loopback");
    for cell in &cells {
        // The CLI saw the ack, and an ack is only sent once the set is in force.
        let now = cell.link.applied().unwrap();
        assert_eq!(now.hash, pushed.hash);
        assert!(cell.handle.read().unwrap().action("inspect-part").is_some());
    }

    // An invalid push: rejected with file:line:col, exit code 1, nothing changes anywhere.
    let broken = shipped("extra/inspect-part.xml").replace(
        "<Precondition predicate=\"part-is-inspected\">",
        "<Precondition predicate=\"part-is-frobbed\">",
    );
    let line = broken
        .lines()
        .position(|l| l.contains("part-is-frobbed"))
        .unwrap()
        + 1;
    let bad = dir.path().join("inspect-part-broken.xml");
    std::fs::write(&bad, &broken).unwrap();
    let out = kitfleet(push_args(fleet, &endpoint, &bad)).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("rejected: nothing changed"),
        "{}",
        text(&out)
    );
    let located = format!("{}:{line}:", bad.display());
    let error_line = stderr
        .lines()
        .find(|l| l.starts_with(&located))
        .unwrap_or_else(|| panic!("no {located}COL: error in\n{}", text(&out)));
    let column = error_line[located.len()..].split(':').next().unwrap();
    assert!(
        column.parse::<u32>().is_ok_and(|c| c > 0),
        "column in {error_line:?}"
    );
    assert!(error_line.contains("part-is-frobbed"), "{error_line}");
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("applied"),
        "{}",
        text(&out)
    );
    assert_eq!(kb.current().await.hash, pushed.hash);
    assert_eq!(kb.store().versions("inspect-part").await.unwrap().len(), 1);
    for cell in &cells {
        let now = cell.link.applied().unwrap();
        assert_eq!(now.hash, pushed.hash, "the cell keeps the old version");
        assert_eq!(now.documents["inspect-part"].version, pushed_doc.version);
        assert_eq!(
            now.documents["inspect-part"].content_hash,
            pushed_doc.content_hash
        );
    }

    for cell in cells {
        cell.link.close().await.unwrap();
    }
    kb.stop().await;
    session.close().await.unwrap();
}
