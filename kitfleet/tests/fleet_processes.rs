//! The fleet as separate processes of the real `kitfleet` binary on one host: kb-store (the
//! Zenoh router), the orchestrator, three sim-cells and three cell agents. Twelve kits are
//! ordered; one agent is SIGKILLed mid-kit; every kit completes, verified, and the order
//! store records each exactly once.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use wire::msg::{self, KitPhase};

const KITFLEET: &str = env!("CARGO_BIN_EXE_kitfleet");
const DESIGN: &str = "kit_design_a2b1c1";

fn nist_file(name: &str) -> PathBuf {
    test_peers::nist(&format!("xml/kittingWorkstation/xmlInstanceFiles/{name}"))
}

/// Child processes, killed when the test ends however it ends.
struct Fleet {
    children: Vec<(String, Child)>,
    logs: PathBuf,
}

impl Drop for Fleet {
    fn drop(&mut self) {
        for (_, child) in &mut self.children {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

impl Fleet {
    fn spawn(&mut self, name: &str, args: &[&str]) {
        let log = std::fs::File::create(self.logs.join(format!("{name}.log"))).unwrap();
        let child = Command::new(KITFLEET)
            .args(args)
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("spawning {name}: {e}"));
        self.children.push((name.to_string(), child));
    }

    fn kill(&mut self, name: &str) {
        let (_, child) = self
            .children
            .iter_mut()
            .find(|(n, _)| n == name)
            .expect("a child of that name");
        // Child::kill is SIGKILL on Unix: no goodbye, no token undeclared.
        child.kill().unwrap();
        child.wait().unwrap();
    }

    /// Every log, for a failing test's output.
    fn dump(&self) {
        for (name, _) in &self.children {
            let text = std::fs::read_to_string(self.logs.join(format!("{name}.log")));
            eprintln!("---- {name} ----\n{}", text.unwrap_or_default());
        }
    }
}

fn fleet_flags<'a>(fleet: &'a str, endpoint: &'a str) -> [&'a str; 6] {
    ["--fleet", fleet, "--mode", "client", "--connect", endpoint]
}

async fn listing(session: &zenoh::Session, keys: &wire::FleetKeys) -> Option<msg::OrderListing> {
    orchestrator::client::list(session, keys, None, Duration::from_secs(3))
        .await
        .ok()
}

fn kits(listing: &msg::OrderListing) -> Vec<msg::KitState> {
    listing.orders.iter().flat_map(|o| o.kits.clone()).collect()
}

fn phase(k: &msg::KitState) -> KitPhase {
    KitPhase::try_from(k.phase).unwrap_or(KitPhase::Unspecified)
}

async fn wait_until<T>(
    fleet: &Fleet,
    what: &str,
    timeout: Duration,
    mut probe: impl AsyncFnMut() -> Option<T>,
) -> T {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = probe().await {
            return v;
        }
        if Instant::now() > deadline {
            fleet.dump();
            panic!("timed out waiting for {what}");
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

fn submit(fleet_name: &str, endpoint: &str, count: &str) -> bool {
    let out = Command::new(KITFLEET)
        .args(["order", "submit", "--design", DESIGN, "--count", count])
        .args(fleet_flags(fleet_name, endpoint))
        .output()
        .unwrap();
    out.status.success()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twelve_kits_over_three_cell_processes_survive_a_killed_agent() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let port = test_peers::free_port();
    let endpoint = wire::config::loopback_endpoint(port);
    let fleet_name = format!("procs{port}");
    let mut fleet = Fleet {
        children: Vec::new(),
        logs: root.to_path_buf(),
    };
    let db = |name: &str| format!("sqlite://{}", root.join(name).display());
    let path = |p: &Path| p.display().to_string();
    let (init, goal) = (
        path(&nist_file("kittingInstancesInit1.xml")),
        path(&nist_file("kittingInstancesGoal1.xml")),
    );

    fleet.spawn(
        "kb",
        &[
            "kb",
            "serve",
            "--db",
            &db("kb.sqlite"),
            "--fleet",
            &fleet_name,
            "--mode",
            "router",
            "--listen",
            &endpoint,
        ],
    );
    // Clients that find no router at start give up, so the router goes first.
    wait_until(&fleet, "kb-store's router", Duration::from_secs(60), async || {
        std::net::TcpStream::connect(("127.0.0.1", port)).ok().map(drop)
    })
    .await;
    let orders_db = root.join("orders.sqlite");
    let mut orch_args = vec![
        "orchestrator".to_string(),
        "serve".into(),
        "--db".into(),
        path(&orders_db),
        "--designs".into(),
        goal.clone(),
        "--redispatch-ms".into(),
        "300".into(),
    ];
    orch_args.extend(fleet_flags(&fleet_name, &endpoint).map(String::from));
    let orch_refs: Vec<&str> = orch_args.iter().map(String::as_str).collect();
    fleet.spawn("orchestrator", &orch_refs);
    for i in 1..=3 {
        let cell = format!("cell-{i}");
        let crcl_port = test_peers::free_port().to_string();
        let mut sim = vec![
            "sim",
            "serve",
            "--workstation",
            &init,
            "--port",
            &crcl_port,
            "--time-scale",
            "100",
            "--cell",
            &cell,
        ];
        sim.extend(fleet_flags(&fleet_name, &endpoint));
        fleet.spawn(&format!("sim-{i}"), &sim);
        let crcl = format!("127.0.0.1:{crcl_port}");
        let world = db(&format!("{cell}.sqlite"));
        let mut agent = vec![
            "cell",
            "run",
            "--workstation",
            &init,
            "--goal",
            &goal,
            "--crcl",
            &crcl,
            "--cell",
            &cell,
            "--db",
            &world,
        ];
        agent.extend(fleet_flags(&fleet_name, &endpoint));
        fleet.spawn(&cell, &agent);
    }

    let session = zenoh::open(
        wire::ZenohArgs {
            mode: Some(wire::Mode::Client),
            connect: vec![endpoint.clone()],
            ..Default::default()
        }
        .to_config()
        .unwrap(),
    )
    .await
    .unwrap();
    let keys = wire::FleetKeys::new(&fleet_name).unwrap();

    // Refused until a cell that can build the design has reported to the orchestrator.
    for _ in 0..3 {
        wait_until(
            &fleet,
            "an order to be accepted",
            Duration::from_secs(60),
            async || submit(&fleet_name, &endpoint, "4").then_some(()),
        )
        .await;
    }

    // Kill cell-2's agent while it builds a kit, once a few kits are done.
    let victim = wait_until(
        &fleet,
        "cell-2 mid-kit",
        Duration::from_secs(240),
        async || {
            let l = listing(&session, &keys).await?;
            let ks = kits(&l);
            let done = ks.iter().filter(|k| phase(k) == KitPhase::Built).count();
            ks.into_iter()
                .find(|k| done >= 2 && k.cell == "cell-2" && phase(k) == KitPhase::Building)
        },
    )
    .await;
    fleet.kill("cell-2");

    let end = wait_until(
        &fleet,
        "every kit to end",
        Duration::from_secs(300),
        async || {
            let l = listing(&session, &keys).await?;
            let ks = kits(&l);
            let finals = [KitPhase::Built, KitPhase::Blocked, KitPhase::Failed];
            (ks.len() == 12 && ks.iter().all(|k| finals.contains(&phase(k)))).then_some(ks)
        },
    )
    .await;
    for k in &end {
        if phase(k) != KitPhase::Built || !k.verified {
            fleet.dump();
        }
        assert_eq!(phase(k), KitPhase::Built, "{k:?}");
        assert!(k.verified, "{k:?}");
    }
    let moved = end
        .iter()
        .find(|k| {
            (k.order_id.as_str(), k.kit_index) == (victim.order_id.as_str(), victim.kit_index)
        })
        .expect("the killed cell's kit is listed");
    assert_ne!(
        moved.cell, "cell-2",
        "the killed cell's kit was built elsewhere"
    );

    let store = orchestrator::store::Store::open(&format!("sqlite://{}", orders_db.display()))
        .await
        .unwrap();
    let done = store.completions().await.unwrap();
    let distinct: BTreeSet<_> = done.iter().map(|c| c.kit).collect();
    assert_eq!(done.len(), 12, "one completion per kit: {done:?}");
    assert_eq!(distinct.len(), 12, "no kit completed twice: {done:?}");
    session.close().await.unwrap();
}
