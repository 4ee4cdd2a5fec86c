//! The generated policy on a real router, with real mutual TLS on loopback: who may connect,
//! put, subscribe and query.

use std::time::Duration;

use trust::{Identity, KeysDir};
use wire::FleetKeys;

const FLEET: &str = "acl";

fn keys(dir: &std::path::Path) -> KeysDir {
    KeysDir::init(
        dir,
        FLEET,
        &[
            Identity::Router("main".into()),
            Identity::KbStore,
            Identity::Cell("c1".into()),
            Identity::Cell("c2".into()),
            Identity::Monitor("m".into()),
        ],
        &[],
    )
    .unwrap()
}

/// A router listening on a port the OS picks, enforcing the roster's policy; and where.
async fn router(dir: &KeysDir) -> (zenoh::Session, String) {
    let mut config = wire::config::loopback(Some(0), &[]).unwrap();
    config.insert_json5("mode", r#""router""#).unwrap();
    let acl = trust::policy::access_control(&dir.roster().unwrap()).unwrap();
    let tls = dir.tls(&Identity::Router("main".into())).unwrap();
    wire::tls::secure(&mut config, &tls, Some(&acl)).unwrap();
    let session = zenoh::open(config).await.unwrap();
    let locator = session
        .info()
        .locators()
        .await
        .into_iter()
        .find(|l| l.as_str().starts_with("tls/"))
        .expect("a tls locator");
    (session, locator.to_string())
}

async fn client(endpoint: &str, tls: &wire::TlsFiles) -> zenoh::Result<zenoh::Session> {
    let mut config = wire::config::loopback(None, &[endpoint.to_string()]).unwrap();
    config.insert_json5("mode", r#""client""#).unwrap();
    wire::tls::secure(&mut config, tls, None).unwrap();
    zenoh::open(config).await
}

async fn received(
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) -> Vec<String> {
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut out = Vec::new();
    while let Ok(Some(s)) = sub.try_recv() {
        out.push(s.key_expr().to_string());
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_policy_lets_each_identity_do_its_part_only() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = keys(tmp.path());
    let (_router, endpoint) = router(&dir).await;
    let fk = FleetKeys::new(FLEET).unwrap();

    let monitor = client(
        &endpoint,
        &(dir.tls(&Identity::Monitor("m".into())).unwrap()),
    )
    .await
    .unwrap();
    let kb = client(&endpoint, &(dir.tls(&Identity::KbStore).unwrap()))
        .await
        .unwrap();
    let c2 = client(&endpoint, &(dir.tls(&Identity::Cell("c2".into())).unwrap()))
        .await
        .unwrap();
    let sub = monitor.declare_subscriber(fk.all()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;

    kb.put(fk.skill("s").unwrap(), "doc").await.unwrap();
    // Another session of the same monitor: a session's own puts reach its own subscribers
    // without crossing the router.
    let monitor2 = client(
        &endpoint,
        &(dir.tls(&Identity::Monitor("m".into())).unwrap()),
    )
    .await
    .unwrap();
    monitor2
        .put(fk.skill("forged").unwrap(), "doc")
        .await
        .unwrap();
    c2.put(fk.cell_kits("c2").unwrap(), "mine").await.unwrap();
    c2.put(fk.cell_kits("c1").unwrap(), "not mine")
        .await
        .unwrap();
    c2.put(fk.skill("forged2").unwrap(), "doc").await.unwrap();

    let got = received(&sub).await;
    assert!(got.contains(&fk.skill("s").unwrap()), "{got:?}");
    assert!(got.contains(&fk.cell_kits("c2").unwrap()), "{got:?}");
    assert!(
        !got.contains(&fk.skill("forged").unwrap()),
        "a monitor put a skill: {got:?}"
    );
    assert!(
        !got.contains(&fk.cell_kits("c1").unwrap()),
        "c2 reported for c1: {got:?}"
    );
    assert!(
        !got.contains(&fk.skill("forged2").unwrap()),
        "a cell put a skill: {got:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn strangers_do_not_connect() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = keys(&tmp.path().join("fleet"));
    let other = keys(&tmp.path().join("other"));
    let (_router, endpoint) = router(&dir).await;

    // TLS that trusts the fleet's CA but shows no certificate of its own.
    let mut config = wire::config::loopback(None, std::slice::from_ref(&endpoint)).unwrap();
    config.insert_json5("mode", r#""client""#).unwrap();
    let ca = dir.tls(&Identity::KbStore).unwrap().ca;
    config
        .insert_json5(
            "transport/link/tls/root_ca_certificate",
            &format!("{:?}", ca.display().to_string()),
        )
        .unwrap();
    assert!(zenoh::open(config).await.is_err(), "no certificate");
    let foreign = other.tls(&Identity::KbStore).unwrap();
    assert!(client(&endpoint, &foreign).await.is_err(), "another CA");
    let plain = endpoint.replace("tls/", "tcp/");
    let mut config = wire::config::loopback(None, &[plain]).unwrap();
    config.insert_json5("mode", r#""client""#).unwrap();
    assert!(
        zenoh::open(config).await.is_err(),
        "plain TCP on the TLS port"
    );
}
