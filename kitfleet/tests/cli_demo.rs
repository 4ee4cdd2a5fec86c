//! `kitfleet demo`, the README's first command, end to end: it exits 0 with every kit built
//! and verified, the pushed skill used by later kits, and the killed cell's kit built elsewhere.

use std::process::Command;

#[test]
fn the_demo_builds_every_kit_with_a_skill_pushed_and_a_cell_killed() {
    let data = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_kitfleet"))
        .args(["demo", "--kits", "8", "--time-scale", "400", "--fleet"])
        .arg(format!("demo{}", test_peers::free_port()))
        .arg("--nist")
        .arg(test_peers::nist(""))
        .arg("--data")
        .arg(data.path())
        // Its own "host router" port: another demo on this machine holding 7447 would take
        // this one's clients (and under TLS refuse them).
        .env(
            wire::config::HOST_ROUTER_ENV,
            wire::config::loopback_endpoint(test_peers::free_port()),
        )
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The status says how it ended (a signal shows as `signal: N`). A SIGSEGV here was
    // zenoh-link-tls's data race (eclipse-zenoh/zenoh#2557), patched in `vendor/`.
    assert!(out.status.success(), "{:?}\n{stdout}\n{stderr}", out.status);
    assert!(stdout.contains("pushed inspect-part v1"), "{stdout}");
    assert!(stdout.contains("killed cell-"), "{stdout}");
    assert!(stdout.contains("kits built and verified: 8 ("), "{stdout}");
    let used = stdout
        .split("kits built and verified: 8 (")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse::<u32>().ok())
        .unwrap_or(0);
    assert!(used > 0, "kits after the push use inspect-part:\n{stdout}");
    for file in ["kb.sqlite", "orders.sqlite", "cell-1.sqlite"] {
        assert!(data.path().join(file).exists(), "{file} in the data dir");
    }
}
