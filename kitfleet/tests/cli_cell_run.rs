//! `kitfleet cell run --kit`: one kit built against a real `kitfleet sim serve` process over
//! TCP, each action shown as it verifies, and the verification report at the end.

mod common;

use common::{DESIGN, Fleet, nist_file, path};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_kit_is_built_with_progress_and_a_verification_report() {
    let mut fleet = Fleet::start(0, "instant").await;
    let init = path(&nist_file("kittingInstancesInit1.xml"));
    let goal = path(&nist_file("kittingInstancesGoal1.xml"));
    let crcl = fleet.start_sim("sim", "solo", &init, "instant").await;
    let world = fleet.db("solo.sqlite");
    let stdout = fleet.run_ok(&[
        "cell",
        "run",
        "--workstation",
        &init,
        "--goal",
        &goal,
        "--kit",
        DESIGN,
        "--crcl",
        &crcl,
        "--cell",
        "solo",
        "--db",
        &world,
    ]);
    let verified = stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("ok "))
        .count();
    assert!(
        verified >= 30,
        "each action shown as it verifies:\n{stdout}"
    );
    assert!(stdout.contains(&format!("built {DESIGN}")), "{stdout}");
    assert!(
        stdout.contains("verification: every slot holds a part of its SKU"),
        "{stdout}"
    );
    let slots = stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("slot "))
        .count();
    assert_eq!(slots, 4, "a2b1c1's four slots reported:\n{stdout}");
    // Late binding is normal operation: NIST's plan rebinds the one FOUND_* buffer per kind
    // (a2b1c1 takes three parts), and each rebind is shown as such, never as a failure.
    let rebinds = stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("rebind "))
        .count();
    assert!(rebinds > 0, "the plan's rebinds are shown:\n{stdout}");
    assert!(
        !stdout.contains("FAIL"),
        "a clean kit shows no FAIL:\n{stdout}"
    );
}
