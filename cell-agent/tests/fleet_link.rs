//! A cell's FleetLink against a real kb-store on loopback (SQLite tempfile): liveliness, skill
//! acks, rejected pushes, late joiners, status and events.

use std::sync::{Arc, RwLock};

use cell_agent::buildkit::SkillHandle;
use cell_agent::fleet::FleetLink;
use kb_client::KbClient;
use kb_store::{KbServer, ServeOptions, Store};
use ontology::skill::SkillSet;
use test_peers::bus::{connector, listener};
use test_peers::skills::{push_one as push_of, shipped};
use test_peers::wait::{WAIT, within};
use wire::{FleetKeys, msg};
use zenoh::Session;
use zenoh::sample::SampleKind;

async fn start_kb(session: &Session, keys: &FleetKeys, dir: &std::path::Path) -> KbServer {
    let url = format!("sqlite://{}", dir.join("kb.db").display());
    let store = Store::open(&url).await.unwrap();
    KbServer::start(
        session.clone(),
        keys.clone(),
        store,
        ServeOptions::default(),
    )
    .await
    .unwrap()
}

fn accepted(reply: &msg::SkillPushReply) -> &[msg::SkillDocument] {
    match &reply.outcome {
        Some(msg::skill_push_reply::Outcome::Accepted(a)) => &a.skills,
        other => panic!("push not accepted: {other:?}"),
    }
}

fn empty_handle() -> SkillHandle {
    Arc::new(RwLock::new(Arc::new(SkillSet::default())))
}

fn has_action(handle: &SkillHandle, name: &str) -> bool {
    handle.read().unwrap().action(name).is_some()
}

/// Receive acks until one for `skill` arrives.
async fn ack_for(
    acks: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    skill: &str,
) -> msg::SkillApplied {
    within(&format!("the ack of {skill}"), async {
        loop {
            let s = acks.recv_async().await.unwrap();
            let ack: msg::SkillApplied = msg::decode_payload(s.payload()).unwrap();
            if ack.skill == skill {
                return ack;
            }
        }
    })
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pushed_skill_is_swapped_in_and_acked_a_rejected_one_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let keys = FleetKeys::new("fleet-link-acks").unwrap();
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, dir.path()).await;
    // Peers with gossip off do not route between each other through a third: the observer
    // (and the operator pushing) is the kb-store's own session, which the cell connects to.
    let observer = kb_session.clone();
    let acks = observer
        .declare_subscriber(keys.cell_acks("c1").unwrap())
        .await
        .unwrap();
    let alive = observer
        .liveliness()
        .declare_subscriber(keys.alive_cell("c1").unwrap())
        .history(true)
        .await
        .unwrap();

    let cell = connector(&endpoint).await;
    let handle = empty_handle();
    let link = FleetLink::start(&cell, &keys, "c1", Arc::clone(&handle))
        .await
        .unwrap();
    let token = within("the cell's liveliness token", alive.recv_async())
        .await
        .unwrap();
    assert_eq!(token.kind(), SampleKind::Put);
    assert_eq!(token.key_expr().as_str(), keys.alive_cell("c1").unwrap());

    // The shipped set first (its acks may precede the observer's subscription reaching the
    // cell, so only the swap is checked).
    let mut applied = link.watch_applied();
    let first = within("the shipped set", applied.wait_for(|s| s.is_some()))
        .await
        .unwrap()
        .clone()
        .unwrap();
    assert_eq!(first.hash, kb.current().await.hash);
    // BuildKit's events name the set exactly as kb-store does.
    assert_eq!(first.set.hash(), first.hash);
    assert!(!first.documents.contains_key("inspect-part"));

    // A valid push: swapped into the handle, acked with its version and content hash.
    let client = KbClient::new(observer.clone(), keys.clone());
    let reply = client
        .push(&push_of(
            "inspect-part.xml",
            shipped("extra/inspect-part.xml"),
        ))
        .await
        .unwrap();
    let pushed = accepted(&reply)
        .iter()
        .find(|d| d.name == "inspect-part")
        .unwrap()
        .clone();
    let ack = ack_for(&acks, "inspect-part").await;
    assert_eq!(ack.cell, "c1");
    assert_eq!(ack.version, pushed.version);
    assert_eq!(ack.content_hash, pushed.content_hash);
    assert!(has_action(&handle, "inspect-part"));
    let with_inspect = link.applied().unwrap();
    assert_eq!(
        with_inspect.documents["inspect-part"].version,
        pushed.version
    );

    // An invalid push is rejected, and nothing reaches the cell: the next set it applies is
    // the following valid push, with inspect-part as it was.
    let broken = shipped("extra/inspect-part.xml").replace(
        "<Precondition predicate=\"part-is-inspected\">",
        "<Precondition predicate=\"part-is-frobbed\">",
    );
    let reply = client
        .push(&push_of("inspect-part.xml", broken))
        .await
        .unwrap();
    assert!(
        matches!(
            reply.outcome,
            Some(msg::skill_push_reply::Outcome::Rejected(_))
        ),
        "{reply:?}"
    );
    assert_eq!(link.applied().unwrap().hash, with_inspect.hash);
    let constants_v2 = shipped("constants.xml").replace(
        "</SkillDocument>",
        "  <SystemConstant name=\"SPARE\" valueType=\"Integer\" value=\"0\" description=\"a test constant\"/>\n</SkillDocument>",
    );
    let reply = client
        .push(&push_of("constants.xml", constants_v2))
        .await
        .unwrap();
    let constants = accepted(&reply)[0].clone();
    let next = within("the next ack", acks.recv_async()).await.unwrap();
    let next: msg::SkillApplied = msg::decode_payload(next.payload()).unwrap();
    assert_eq!(
        (next.skill.as_str(), next.version),
        ("constants", constants.version),
        "the rejected push must not have produced an ack"
    );
    let now = link.applied().unwrap();
    assert_eq!(
        now.documents["inspect-part"].content_hash,
        pushed.content_hash
    );
    assert!(has_action(&handle, "inspect-part"));
    assert!(handle.read().unwrap().constant("SPARE").is_some());

    // Closing the link withdraws the token.
    link.close().await.unwrap();
    let gone = within("the token's removal", alive.recv_async())
        .await
        .unwrap();
    assert_eq!(gone.kind(), SampleKind::Delete);

    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_late_link_gets_the_current_set_and_publishes_status_and_events() {
    let dir = tempfile::tempdir().unwrap();
    let keys = FleetKeys::new("fleet-link-late").unwrap();
    let (kb_session, endpoint) = listener().await;
    let kb = start_kb(&kb_session, &keys, dir.path()).await;
    let reply = kb
        .push(&push_of(
            "inspect-part.xml",
            shipped("extra/inspect-part.xml"),
        ))
        .await;
    accepted(&reply);
    let current = kb.current().await;
    assert!(current.documents.contains_key("inspect-part"));

    let cell = connector(&endpoint).await;
    let handle = empty_handle();
    let link = FleetLink::start(&cell, &keys, "late", Arc::clone(&handle))
        .await
        .unwrap();
    let mut applied = link.watch_applied();
    let got = within("the current set", applied.wait_for(|s| s.is_some()))
        .await
        .unwrap()
        .clone()
        .unwrap();
    assert_eq!(got.hash, current.hash);
    assert!(has_action(&handle, "inspect-part"));

    // Status carries the applied versions and hash; events go out as they are emitted.
    let status_sub = kb_session
        .declare_subscriber(keys.cell_status("late").unwrap())
        .await
        .unwrap();
    let events_sub = kb_session
        .declare_subscriber(keys.cell_events("late").unwrap())
        .await
        .unwrap();
    let probe = cell
        .declare_publisher(keys.cell_events("late").unwrap())
        .await
        .unwrap();
    within(
        "the observer's subscriptions",
        wire::session::wait_for_subscribers(&probe, WAIT),
    )
    .await
    .unwrap();
    drop(probe);
    let probe = cell
        .declare_publisher(keys.cell_status("late").unwrap())
        .await
        .unwrap();
    wire::session::wait_for_subscribers(&probe, WAIT)
        .await
        .unwrap();
    drop(probe);

    link.publish_status(msg::CellStatus {
        state: msg::CellState::Building as i32,
        kit_design: "kit-a".into(),
        ..Default::default()
    })
    .await
    .unwrap();
    let status = loop {
        let s = within("a status", status_sub.recv_async()).await.unwrap();
        let status: msg::CellStatus = msg::decode_payload(s.payload()).unwrap();
        if status.kit_design == "kit-a" {
            break status;
        }
    };
    assert_eq!(status.cell, "late");
    assert_eq!(status.state(), msg::CellState::Building);
    assert_eq!(status.skill_set_hash, current.hash);
    assert_eq!(
        status.skill_versions["inspect-part"],
        current.documents["inspect-part"].version
    );

    let sink = link.event_sink();
    for step in 0..3 {
        sink.emit(msg::BuildKitEvent {
            cell: "late".into(),
            step_index: step,
            action: "take-part".into(),
            ..Default::default()
        });
    }
    // Closing publishes what is still queued before it leaves.
    link.close().await.unwrap();
    for step in 0..3 {
        let s = within("an event", events_sub.recv_async()).await.unwrap();
        let event: msg::BuildKitEvent = msg::decode_payload(s.payload()).unwrap();
        assert_eq!(event.step_index, step, "events arrive in order");
    }

    kb.stop().await;
    cell.close().await.unwrap();
    kb_session.close().await.unwrap();
}
