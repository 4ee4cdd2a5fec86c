//! Another language can monitor the fleet: a Python subscriber (eclipse-zenoh from PyPI, code
//! generated from wire/proto/kitfleet.proto by grpcio-tools) decodes the CellStatus that a
//! cell's FleetLink publishes.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::{Arc, RwLock, mpsc};
use std::time::{Duration, Instant};

use cell_agent::fleet::FleetLink;
use ontology::skill::SkillSet;
use wire::{FleetKeys, msg};

/// Generous: only a hang fails on it.
const WAIT: Duration = Duration::from_secs(120);

/// Kills the subscriber if the test fails before it exits, so no Python process outlives it.
struct Watcher(std::process::Child);

impl Drop for Watcher {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn python_watcher(endpoint: &str, fleet: &str) -> Watcher {
    let script = test_peers::repo_root().join("wire/python/watch_status.py");
    Command::new("python3")
        .arg(script)
        .args(["--connect", endpoint, "--fleet", fleet, "--count", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map(Watcher)
        .expect("python3 runs (pip install eclipse-zenoh==1.10.2 grpcio-tools)")
}

#[tokio::test(flavor = "multi_thread")]
async fn a_python_subscriber_decodes_a_cells_status() {
    let (session, endpoint) = test_peers::bus::listener().await;
    let fleet = format!("py{}", test_peers::bus::port_of(&endpoint));
    let keys = FleetKeys::new(&fleet).unwrap();
    let handle = Arc::new(RwLock::new(Arc::new(
        SkillSet::from_documents(Vec::new()).unwrap(),
    )));
    let link = FleetLink::start(&session, &keys, "cell-py", handle)
        .await
        .unwrap();

    let mut watcher = python_watcher(&endpoint, &fleet);
    let (lines_tx, lines_rx) = mpsc::channel::<String>();
    let stdout = watcher.0.stdout.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if lines_tx.send(line).is_err() {
                break;
            }
        }
    });

    // Publish until the subscriber has decoded one: it may join after the first puts.
    let started = Instant::now();
    let decoded = loop {
        assert!(
            started.elapsed() < WAIT,
            "the Python subscriber decoded nothing"
        );
        link.publish_status(msg::CellStatus {
            state: msg::CellState::Building as i32,
            kits_built: 3,
            ..Default::default()
        })
        .await
        .unwrap();
        match lines_rx.recv_timeout(Duration::from_millis(250)) {
            Ok(line) if line.contains("\"cell\"") => break line,
            Ok(_) | Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                panic!("the Python subscriber exited: {:?}", watcher.0.wait())
            }
        }
    };
    assert!(decoded.contains("\"cell\": \"cell-py\""), "{decoded}");
    assert!(
        decoded.contains("\"state\": \"CELL_STATE_BUILDING\"") || decoded.contains("BUILDING"),
        "{decoded}"
    );
    assert!(decoded.contains("\"kits_built\": 3"), "{decoded}");
    eprintln!("python decoded: {decoded}");
    assert!(watcher.0.wait().unwrap().success());
    link.close().await.unwrap();
}
