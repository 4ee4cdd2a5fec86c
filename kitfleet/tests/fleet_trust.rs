//! A trusted fleet (issue "A trusted fleet"): real processes on mutual TLS, each as its own
//! identity, kb-store the router enforcing the policy `kitfleet keys init` generated. While
//! they build kits, every attempt from outside or beyond a role gets nowhere: a client with no
//! certificate or another CA's cannot connect; a monitor cannot put a skill, an order or a
//! kit state; cell-2 cannot report for cell-1; a document put with kb-store's own transport
//! identity but signed by a key the cells do not trust, or altered after signing, is refused by
//! every cell, and its forged version does not pin the feed. An operator added later can push;
//! revoked, it cannot, although it kept its keys.

mod common;

use std::path::Path;
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{Fleet, KITFLEET, path, text};
use wire::msg::{self, KitPhase};

/// How long a put the router should have dropped is given to arrive anyway.
const SETTLE: Duration = Duration::from_secs(2);

/// Everything put on `key` from now on, as the test's operator session sees it.
async fn heard(fleet: &Fleet, key: String) -> Arc<Mutex<Vec<Vec<u8>>>> {
    let sub = fleet.session.declare_subscriber(key).await.unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let sink = Arc::clone(&seen);
    tokio::spawn(async move {
        while let Ok(s) = sub.recv_async().await {
            sink.lock().unwrap().push(s.payload().to_bytes().to_vec());
        }
    });
    seen
}

/// A session of the fleet as `identity`, with its certificate.
async fn session_as(fleet: &Fleet, identity: &str) -> zenoh::Session {
    zenoh::open(fleet.client_config(Some(identity)))
        .await
        .unwrap_or_else(|e| panic!("{identity} connects: {e}"))
}

/// `kitfleet keys ARGS...`, which must succeed.
fn keys(args: &[&str]) {
    let out = Command::new(KITFLEET)
        .arg("keys")
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "keys {args:?}: {}", text(&out));
}

/// A skill document named `constants` at a version no operator will reach, as a forger
/// would put it (`seal` signs it, with whatever key it holds).
fn forged_constants(seal: &trust::Seal) -> msg::SkillDocument {
    let xml =
        std::fs::read_to_string(ontology::skill::shipped_dir().join("constants.xml")).unwrap();
    let mut doc = msg::SkillDocument {
        name: "constants".into(),
        version: u64::MAX - 1,
        content_hash: trust::signing::content_hash(&xml),
        xml,
        origin: "forger".into(),
        ..Default::default()
    };
    seal.skill_document(&mut doc);
    doc
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_secured_fleet_builds_every_kit_while_outsiders_and_overreach_get_nowhere() {
    let fleet = Fleet::start_secured(2, "100").await;
    let keys_dir = fleet.secured.clone().unwrap();
    let skills = heard(&fleet, fleet.keys.skills_all()).await;
    let cell1_kits = heard(&fleet, fleet.keys.cell_kits("cell-1").unwrap()).await;
    let orders = heard(&fleet, fleet.keys.cells_orders()).await;
    let acks = heard(&fleet, fleet.keys.cells_acks()).await;
    fleet.submit_accepted(3).await;

    // No certificate, or one of another fleet's CA: no link at all.
    let plain = wire::ZenohArgs {
        mode: Some(wire::Mode::Client),
        connect: vec![fleet.endpoint.clone()],
        ..Default::default()
    }
    .to_config()
    .unwrap();
    assert!(zenoh::open(plain).await.is_err(), "plain TCP connected");
    let other = fleet.dir.path().join("other-keys");
    keys(&["init", &path(&other), "--fleet", &fleet.name]);
    let mut foreign = fleet.client_config(None);
    let tls = trust::KeysDir::new(&other)
        .tls(&"operator/admin".parse().unwrap())
        .unwrap();
    wire::tls::secure(&mut foreign, &tls, None).unwrap();
    assert!(
        zenoh::open(foreign).await.is_err(),
        "another CA's certificate connected"
    );

    // A monitor reads but cannot put a skill, an order or a kit state; cell-2 cannot report
    // for cell-1. The router drops each put before anyone hears it.
    let monitor = session_as(&fleet, "monitor/watch").await;
    let built = msg::encode(&msg::KitState {
        order_id: "1".into(),
        kit_index: 0,
        cell: "cell-1".into(),
        phase: KitPhase::Built as i32,
        verified: true,
        ..Default::default()
    });
    let own =
        trust::Seal::load(&trust::KeysDir::new(&keys_dir), &trust::Identity::KbStore).unwrap();
    monitor
        .put(
            fleet.keys.skill("constants").unwrap(),
            msg::encode(&forged_constants(&own)),
        )
        .await
        .unwrap();
    monitor
        .put(fleet.keys.cell_orders("cell-1").unwrap(), built.clone())
        .await
        .unwrap();
    monitor
        .put(fleet.keys.cell_kits("cell-1").unwrap(), built.clone())
        .await
        .unwrap();
    let cell2 = session_as(&fleet, "cell/cell-2").await;
    cell2
        .put(fleet.keys.cell_kits("cell-1").unwrap(), built.clone())
        .await
        .unwrap();
    tokio::time::sleep(SETTLE).await;
    assert!(
        skills.lock().unwrap().is_empty(),
        "a monitor's skill got through"
    );
    assert!(
        !cell1_kits.lock().unwrap().contains(&built),
        "a kit state from a monitor or cell-2 reached cell-1's key"
    );
    assert!(
        !orders.lock().unwrap().contains(&built),
        "a monitor's order got through"
    );

    // A monitor's order is refused too, and the CLI says who it was.
    let out = fleet
        .command()
        .args([
            "order",
            "submit",
            "--design",
            common::DESIGN,
            "--count",
            "1",
        ])
        .args(["--timeout", "2", "--identity", "monitor/watch"])
        .args(fleet.flags())
        .output()
        .unwrap();
    assert!(!out.status.success(), "a monitor ordered a kit");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("this process was monitor/watch"),
        "the timeout names the identity: {}",
        text(&out)
    );

    // The operator's real push is applied by every cell, and the fleet builds on with it. The
    // acks are read on the test's own session, subscribed since the start (`skill push
    // --wait` from its fresh session once heard neither ack of an accepted push, see
    // `a_fleet_keeps_building_after_a_session_of_kb_stores_identity_came_and_went`).
    push_inspect_part_and_wait_for_both_acks(&fleet, &acks).await;
    fleet.submit_accepted(3).await;
    fleet.all_built(6).await;

    // With kb-store's own transport identity (a stolen certificate), a document signed by a
    // key the cells do not trust, and one altered after kb-store's key signed it, are put:
    // every cell refuses both.
    forge_with_a_stolen_certificate(&fleet, &other, &own).await;
}

/// The fleet of a run that passed
/// `a_secured_fleet_builds_every_kit_while_outsiders_and_overreach_get_nowhere` up to its
/// forged documents, then a real push and three more kits. Before zenoh-link-tls was patched
/// (`vendor/`, eclipse-zenoh/zenoh#2557: a TLS link's reader and writer raced on one rustls
/// connection) about one run in six to ten, loaded, stalled some seconds after the stolen
/// session closed: vision and supply queries went unanswered and the orchestrator lost both
/// cells' tokens. With the patch it passed 26 runs of 26, two at a time beside other builds.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fleet_keeps_building_after_a_session_of_kb_stores_identity_came_and_went() {
    let fleet = Fleet::start_secured(2, "100").await;
    let keys_dir = fleet.secured.clone().unwrap();
    let acks = heard(&fleet, fleet.keys.cells_acks()).await;
    fleet.submit_accepted(3).await;
    let other = fleet.dir.path().join("other-keys");
    keys(&["init", &path(&other), "--fleet", &fleet.name]);
    let own =
        trust::Seal::load(&trust::KeysDir::new(&keys_dir), &trust::Identity::KbStore).unwrap();
    forge_with_a_stolen_certificate(&fleet, &other, &own).await;
    // The forged version pinned nothing: an operator's real push is applied by every cell.
    push_inspect_part_and_wait_for_both_acks(&fleet, &acks).await;
    fleet.submit_accepted(3).await;
    fleet.all_built(6).await;
}

/// Put two forged `constants` documents on a session with kb-store's certificate (one
/// signed by `other`'s kb-store key, one of kb-store's own documents altered after `own`
/// signed it), wait until both cells refused both, and close that session.
async fn forge_with_a_stolen_certificate(fleet: &Fleet, other: &Path, own: &trust::Seal) {
    let stolen = session_as(fleet, "kb-store").await;
    let stranger =
        trust::Seal::load(&trust::KeysDir::new(other), &trust::Identity::KbStore).unwrap();
    let mut altered = forged_constants(own);
    altered.xml.push_str("<!-- SAFE moved -->");
    altered.content_hash = trust::signing::content_hash(&altered.xml);
    for doc in [forged_constants(&stranger), altered] {
        stolen
            .put(fleet.keys.skill("constants").unwrap(), msg::encode(&doc))
            .await
            .unwrap();
    }
    fleet
        .wait_until(
            "both cells to refuse both documents",
            common::WAIT,
            async || {
                let refused = |cell: &str| {
                    let log = std::fs::read_to_string(fleet.dir.path().join(format!("{cell}.log")))
                        .unwrap_or_default();
                    log.matches("refused a skill document").count() >= 2
                };
                (refused("cell-1") && refused("cell-2")).then_some(())
            },
        )
        .await;
    stolen.close().await.unwrap();
}

/// Push `inspect-part.xml` (its first version) with the CLI and wait until both cells' acks
/// of it are among `acks`.
async fn push_inspect_part_and_wait_for_both_acks(fleet: &Fleet, acks: &Mutex<Vec<Vec<u8>>>) {
    let doc = ontology::skill::shipped_dir().join("extra/inspect-part.xml");
    let stdout = fleet.run_ok(&["skill", "push", &path(&doc)]);
    assert!(stdout.contains("accepted: inspect-part v1"), "{stdout}");
    fleet
        .wait_until(
            "both cells to apply inspect-part v1",
            common::WAIT,
            async || {
                let seen = acks.lock().unwrap();
                let applied = |cell: &str| {
                    seen.iter()
                        .filter_map(|b| msg::decode::<msg::SkillApplied>(b).ok())
                        .any(|a| a.cell == cell && a.skill == "inspect-part" && a.version == 1)
                };
                (applied("cell-1") && applied("cell-2")).then_some(())
            },
        )
        .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_added_operator_pushes_and_once_revoked_cannot_though_it_kept_its_keys() {
    let mut fleet = Fleet::start_secured(0, "instant").await;
    fleet.wait_for_kb().await;
    let dir = fleet.secured.clone().unwrap();
    keys(&["add", &path(&dir), "--operator", "bob"]);
    // A router's policy is made when it starts: bob is let in from the next start.
    fleet.restart_kb_router("kb-2").await;
    // Bob's own host holds a copy of the keys directory as it was when bob was added.
    let bobs = fleet.dir.path().join("bobs-keys");
    copy_dir(&dir, &bobs);
    let doc = path(&ontology::skill::shipped_dir().join("extra/inspect-part.xml"));
    let push = |keys: &Path| {
        let mut flags = fleet.flags();
        let at = flags.iter().position(|f| f == "--keys").unwrap();
        flags[at + 1] = path(keys);
        fleet
            .command()
            .args(["skill", "push", &doc, "--identity", "operator/bob"])
            .args(flags)
            .output()
            .unwrap()
    };
    let first = push(&bobs);
    assert!(first.status.success(), "bob pushes: {}", text(&first));

    keys(&["revoke", &path(&dir), "operator/bob"]);
    let second = push(&bobs);
    assert!(!second.status.success(), "a revoked operator pushed");
    let said = text(&second);
    assert!(
        said.contains("operator/bob"),
        "the refusal names the operator: {said}"
    );
}

/// `cp -r from to`.
fn copy_dir(from: &Path, to: &Path) {
    let out = Command::new("cp")
        .arg("-r")
        .args([from, to])
        .output()
        .unwrap();
    assert!(out.status.success(), "cp: {}", text(&out));
}

/// `wire/python/watch_status.py` on the fleet's endpoint with `extra` flags; its stdout lines
/// arrive on the channel. The process is killed when the guard drops.
fn python_watcher(
    fleet: &Fleet,
    extra: &[String],
) -> (ChildGuard, std::sync::mpsc::Receiver<String>) {
    use std::io::{BufRead, BufReader};
    let script = test_peers::repo_root().join("wire/python/watch_status.py");
    let mut child = Command::new("python3")
        .arg(script)
        .args(["--connect", &fleet.endpoint, "--fleet", &fleet.name])
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("python3 runs (bash .ci/deps installs eclipse-zenoh)");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (ChildGuard(child), rx)
}

/// Kills a helper process however the test ends.
struct ChildGuard(std::process::Child);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The first line naming a cell within `wait`, while `fleet` builds kits.
async fn first_status(
    fleet: &Fleet,
    lines: &std::sync::mpsc::Receiver<String>,
    wait: Duration,
) -> Option<String> {
    let deadline = std::time::Instant::now() + wait;
    while std::time::Instant::now() < deadline {
        fleet.submit(1);
        while let Ok(line) = lines.recv_timeout(Duration::from_millis(500)) {
            if line.contains("\"cell\"") {
                return Some(line);
            }
        }
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_python_monitor_with_a_certificate_reads_cell_status_and_one_without_reads_nothing() {
    let fleet = Fleet::start_secured(1, "100").await;
    let dir = path(fleet.secured.as_ref().unwrap());
    let flags = [
        "--keys".to_string(),
        dir,
        "--identity".into(),
        "monitor/watch".into(),
    ];
    let (_monitor, lines) = python_watcher(&fleet, &flags);
    let line = first_status(&fleet, &lines, common::WAIT)
        .await
        .expect("the monitor decoded a CellStatus");
    assert!(line.contains("\"cell\": \"cell-1\""), "{line}");

    let (_outsider, lines) = python_watcher(&fleet, &[]);
    assert_eq!(
        first_status(&fleet, &lines, Duration::from_secs(8)).await,
        None,
        "a client without a certificate read the fleet"
    );
}
