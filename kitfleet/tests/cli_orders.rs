//! `kitfleet orchestrator serve`, `kitfleet order submit|list|status` and `kitfleet cell reset`,
//! run as processes the way an operator runs them.
//!
//! Topology: the orchestrator process listens on a loopback port; the test process is a Zenoh
//! peer connected to it that plays one cell (liveliness token, status, kit reports); each
//! `order` command is another process connecting to the same port. Peers with gossip off do not
//! route for each other, so everything talks to the orchestrator's peer directly.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::{kitfleet, text, within};
use wire::{FleetKeys, msg};
use zenoh::Session;

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// The orchestrator as a child process; killed if the test fails before stopping it.
struct Served(Child);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn goal1() -> String {
    test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesGoal1.xml")
        .display()
        .to_string()
}

/// Start `orchestrator serve` on a loopback port the system picks and wait for its serving
/// line; with the endpoint it listens on.
fn serve(fleet: &str, db: &str) -> (Served, String, String) {
    serve_with(fleet, db, &[])
}

/// [`serve`] with more flags.
fn serve_with(fleet: &str, db: &str, extra: &[&str]) -> (Served, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kitfleet"))
        .args([
            "orchestrator",
            "serve",
            "--db",
            db,
            "--designs",
            &goal1(),
            "--fleet",
            fleet,
            "--listen",
            "tcp/127.0.0.1:0",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the kitfleet binary starts");
    let endpoint = listening_endpoint(child.stderr.take().expect("piped stderr"));
    let stdout = child.stdout.take().expect("piped stdout");
    let mut line = String::new();
    BufReader::new(stdout)
        .read_line(&mut line)
        .expect("reading the serving line");
    (Served(child), line, endpoint)
}

/// The loopback endpoint a service's stderr says it listens on; the rest of its stderr is
/// passed on to the test's, read by a thread so that the service never blocks on it.
fn listening_endpoint(stderr: std::process::ChildStderr) -> String {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some((_, said)) = line.split_once(common::LISTENING) {
                let _ = tx.send(common::loopback_in(said));
            }
            eprintln!("{line}");
        }
    });
    rx.recv_timeout(common::WAIT)
        .ok()
        .flatten()
        .expect("the service says which loopback endpoint it listens on")
}

/// A cell peer: token, status every 200 ms, kit reports on demand.
struct Cell {
    session: Session,
    keys: FleetKeys,
    _token: zenoh::liveliness::LivelinessToken,
    orders: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    status: tokio::task::JoinHandle<()>,
}

impl Drop for Cell {
    fn drop(&mut self) {
        self.status.abort();
    }
}

impl Cell {
    async fn start(endpoint: &str, keys: &FleetKeys) -> Cell {
        let config = wire::config::loopback(None, &[endpoint.to_string()]).unwrap();
        let session = wire::session::open(config).await.unwrap();
        let orders = session
            .declare_subscriber(keys.cell_orders("c1").unwrap())
            .await
            .unwrap();
        let set = ontology::skill::shipped().unwrap();
        let skills: Vec<String> = set
            .robot_actions()
            .map(|a| a.action.name.clone())
            .chain(set.vision_actions().map(|a| a.action.name.clone()))
            .collect();
        let parts = ["a", "b", "c"].map(|p| format!("stock_keeping_unit_part_{p}"));
        let status = msg::CellStatus {
            cell: "c1".into(),
            state: msg::CellState::Idle as i32,
            stock: parts
                .iter()
                .map(|p| (p.clone(), 50))
                .chain([("stock_keeping_unit_kit_tray".to_string(), 20)])
                .collect(),
            capabilities: Some(msg::Capabilities {
                skills,
                effectors: vec![
                    msg::EndEffectorCapability {
                        name: "part_gripper".into(),
                        skus: parts.to_vec(),
                    },
                    msg::EndEffectorCapability {
                        name: "tray_gripper".into(),
                        skus: vec!["stock_keeping_unit_kit_tray".into()],
                    },
                ],
                ..Default::default()
            }),
            ..Default::default()
        };
        let (s2, key) = (session.clone(), keys.cell_status("c1").unwrap());
        let status = tokio::spawn(async move {
            loop {
                let _ = s2.put(&key, msg::encode(&status)).await;
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        });
        let token = session
            .liveliness()
            .declare_token(keys.alive_cell("c1").unwrap())
            .await
            .unwrap();
        Cell {
            session,
            keys: keys.clone(),
            _token: token,
            orders,
            status,
        }
    }

    async fn next(&self) -> msg::KitAssignment {
        let sample = within("an assignment", self.orders.recv_async())
            .await
            .unwrap();
        msg::decode_payload(sample.payload()).unwrap()
    }

    async fn report(&self, a: &msg::KitAssignment, phase: msg::KitPhase, action: &str) {
        let state = msg::KitState {
            order_id: a.order_id.clone(),
            kit_index: a.kit_index,
            cell: "c1".into(),
            assignment_id: a.assignment_id.clone(),
            epoch: a.epoch,
            phase: phase as i32,
            current_action: action.into(),
            verified: phase == msg::KitPhase::Built,
            kit_design: a.kit_design.clone(),
            ..Default::default()
        };
        self.session
            .put(self.keys.cell_kits("c1").unwrap(), msg::encode(&state))
            .await
            .unwrap();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serve_submit_list_status_and_refusals() {
    let dir = tempfile::tempdir().unwrap();
    let fleet = "cli-orders";
    let db = dir.path().join("orders.sqlite").display().to_string();
    let (mut served, line, endpoint) = serve(fleet, &db);
    assert!(
        line.contains("orchestrator serving fleet cli-orders")
            && line.contains("kit_design_a2b1c1"),
        "{line}"
    );
    let order = |rest: &[&str]| {
        let mut args = strings(&["order"]);
        args.extend(strings(rest));
        args.extend(strings(&["--fleet", fleet, "--connect", &endpoint]));
        args
    };

    // Refusals name the reason and exit 1.
    let out = kitfleet(order(&["submit", "--design", "kit_design_nope"])).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown kit design") && err.contains("kit_design_a2b1c1"),
        "{}",
        text(&out)
    );
    let out = kitfleet(order(&["submit", "--design", "kit_design_a2b1c1"])).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no cell"),
        "{}",
        text(&out)
    );

    // With a cell, an order is accepted and followed.
    let keys = FleetKeys::new(fleet).unwrap();
    let cell = Cell::start(&endpoint, &keys).await;
    let id = within("the order accepted", async {
        loop {
            let out = kitfleet(order(&[
                "submit",
                "--design",
                "kit_design_a2b1c1",
                "--count",
                "2",
                "--priority",
                "high",
                "--due-in",
                "3600",
            ]))
            .await;
            if out.status.success() {
                return String::from_utf8_lossy(&out.stdout).trim().to_string();
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    })
    .await;
    assert!(id.parse::<i64>().is_ok(), "{id}");
    let first = cell.next().await;
    assert_eq!(first.order_id, id);
    cell.report(&first, msg::KitPhase::Building, "take-part")
        .await;
    let status = within("the kit building", async {
        loop {
            let out = kitfleet(order(&["status", &id])).await;
            assert!(out.status.success(), "{}", text(&out));
            let stdout = String::from_utf8_lossy(&out.stdout).to_string();
            if stdout.contains("take-part") {
                return stdout;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    })
    .await;
    let lines: Vec<&str> = status.lines().collect();
    assert_eq!(lines.len(), 3, "{status}");
    assert!(lines[0].contains("kit_design_a2b1c1 x2 (high)"), "{status}");
    let building = lines[1 + first.kit_index as usize];
    assert!(
        building.contains("building") && building.contains("c1"),
        "{status}"
    );
    let other = lines[2 - first.kit_index as usize];
    assert!(
        other.contains("assigned") && other.contains("c1"),
        "{status}"
    );

    cell.report(&first, msg::KitPhase::Built, "").await;
    let table = within("the kit done", async {
        loop {
            let out = kitfleet(order(&["list"])).await;
            assert!(out.status.success(), "{}", text(&out));
            let stdout = String::from_utf8_lossy(&out.stdout).to_string();
            if stdout.contains("1/2") {
                return stdout;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    })
    .await;
    assert!(table.starts_with("ORDER"), "{table}");
    let row: Vec<&str> = table.lines().nth(1).unwrap().split_whitespace().collect();
    assert_eq!(
        row[..4],
        [id.as_str(), "kit_design_a2b1c1", "high", "1/2"],
        "{table}"
    );
    let out = kitfleet(order(&["status", &id])).await;
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("verified"),
        "{}",
        text(&out)
    );

    let out = kitfleet(order(&["status", "999"])).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("unknown order 999"),
        "{}",
        text(&out)
    );

    // A submission retried under its request id, from another process, is one order; the
    // same id for another order is refused, naming the first.
    let retried = |count: &'static str| {
        order(&[
            "submit",
            "--design",
            "kit_design_a2b1c1",
            "--count",
            count,
            "--due-at",
            "1900000000000",
            "--request-id",
            "line-4-shift-2",
        ])
    };
    let out = kitfleet(retried("1")).await;
    assert!(out.status.success(), "{}", text(&out));
    let again_id = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert_ne!(again_id, id);
    let out = kitfleet(retried("1")).await;
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), again_id);
    let out = kitfleet(order(&["list"])).await;
    let rows = String::from_utf8_lossy(&out.stdout).lines().count();
    assert_eq!(rows, 3, "a header and two orders: {}", text(&out));
    let out = kitfleet(retried("3")).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains(&format!("already used for order {again_id}")),
        "{}",
        text(&out)
    );
    let mut args = retried("1");
    args.extend(strings(&["--due-in", "60"]));
    let out = kitfleet(args).await;
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));

    // SIGTERM stops it cleanly; then nobody answers.
    let pid = served.0.id().to_string();
    let killed = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    assert!(killed.success());
    let exit = tokio::task::spawn_blocking(move || {
        let status = served.0.wait().unwrap();
        (served, status)
    })
    .await
    .unwrap();
    assert!(
        exit.1.success(),
        "orchestrator serve exited with {:?}",
        exit.1
    );
    let mut args = order(&["list"]);
    args.extend(strings(&["--timeout", "1"]));
    let out = kitfleet(args).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no orchestrator answered"),
        "{}",
        text(&out)
    );
    drop(cell);
}

/// A kit the only cell fails once is given back to it and built: `order status` lists both
/// attempts; `cell reset` answers for a known cell and refuses an unknown one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_retried_kit_lists_its_attempts_and_cell_reset_answers() {
    let dir = tempfile::tempdir().unwrap();
    let fleet = "cli-attempts";
    let db = dir.path().join("orders.sqlite").display().to_string();
    let (_served, _, endpoint) = serve_with(fleet, &db, &["--max-attempts", "2"]);
    let with_fleet = |rest: &[&str]| {
        let mut args = strings(rest);
        args.extend(strings(&["--fleet", fleet, "--connect", &endpoint]));
        args
    };
    let keys = FleetKeys::new(fleet).unwrap();
    let cell = Cell::start(&endpoint, &keys).await;
    let id = within("the order accepted", async {
        loop {
            let out = kitfleet(with_fleet(&[
                "order",
                "submit",
                "--design",
                "kit_design_a2b1c1",
            ]))
            .await;
            if out.status.success() {
                return String::from_utf8_lossy(&out.stdout).trim().to_string();
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    })
    .await;
    let first = cell.next().await;
    cell.report(&first, msg::KitPhase::Building, "take-part")
        .await;
    let failed = msg::KitState {
        order_id: first.order_id.clone(),
        kit_index: first.kit_index,
        cell: "c1".into(),
        epoch: first.epoch,
        phase: msg::KitPhase::Failed as i32,
        reason: "dropped part_a_1".into(),
        ..Default::default()
    };
    cell.session
        .put(keys.cell_kits("c1").unwrap(), msg::encode(&failed))
        .await
        .unwrap();
    let again = within("the kit given again", async {
        loop {
            let a = cell.next().await;
            if !a.revoked && a.epoch > first.epoch {
                return a;
            }
        }
    })
    .await;
    cell.report(&again, msg::KitPhase::Building, "take-part")
        .await;
    cell.report(&again, msg::KitPhase::Built, "").await;
    let status = within("the kit done", async {
        loop {
            let out = kitfleet(with_fleet(&["order", "status", &id])).await;
            assert!(out.status.success(), "{}", text(&out));
            let stdout = String::from_utf8_lossy(&out.stdout).to_string();
            if stdout.contains("1/1 done") {
                return stdout;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    })
    .await;
    let attempts: Vec<&str> = status.lines().filter(|l| l.contains("attempt")).collect();
    assert_eq!(attempts.len(), 2, "{status}");
    assert!(
        attempts[0].contains(&format!("attempt 1: failed on c1 (epoch {})", first.epoch))
            && attempts[0].ends_with("dropped part_a_1"),
        "{status}"
    );
    assert!(
        attempts[1].contains(&format!("attempt 2: built on c1 (epoch {})", again.epoch)),
        "{status}"
    );

    let out = kitfleet(with_fleet(&["cell", "reset", "c1"])).await;
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("circuit breaker closed"),
        "{}",
        text(&out)
    );
    let out = kitfleet(with_fleet(&["cell", "reset", "nope"])).await;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("unknown cell nope"),
        "{}",
        text(&out)
    );
    drop(cell);
}
