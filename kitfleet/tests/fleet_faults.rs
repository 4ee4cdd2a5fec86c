//! The fault matrix (issue "Kits that survive the real world"): ARIAC's challenges injected
//! into one of the demo's three cells, alone and under vision noise, 12 kits a run, every run
//! seeded. Every kit is built and verified, none is left failed, and the recoveries are
//! reported by cause.

use std::process::{Command, Output};

/// Vision noise of a real camera: 1.5 mm per axis, 3 mrad.
const NOISE: &str = r#""vision_noise": { "position_sigma": 0.0015, "angle_sigma": 0.003 }"#;

/// One ARIAC challenge: its name, the fault plan's fields, the cell it is injected into, and
/// the recovery cause the summary must name (when recovery, not the orchestrator, handles it).
struct Challenge {
    name: &'static str,
    faults: &'static str,
    cell: usize,
    cause: Option<&'static str>,
    /// What the summary's state column must say of the faulty cell.
    state: Option<&'static str>,
}

/// cell-1 has an endless stock room; cell-2 stock for half the kits, cell-3 for one. A cell
/// whose arm dies is cell-3 or cell-2, so that the others can build the whole batch.
const CHALLENGES: &[Challenge] = &[
    Challenge {
        name: "dropped part",
        faults: r#""drop": { "at_move": 5 }"#,
        cause: Some("dropped part"),
        cell: 1,
        state: None,
    },
    Challenge {
        name: "parts dropped at random",
        faults: r#""drop": { "probability": 0.1 }"#,
        cause: None,
        cell: 1,
        state: None,
    },
    Challenge {
        name: "flipped part",
        faults: r#""flipped_parts": { "names": ["part_c_1"] }"#,
        cause: Some("flipped part"),
        cell: 1,
        state: None,
    },
    Challenge {
        name: "faulty part",
        faults: r#""faulty_parts": { "names": ["part_b_1"] }"#,
        cause: None,
        cell: 1,
        state: None,
    },
    Challenge {
        name: "arm failure",
        faults: r#""arm_failure": { "at_command": 1 }"#,
        cause: None,
        cell: 3,
        state: Some("FAULTED"),
    },
    Challenge {
        name: "vision blackout",
        faults: r#""vision_blackouts": [ { "from": 0.0, "until": 20.0 } ]"#,
        cause: Some("vision blackout"),
        cell: 1,
        state: None,
    },
    Challenge {
        name: "insufficient parts",
        faults: r#""remove_parts": [ { "sku": "stock_keeping_unit_part_a", "count": 1 } ]"#,
        cause: None,
        cell: 1,
        state: None,
    },
];

/// Run the demo with `faults` on cell `cell`; its output.
fn demo(faults: &str, cell: usize, seed: u64) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("faults.json");
    std::fs::write(&plan, format!("{{ \"seed\": {seed}, {faults} }}")).unwrap();
    static RUNS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let run = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    Command::new(env!("CARGO_BIN_EXE_kitfleet"))
        .args([
            "demo",
            "--time-scale",
            "instant",
            "--no-kill",
            "--kits",
            "12",
        ])
        .arg("--faults")
        .arg(&plan)
        .args(["--fault-cell", &cell.to_string()])
        .args(["--fleet", &format!("faults{}n{run}", std::process::id())])
        // The demo's router takes a port the system picks and tells its cells which.
        .args(["--listen", "tcp/127.0.0.1:0"])
        // The matrix is about recovery, and runs four fleets at once on the test machine: on
        // plain TCP, as before the fleet was secured by default (cli_demo and fleet_trust run
        // it secured).
        .arg("--insecure")
        .arg("--data")
        .arg(dir.path())
        .env("KITFLEET_DATA", dir.path())
        .output()
        .unwrap()
}

/// The demo built all 12 kits and left none failed.
fn assert_every_kit_built(what: &str, out: &Output) {
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{what}: the demo failed\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("kits built and verified: 12 ("),
        "{what}: not every kit was built\n{stdout}"
    );
    assert!(
        !stdout.contains("KIT_PHASE_FAILED"),
        "{what}: a kit was left failed\n{stdout}"
    );
}

/// The summary's recoveries for one cause.
fn recoveries_of(out: &Output, cause: &str) -> u32 {
    let stdout = String::from_utf8_lossy(&out.stdout);
    stdout
        .lines()
        .find_map(|l| l.strip_prefix("recoveries by cause: "))
        .and_then(|l| {
            l.split(", ")
                .find_map(|c| c.strip_prefix(cause)?.trim().parse().ok())
        })
        .unwrap_or(0)
}

fn run_matrix(noise: bool) {
    for (i, c) in CHALLENGES.iter().enumerate() {
        let faults = if noise {
            format!("{NOISE}, {}", c.faults)
        } else {
            c.faults.to_string()
        };
        let what = format!("{}{}", c.name, if noise { " under noise" } else { "" });
        let out = demo(&faults, c.cell, 11 + i as u64);
        assert_every_kit_built(&what, &out);
        if let Some(state) = c.state {
            let stdout = String::from_utf8_lossy(&out.stdout);
            let line = stdout
                .lines()
                .find(|l| l.starts_with(&format!("cell-{} ", c.cell)))
                .unwrap_or_default();
            assert!(
                line.contains(state),
                "{what}: cell-{} is {state}\n{stdout}",
                c.cell
            );
        }
        // Under noise a fault may also be caught later than its own diagnosis (a flipped part
        // that passed a noisy upright check is found by the kit check, and the kit is built
        // again): every kit built is what holds there; the cause is checked without noise.
        if let Some(cause) = c.cause.filter(|_| !noise) {
            assert!(
                recoveries_of(&out, cause) > 0,
                "{what}: recoveries by cause name {cause}\n{}",
                String::from_utf8_lossy(&out.stdout)
            );
        }
    }
}

#[test]
fn each_ariac_challenge_alone_leaves_no_kit_unbuilt() {
    run_matrix(false);
}

#[test]
fn each_ariac_challenge_under_vision_noise_leaves_no_kit_unbuilt() {
    run_matrix(true);
}

#[test]
fn a_drop_a_flip_and_a_faulty_part_on_the_same_kit() {
    let faults = r#""drop": { "at_move": 5 }, "flipped_parts": { "names": ["part_c_1"] }, "faulty_parts": { "names": ["part_b_1"] }"#;
    let out = demo(faults, 1, 5);
    assert_every_kit_built("drop, flip and faulty part", &out);
    assert!(recoveries_of(&out, "dropped part") > 0);
}

#[test]
fn a_cell_that_fails_every_kit_is_quarantined_and_the_others_build_the_batch() {
    // Every part cell-2 carries slips from its gripper, again on every retrieval.
    let out = demo(r#""drop": { "probability": 1.0 }"#, 2, 9);
    assert_every_kit_built("a cell failing every kit", &out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let cell_2 = stdout
        .lines()
        .find(|l| l.starts_with("cell-2 "))
        .unwrap_or_default();
    assert!(cell_2.contains("quarantined"), "{stdout}");
    assert!(
        stdout.contains("kits failed on a cell and tried again"),
        "{stdout}"
    );
}
