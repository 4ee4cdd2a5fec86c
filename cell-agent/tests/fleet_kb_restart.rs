//! kb-store killed and restarted under running cells, on a SQLite file and on PostgreSQL.
//!
//! Topology: an observer peer listens on its own port and stays up throughout; kb-store
//! listens on another port and also connects to the observer; every cell has its own session
//! connected to both. Peers with gossip off do not route for each other, so the observer sees
//! each cell's acks and status directly, whether kb-store is up or not, and a cell's only way
//! to kb-store is kb-store's own endpoint, which its session redials after the restart.

use std::collections::BTreeMap;
use std::sync::{Arc, RwLock};

use cell_agent::buildkit::SkillHandle;
use cell_agent::fleet::FleetLink;
use kb_client::{KbClient, VersionedSet};
use kb_store::{KbServer, ServeOptions, Store};
use ontology::skill::SkillSet;
use test_peers::skills::{push_one as push_of, shipped};
use test_peers::wait::{WAIT, within};
use wire::{FleetKeys, msg};
use zenoh::Session;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};

const CELLS: [&str; 3] = ["r1", "r2", "r3"];

async fn open(listen: Option<u16>, connect: &[String]) -> Session {
    let config = wire::config::loopback(listen, connect).unwrap();
    wire::session::open(config).await.unwrap()
}

fn accepted(reply: &msg::SkillPushReply) -> Vec<msg::SkillDocument> {
    match &reply.outcome {
        Some(msg::skill_push_reply::Outcome::Accepted(a)) => a.skills.clone(),
        other => panic!("push not accepted: {other:?}"),
    }
}

/// A running kb-store: its own session (listening on `port`, connected to the observer).
struct Kb {
    server: KbServer,
    session: Session,
}

impl Kb {
    async fn start(url: &str, port: u16, observer: &str, keys: &FleetKeys) -> Kb {
        let session = open(Some(port), &[observer.to_string()]).await;
        let store = Store::open(url).await.unwrap();
        let server = KbServer::start(
            session.clone(),
            keys.clone(),
            store,
            ServeOptions::default(),
        )
        .await
        .unwrap();
        Kb { server, session }
    }

    /// Kill it: undeclare everything, close the store's pool and the Zenoh session.
    async fn kill(self) {
        let store = self.server.store().clone();
        self.server.stop().await;
        store.close().await;
        self.session.close().await.unwrap();
    }
}

struct Cell {
    name: &'static str,
    link: FleetLink,
    handle: SkillHandle,
    session: Session,
}

impl Cell {
    fn applied(&self) -> Arc<VersionedSet> {
        self.link.applied().expect("the cell has a skill set")
    }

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

/// Every version of every skill in the store, as (version, content hash, origin) by name.
async fn stored(store: &Store) -> BTreeMap<String, Vec<(u64, String, String)>> {
    let mut all = BTreeMap::new();
    for latest in store.latest().await.unwrap() {
        let versions = store.versions(&latest.name).await.unwrap();
        all.insert(
            latest.name.clone(),
            versions
                .into_iter()
                .map(|v| (v.version, v.content_hash, v.origin))
                .collect(),
        );
    }
    all
}

/// Acks seen by the observer, per cell, in the order each cell sent them.
async fn next_ack(acks: &Subscriber<FifoChannelHandler<Sample>>, what: &str) -> msg::SkillApplied {
    let sample = within(what, acks.recv_async()).await.unwrap();
    msg::decode_payload(sample.payload()).unwrap()
}

async fn restart_case(url: &str, fleet: &str) {
    let keys = FleetKeys::new(fleet).unwrap();
    let (observer, observer_ep) = test_peers::bus::listener().await;
    // kb-store comes back on the same port, so it is chosen before kb-store first starts.
    let kb_port = test_peers::free_port();
    let kb_ep = wire::config::loopback_endpoint(kb_port);
    let acks = observer
        .declare_subscriber(keys.cells_acks())
        .await
        .unwrap();
    let status = observer
        .declare_subscriber(keys.cells_status())
        .await
        .unwrap();
    let kb_alive = observer
        .liveliness()
        .declare_subscriber(keys.alive_kb())
        .history(true)
        .await
        .unwrap();

    let kb = Kb::start(url, kb_port, &observer_ep, &keys).await;
    let token = within("kb-store's token", kb_alive.recv_async())
        .await
        .unwrap();
    assert_eq!(token.kind(), SampleKind::Put);
    let mut cells = Vec::new();
    for name in CELLS {
        let session = open(None, &[kb_ep.clone(), observer_ep.clone()]).await;
        let handle: SkillHandle = Arc::new(RwLock::new(Arc::new(SkillSet::default())));
        let link = FleetLink::start(&session, &keys, name, Arc::clone(&handle))
            .await
            .unwrap();
        cells.push(Cell {
            name,
            link,
            handle,
            session,
        });
    }
    let shipped_hash = kb.server.current().await.hash.clone();
    for cell in &cells {
        cell.applied_when("the shipped set", |s| s.hash == shipped_hash)
            .await;
    }

    // Push inspect-part; every cell applies and acks it.
    let client = KbClient::new(observer.clone(), keys.clone());
    let reply = client
        .push(&push_of(
            "inspect-part.xml",
            shipped("extra/inspect-part.xml"),
        ))
        .await
        .unwrap();
    let inspect = accepted(&reply)[0].clone();
    assert_eq!(
        (inspect.name.as_str(), inspect.version),
        ("inspect-part", 1)
    );
    let mut waiting: Vec<&str> = CELLS.to_vec();
    while !waiting.is_empty() {
        let ack = next_ack(&acks, "the inspect-part acks").await;
        if ack.skill == "inspect-part" {
            assert_eq!(ack.version, inspect.version);
            assert_eq!(ack.content_hash, inspect.content_hash);
            waiting.retain(|c| *c != ack.cell);
        }
    }
    let before_hash = kb.server.current().await.hash.clone();
    let before_store = stored(kb.server.store()).await;
    assert_eq!(before_store["inspect-part"].len(), 1);
    for cell in &cells {
        assert_eq!(cell.applied().hash, before_hash);
    }

    // Kill kb-store; the observer sees its token go.
    kb.kill().await;
    let gone = within("kb-store's token to go", kb_alive.recv_async())
        .await
        .unwrap();
    assert_eq!(gone.kind(), SampleKind::Delete);

    // While it is down every cell keeps its set and goes on publishing status with it.
    for cell in &cells {
        assert_eq!(cell.applied().hash, before_hash);
        assert!(cell.handle.read().unwrap().action("inspect-part").is_some());
        cell.link
            .publish_status(msg::CellStatus {
                state: msg::CellState::Building as i32,
                kit_design: "kb-down".into(),
                ..Default::default()
            })
            .await
            .unwrap();
    }
    let mut reported: Vec<&str> = CELLS.to_vec();
    while !reported.is_empty() {
        let s = within("a status while kb-store is down", status.recv_async())
            .await
            .unwrap();
        let s: msg::CellStatus = msg::decode_payload(s.payload()).unwrap();
        if s.kit_design == "kb-down" {
            assert_eq!(s.skill_set_hash, before_hash, "{}", s.cell);
            assert_eq!(s.skill_versions["inspect-part"], inspect.version);
            reported.retain(|c| *c != s.cell);
        }
    }

    // Restart on the same store and port: nothing pushed before is lost.
    let kb = Kb::start(url, kb_port, &observer_ep, &keys).await;
    let back = within("kb-store's token again", kb_alive.recv_async())
        .await
        .unwrap();
    assert_eq!(back.kind(), SampleKind::Put);
    assert_eq!(stored(kb.server.store()).await, before_store);
    assert_eq!(kb.server.current().await.hash, before_hash);
    // Each cell's session redials kb-store's endpoint by itself; once it sees the token its
    // feed resyncs the whole set.
    for cell in &cells {
        within(
            "the cell to see kb-store again",
            wire::session::wait_for_alive(&cell.session, &keys.alive_kb(), WAIT),
        )
        .await
        .unwrap();
    }

    // A new push after the restart reaches and is acked by every cell, and it is the first
    // thing each cell acks since the restart: the resync changed no version.
    let reply = client
        .push(&push_of("constants.xml", constants_v2()))
        .await
        .unwrap();
    let constants = accepted(&reply)[0].clone();
    assert_eq!(
        (constants.name.as_str(), constants.version),
        ("constants", 2),
        "versions continue from the stored ones"
    );
    let mut waiting: Vec<&str> = CELLS.to_vec();
    while !waiting.is_empty() {
        let ack = next_ack(&acks, "the acks after the restart").await;
        assert_eq!(
            (ack.skill.as_str(), ack.version),
            ("constants", constants.version),
            "{} acked something else first: {ack:?}",
            ack.cell
        );
        assert_eq!(ack.content_hash, constants.content_hash);
        waiting.retain(|c| *c != ack.cell);
    }
    let after = kb.server.current().await;
    for cell in &cells {
        let now = cell.applied();
        assert_eq!(now.hash, after.hash, "{}", cell.name);
        let mut expected = before_store
            .iter()
            .map(|(n, v)| (n.clone(), v.last().unwrap().0))
            .collect::<BTreeMap<_, _>>();
        expected.insert("constants".into(), constants.version);
        assert_eq!(now.versions(), expected, "{}", cell.name);
        assert!(cell.handle.read().unwrap().constant("SPARE").is_some());
        assert!(cell.handle.read().unwrap().action("inspect-part").is_some());
    }

    for cell in cells {
        cell.link.close().await.unwrap();
        cell.session.close().await.unwrap();
    }
    kb.kill().await;
    observer.close().await.unwrap();
}

/// `constants.xml` with one more constant: a valid change.
fn constants_v2() -> String {
    shipped("constants.xml").replace(
        "</SkillDocument>",
        "  <SystemConstant name=\"SPARE\" valueType=\"Integer\" value=\"0\" description=\"a test constant\"/>\n</SkillDocument>",
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kb_store_restart_on_sqlite_loses_nothing_and_cells_keep_going() {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("kb.db").display());
    restart_case(&url, "kb-restart-sqlite").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kb_store_restart_on_postgres_loses_nothing_and_cells_keep_going() {
    let pg = test_peers::postgres::PgServer::start();
    restart_case(&pg.url(), "kb-restart-pg").await;
}
