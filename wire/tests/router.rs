//! The multi-host topology on one machine: a router, and services that connect only to it.

use std::time::Duration;

use wire::config::loopback_endpoint;
use wire::msg::{self, SkillApplied};
use wire::{FleetKeys, Mode, ZenohArgs, session};
use zenoh::sample::SampleKind;

const WAIT: Duration = Duration::from_secs(20);

/// A service's args: no listener, connect to the router, no multicast (the defaults).
fn via(mode: Mode, router: &str) -> zenoh::Config {
    ZenohArgs {
        mode: Some(mode),
        connect: vec![router.to_string()],
        ..Default::default()
    }
    .to_config()
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_peer_and_a_client_talk_through_a_router_only() {
    let router = ZenohArgs {
        mode: Some(Mode::Router),
        listen: vec![loopback_endpoint(0)],
        ..Default::default()
    };
    let router = session::open(router.to_config().unwrap()).await.unwrap();
    let endpoint = test_peers::bus::endpoint_of(&router).await;
    let cell = session::open(via(Mode::Peer, &endpoint)).await.unwrap();
    let operator = session::open(via(Mode::Client, &endpoint)).await.unwrap();
    let keys = FleetKeys::new("router-test").unwrap();

    let watcher = operator
        .liveliness()
        .declare_subscriber(keys.alive_cells())
        .history(true)
        .await
        .unwrap();
    let acks = operator
        .declare_subscriber(keys.cells_acks())
        .await
        .unwrap();
    let token = cell
        .liveliness()
        .declare_token(keys.alive_cell("c1").unwrap())
        .await
        .unwrap();
    let seen = tokio::time::timeout(WAIT, watcher.recv_async())
        .await
        .unwrap()
        .unwrap();
    assert_eq!(seen.kind(), SampleKind::Put);

    let publisher = cell
        .declare_publisher(keys.cell_acks("c1").unwrap())
        .await
        .unwrap();
    session::wait_for_subscribers(&publisher, WAIT)
        .await
        .unwrap();
    let ack = SkillApplied {
        cell: "c1".into(),
        skill: "inspect-part".into(),
        version: 1,
        ..Default::default()
    };
    publisher.put(msg::encode(&ack)).await.unwrap();
    let sample = tokio::time::timeout(WAIT, acks.recv_async())
        .await
        .unwrap()
        .unwrap();
    assert_eq!(
        msg::decode_payload::<SkillApplied>(sample.payload()).unwrap(),
        ack
    );

    drop(token);
    let lost = tokio::time::timeout(WAIT, watcher.recv_async())
        .await
        .unwrap()
        .unwrap();
    assert_eq!(lost.kind(), SampleKind::Delete);
    operator.close().await.unwrap();
    cell.close().await.unwrap();
    router.close().await.unwrap();
}

/// One of the example files shipped in `wire/zenoh/`.
fn example(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("zenoh")
        .join(name)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_example_files_with_endpoint_flags_make_a_working_fleet() {
    // The flags replace the files' endpoints, as `--listen` and `--connect` do on a real host.
    let router = ZenohArgs {
        config_file: Some(example("router.json5")),
        listen: vec![loopback_endpoint(0)],
        ..Default::default()
    };
    let router = session::open(router.to_config().unwrap()).await.unwrap();
    let endpoint = test_peers::bus::endpoint_of(&router).await;
    let service = ZenohArgs {
        config_file: Some(example("cell.json5")),
        connect: vec![endpoint.clone()],
        ..Default::default()
    };
    let operator = ZenohArgs {
        mode: Some(Mode::Client),
        ..service.clone()
    };
    let service = session::open(service.to_config().unwrap()).await.unwrap();
    let operator = session::open(operator.to_config().unwrap()).await.unwrap();
    let keys = FleetKeys::new("files-test").unwrap();
    let token = service
        .liveliness()
        .declare_token(keys.alive_kb())
        .await
        .unwrap();
    session::wait_for_alive(&operator, &keys.alive_kb(), WAIT)
        .await
        .unwrap();
    drop(token);
    operator.close().await.unwrap();
    service.close().await.unwrap();
    router.close().await.unwrap();
}
