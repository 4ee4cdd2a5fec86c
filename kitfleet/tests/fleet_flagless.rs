//! One host, no flags: `kb serve`, `orchestrator serve`, `sim serve` and `cell run` started as
//! a user starts them in four terminals meet at the host's router and build kits. The router's
//! port is the test's own (`$KITFLEET_ROUTER`), reached through the same code path that picks
//! tcp/localhost:7447; each cell's world model lands in the data directory, not beside NIST's
//! files.

mod common;

use std::time::Duration;

use common::{Fleet, phase};
use wire::msg::KitPhase;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn processes_started_without_endpoint_flags_meet_and_build_kits() {
    let fleet = Fleet::start_flagless(2, "100").await;
    fleet.submit_accepted(2).await;
    let end = fleet.all_ended(2, Duration::from_secs(240)).await;
    for k in &end {
        if phase(k) != KitPhase::Built || !k.verified {
            fleet.dump();
        }
        assert_eq!(phase(k), KitPhase::Built, "{k:?}");
        assert!(k.verified, "{k:?}");
    }
    let nist = test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles");
    for entry in std::fs::read_dir(&nist).unwrap() {
        let file = entry.unwrap().path();
        assert!(
            file.extension().is_some_and(|x| x == "xml" || x == "xsd"),
            "nothing written beside NIST's files: {}",
            file.display()
        );
    }
    for cell in ["cell-1", "cell-2"] {
        let world = fleet.data_dir().join(format!("cells/{cell}.sqlite"));
        assert!(world.is_file(), "{cell}'s world model in the data dir");
        let log = std::fs::read_to_string(fleet.dir.path().join(format!("{cell}.log"))).unwrap();
        assert!(
            log.contains(&format!("world model in {}", world.display())),
            "{cell} says where its world model is:\n{log}"
        );
    }
}

#[test]
fn a_command_that_finds_no_router_says_so_with_the_fix() {
    let port = test_peers::free_port();
    let out = std::process::Command::new(common::KITFLEET)
        .args(["order", "list"])
        .env(
            wire::config::HOST_ROUTER_ENV,
            wire::config::loopback_endpoint(port),
        )
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = format!("no Zenoh router at tcp/127.0.0.1:{port}");
    assert!(stderr.contains(&line), "{stderr}");
    assert!(stderr.contains("kitfleet kb serve"), "{stderr}");
    assert!(stderr.contains("--connect"), "{stderr}");
    // Besides the warning every insecure command starts with.
    let said = stderr
        .lines()
        .filter(|l| !l.starts_with("warning: insecure"))
        .count();
    assert_eq!(said, 1, "one line:\n{stderr}");
}

#[test]
fn the_demo_takes_a_free_port_when_the_host_router_port_is_taken() {
    // Something else holds the host router's port.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let data = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(common::KITFLEET)
        .args([
            "demo",
            "--cells",
            "1",
            "--kits",
            "1",
            "--time-scale",
            "instant",
        ])
        .args(["--no-kill", "--fleet", &format!("taken{port}"), "--data"])
        .arg(data.path())
        .env(
            wire::config::HOST_ROUTER_ENV,
            wire::config::loopback_endpoint(port),
        )
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", common::text(&out));
    // Secured by default: the endpoint is TLS on the free port, and the watch line says so.
    let first = stdout.lines().next().unwrap_or_default();
    assert!(
        first.contains("on tls/127.0.0.1:") && !first.contains(&format!(":{port} ")),
        "the demo says where it listens instead:\n{first}"
    );
    assert!(stdout.contains("--connect tls/127.0.0.1:"), "{stdout}");
    drop(taken);
}
