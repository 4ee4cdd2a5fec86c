//! No kit abandoned, on real Zenoh with a real SQLite store: a kit a cell reports FAILED is built
//! again on another cell, within a bounded number of attempts, each attempt listed and kept
//! across a restart. The attempt limit and the breaker are plain-function tests in `attempts.rs`;
//! `kitfleet cell reset` over the bus is in kitfleet's `cli_orders.rs`.

mod fleet;

use fleet::*;
use wire::msg;

fn outcome(a: &msg::KitAttempt) -> msg::KitPhase {
    msg::KitPhase::try_from(a.outcome).unwrap_or(msg::KitPhase::Unspecified)
}

/// One kit, failed on whichever cell gets it first and built by the other: returns the cells
/// (failed, built) and the assignments' epochs.
async fn fail_once_then_build(
    fleet: &Fleet,
    a: &mut TestCell,
    b: &mut TestCell,
) -> (String, String, u64, u64) {
    fleet
        .submit("kit_design_a2b1c1", 1, msg::Priority::Normal)
        .await;
    let (first, on_a) = tokio::select! {
        x = a.next_assignment() => (x, true),
        x = b.next_assignment() => (x, false),
    };
    let (failing, other) = if on_a { (a, b) } else { (b, a) };
    failing
        .report(&first, msg::KitPhase::Building, "take-part")
        .await;
    failing
        .report(&first, msg::KitPhase::Failed, "dropped part_a_1")
        .await;
    let moved = other.next_assignment().await;
    assert_eq!(kit_of(&moved), kit_of(&first));
    assert!(moved.epoch > first.epoch);
    other
        .report(&moved, msg::KitPhase::Building, "take-kitTray")
        .await;
    other.report(&moved, msg::KitPhase::Built, "").await;
    eventually("the kit built", || fleet.all_built(1)).await;
    (
        failing.name.clone(),
        other.name.clone(),
        first.epoch,
        moved.epoch,
    )
}

fn assert_two_attempts(kit: &msg::KitState, failed_on: &str, built_on: &str, epochs: (u64, u64)) {
    let got: Vec<(&str, u64, msg::KitPhase, &str)> = kit
        .attempts
        .iter()
        .map(|a| (a.cell.as_str(), a.epoch, outcome(a), a.reason.as_str()))
        .collect();
    assert_eq!(
        got,
        [
            (
                failed_on,
                epochs.0,
                msg::KitPhase::Failed,
                "dropped part_a_1"
            ),
            (built_on, epochs.1, msg::KitPhase::Built, ""),
        ]
    );
    assert!(kit.attempts.iter().all(|a| a.at_ms > 0), "{kit:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_kit_failed_once_is_built_by_the_other_cell() {
    let fleet = Fleet::sqlite("att-once").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    let (failed_on, built_on, e1, e2) = fail_once_then_build(&fleet, &mut a, &mut b).await;
    assert_ne!(failed_on, built_on);
    let kit = fleet.kits().await.remove(0);
    assert_eq!(kit.cell, built_on);
    assert!(kit.verified);
    assert_two_attempts(&kit, &failed_on, &built_on, (e1, e2));
    assert_eq!(orch.stats().await.failed, 1);
    orch.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn attempts_survive_an_orchestrator_restart() {
    let fleet = Fleet::sqlite("att-restart").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    let (failed_on, built_on, e1, e2) = fail_once_then_build(&fleet, &mut a, &mut b).await;
    orch.stop().await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let kit = within("the restored listing", async {
        loop {
            if let Ok(l) = orchestrator::client::list(&fleet.client, &fleet.keys, None, ASK).await {
                break l.orders[0].kits[0].clone();
            }
        }
    })
    .await;
    assert_eq!(kit.phase, msg::KitPhase::Built as i32);
    assert_two_attempts(&kit, &failed_on, &built_on, (e1, e2));
    assert_eq!(orch.store().attempts().await.unwrap().len(), 2);
    orch.stop().await;
}
