//! Two real Zenoh sessions on loopback, configured by `wire::config::loopback`, talking over
//! the fleet's keys with the fleet's messages.

use std::time::Duration;

use test_peers::wait::{WAIT, within};
use wire::config::loopback;
use wire::msg::{self, CellState, CellStatus, PlanReply, PlanRequest, PlanStep};
use wire::{FleetKey, FleetKeys, session};
use zenoh::Session;
use zenoh::sample::SampleKind;

/// A listening session and one connected to it.
async fn pair() -> (Session, Session, u16) {
    let (a, endpoint) = test_peers::bus::listener().await;
    let port = test_peers::bus::port_of(&endpoint);
    let b = test_peers::bus::connector(&endpoint).await;
    (a, b, port)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn put_reaches_a_wildcard_subscriber_as_a_decodable_message() {
    let (a, b, _) = pair().await;
    let keys = FleetKeys::new("put-test").unwrap();
    let subscriber = a.declare_subscriber(keys.cells_status()).await.unwrap();
    let publisher = b
        .declare_publisher(keys.cell_status("c1").unwrap())
        .await
        .unwrap();
    session::wait_for_subscribers(&publisher, WAIT)
        .await
        .unwrap();
    let status = CellStatus {
        cell: "c1".into(),
        state: CellState::Idle as i32,
        kits_built: 4,
        ..Default::default()
    };
    publisher.put(msg::encode(&status)).await.unwrap();
    let sample = within("status sample", subscriber.recv_async())
        .await
        .unwrap();
    let key = keys.parse(sample.key_expr().as_str()).unwrap();
    assert_eq!(key, FleetKey::CellStatus("c1".into()));
    let got: CellStatus = msg::decode_payload(sample.payload()).unwrap();
    assert_eq!(got, status);
    a.close().await.unwrap();
    b.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn get_is_answered_by_a_queryable() {
    let (a, b, _) = pair().await;
    let keys = FleetKeys::new("query-test").unwrap();
    let queryable = a.declare_queryable(keys.plans_all()).await.unwrap();
    let served_keys = keys.clone();
    let server = tokio::spawn(async move {
        let query = queryable.recv_async().await.unwrap();
        let design = match served_keys.parse(query.key_expr().as_str()).unwrap() {
            FleetKey::Plan(design) => design,
            other => panic!("unexpected key {other:?}"),
        };
        let request: PlanRequest = msg::decode_payload(query.payload().unwrap()).unwrap();
        assert_eq!(request.kit_design, design);
        let reply = PlanReply {
            kit_design: design,
            steps: vec![PlanStep {
                index: 0,
                action: "take-part".into(),
                args: vec!["robot-1".into()],
            }],
            from_library: true,
            ..Default::default()
        };
        query
            .reply(query.key_expr().clone(), msg::encode(&reply))
            .await
            .unwrap();
    });
    let request = PlanRequest {
        kit_design: "kit-a".into(),
        cell: "c1".into(),
        ..Default::default()
    };
    // The queryable is declared on `a` before `b` asks; retry until the declaration has
    // propagated, since a get with no queryable simply ends with no reply.
    let reply = within("plan reply", async {
        loop {
            let replies = b
                .get(keys.plan("kit-a").unwrap())
                .payload(msg::encode(&request))
                .timeout(WAIT)
                .await
                .unwrap();
            if let Ok(reply) = replies.recv_async().await {
                break reply;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
    .await;
    let sample = reply.result().unwrap();
    let plan: PlanReply = msg::decode_payload(sample.payload()).unwrap();
    assert!(plan.from_library);
    assert_eq!(plan.steps[0].action, "take-part");
    server.await.unwrap();
    a.close().await.unwrap();
    b.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn liveliness_token_appears_and_disappears_when_its_session_closes() {
    let (a, b, _) = pair().await;
    let keys = FleetKeys::new("alive-test").unwrap();
    let watcher = a
        .liveliness()
        .declare_subscriber(keys.alive_all())
        .history(true)
        .await
        .unwrap();
    let _token = b
        .liveliness()
        .declare_token(keys.alive_cell("c9").unwrap())
        .await
        .unwrap();
    let appeared = within("token put", watcher.recv_async()).await.unwrap();
    assert_eq!(appeared.kind(), SampleKind::Put);
    let key = keys.parse(appeared.key_expr().as_str()).unwrap();
    assert_eq!(key.cell(), Some("c9"));
    b.close().await.unwrap();
    let gone = within("token delete", watcher.recv_async()).await.unwrap();
    assert_eq!(gone.kind(), SampleKind::Delete);
    assert_eq!(gone.key_expr().as_str(), keys.alive_cell("c9").unwrap());
    a.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connector_reaches_a_listener_that_restarts_on_the_same_port() {
    // The kb-store restart case: agents connect to kb-store's endpoint; kb-store goes away and
    // comes back on the same port; the agents' sessions reconnect by themselves.
    let (a, b, port) = pair().await;
    let keys = FleetKeys::new("restart-test").unwrap();
    let watcher = b
        .liveliness()
        .declare_subscriber(keys.alive_kb())
        .history(true)
        .await
        .unwrap();
    let _first = a.liveliness().declare_token(keys.alive_kb()).await.unwrap();
    let up = within("first token", watcher.recv_async()).await.unwrap();
    assert_eq!(up.kind(), SampleKind::Put);
    a.close().await.unwrap();
    let down = within("first token's loss", watcher.recv_async())
        .await
        .unwrap();
    assert_eq!(down.kind(), SampleKind::Delete);
    let a2 = session::open(loopback(Some(port), &[]).unwrap())
        .await
        .unwrap();
    let _second = a2
        .liveliness()
        .declare_token(keys.alive_kb())
        .await
        .unwrap();
    let again = within("token after restart", watcher.recv_async())
        .await
        .unwrap();
    assert_eq!(again.kind(), SampleKind::Put);
    session::wait_for_alive(&b, &keys.alive_kb(), WAIT)
        .await
        .unwrap();
    a2.close().await.unwrap();
    b.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn waiting_for_a_token_nobody_declares_is_a_timeout_naming_the_key() {
    let (a, b, _) = pair().await;
    let err = session::wait_for_alive(&a, "kitfleet/none/alive/kb", Duration::from_millis(200))
        .await
        .unwrap_err();
    assert!(err.to_string().contains("kitfleet/none/alive/kb"), "{err}");
    a.close().await.unwrap();
    b.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn late_subscriber_gets_every_cached_skill_under_the_fleet_config() {
    // The late-joiner case: kb-store publishes each skill with a one-sample cache; a cell that
    // subscribes afterwards to `kb/skills/**` with history gets the current set.
    use zenoh_ext::{
        AdvancedPublisherBuilderExt, AdvancedSubscriberBuilderExt, CacheConfig, HistoryConfig,
    };
    let (kb, cell, _) = pair().await;
    let keys = FleetKeys::new("late-test").unwrap();
    let mut publishers = Vec::new();
    for (name, version) in [("place-part", 2), ("inspect-part", 1)] {
        let publisher = kb
            .declare_publisher(keys.skill(name).unwrap())
            .cache(CacheConfig::default().max_samples(1))
            .publisher_detection()
            .await
            .unwrap();
        let doc = msg::SkillDocument {
            name: name.into(),
            version,
            ..Default::default()
        };
        publisher.put(msg::encode(&doc)).await.unwrap();
        publishers.push(publisher);
    }
    let subscriber = cell
        .declare_subscriber(keys.skills_all())
        .history(HistoryConfig::default().detect_late_publishers())
        .await
        .unwrap();
    let mut got = std::collections::BTreeMap::new();
    while got.len() < 2 {
        let sample = within("cached skill", subscriber.recv_async())
            .await
            .unwrap();
        let doc: msg::SkillDocument = msg::decode_payload(sample.payload()).unwrap();
        assert_eq!(
            keys.parse(sample.key_expr().as_str()).unwrap(),
            FleetKey::Skill(doc.name.clone())
        );
        got.insert(doc.name, doc.version);
    }
    assert_eq!(
        got,
        [
            ("inspect-part".to_string(), 1),
            ("place-part".to_string(), 2)
        ]
        .into()
    );
    kb.close().await.unwrap();
    cell.close().await.unwrap();
}

/// Past Zenoh's `max_message_size` (issue "Hostile and heavy input", a payload over 32 MiB):
/// the receiver drops the message, not the link or the process, and the next message arrives.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_put_and_a_query_past_the_transport_limit_are_dropped_and_the_link_carries_the_next() {
    let (a, b, _) = pair().await;
    let keys = FleetKeys::new("oversize-test").unwrap();
    let key = keys.cell_status("c1").unwrap();
    let subscriber = a.declare_subscriber(&key).await.unwrap();
    let queryable = a.declare_queryable(keys.orchestrator_kits()).await.unwrap();
    let publisher = b.declare_publisher(&key).await.unwrap();
    session::wait_for_subscribers(&publisher, WAIT)
        .await
        .unwrap();
    let huge = vec![0x5a_u8; wire::limits::MAX_MESSAGE_SIZE + (8 << 20)];

    publisher.put(huge.clone()).await.unwrap();
    // A put's congestion control is Drop: while the huge one fills the sender's queue a small
    // one may be dropped there, so it is put again until one arrives.
    let first = within("a put after the huge one", async {
        loop {
            publisher.put(b"small".to_vec()).await.unwrap();
            if let Ok(Ok(sample)) =
                tokio::time::timeout(Duration::from_millis(500), subscriber.recv_async()).await
            {
                return sample;
            }
        }
    })
    .await;
    assert_eq!(
        first.payload().to_bytes().as_ref(),
        b"small",
        "the huge put was delivered"
    );

    let answer = tokio::spawn(async move {
        let mut sizes = Vec::new();
        while let Ok(query) = queryable.recv_async().await {
            let size = query.payload().map_or(0, |p| p.len());
            sizes.push(size);
            query
                .reply(query.key_expr().clone(), size.to_string())
                .await
                .unwrap();
            if size < 1024 {
                return sizes;
            }
        }
        sizes
    });
    let replies = b
        .get(keys.orchestrator_kits())
        .payload(huge)
        .timeout(Duration::from_secs(2))
        .await
        .unwrap();
    // Zenoh ends a query nobody answered with a timeout error reply.
    while let Ok(reply) = replies.recv_async().await {
        assert!(reply.result().is_err(), "the huge query was answered");
    }
    let replies = b
        .get(keys.orchestrator_kits())
        .payload(b"small".to_vec())
        .timeout(WAIT)
        .await
        .unwrap();
    let reply = within("the answer to the small query", replies.recv_async())
        .await
        .unwrap();
    assert_eq!(
        reply.result().unwrap().payload().try_to_string().unwrap(),
        "5"
    );
    assert_eq!(within("the queryable", answer).await.unwrap(), vec![5]);
    b.close().await.unwrap();
    a.close().await.unwrap();
}
