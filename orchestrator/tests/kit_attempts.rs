//! No kit abandoned, on real Zenoh with a real SQLite store: a kit a cell reports FAILED is built
//! again on another cell, within a bounded number of attempts, each attempt listed and kept
//! across a restart; a cell whose kits keep failing is quarantined until an operator resets it.

mod fleet;

use std::time::Duration;

use fleet::*;
use orchestrator::{BreakerConfig, FailurePolicy};
use wire::msg;

const STEP: Duration = Duration::from_millis(40);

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
async fn a_kit_failing_every_attempt_ends_failed_with_every_reason() {
    let fleet = Fleet::sqlite("att-exhausted").await;
    // No breaker: the kit's own limit is what ends it.
    let policy = FailurePolicy {
        max_attempts: 3,
        breaker: BreakerConfig {
            threshold: 0,
            ..BreakerConfig::default()
        },
    };
    let orch = fleet.start_with(vec![a2b1c1()], policy).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    a.auto_failing(STEP, "a: arm stalls");
    b.auto_failing(STEP, "b: part flipped");
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    fleet
        .submit("kit_design_a2b1c1", 1, msg::Priority::Normal)
        .await;
    eventually("the kit failed", || async {
        fleet.kits().await[0].phase == msg::KitPhase::Failed as i32
    })
    .await;
    let kit = fleet.kits().await.remove(0);
    assert_eq!(kit.attempts.len(), 3, "{kit:?}");
    assert!(
        kit.attempts
            .iter()
            .all(|a| outcome(a) == msg::KitPhase::Failed),
        "{kit:?}"
    );
    let cells: Vec<&str> = kit.attempts.iter().map(|a| a.cell.as_str()).collect();
    assert!(cells.windows(2).all(|w| w[0] != w[1]), "{cells:?}");
    for (n, attempt) in (1..).zip(&kit.attempts) {
        assert!(
            kit.reason
                .contains(&format!("#{n} failed {}", attempt.cell))
                && kit.reason.contains(&attempt.reason),
            "{}",
            kit.reason
        );
    }
    // Nothing more is dispatched once it is failed.
    tokio::time::sleep(Duration::from_millis(800)).await;
    assert_eq!(fleet.kits().await[0].attempts.len(), 3);
    orch.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cell_failing_every_kit_is_quarantined_until_reset() {
    let fleet = Fleet::sqlite("att-quarantine").await;
    let policy = FailurePolicy {
        max_attempts: 3,
        breaker: BreakerConfig {
            threshold: 2,
            // Longer than the test: only the reset ends it.
            cool_down_ms: 600_000,
            max_cool_down_ms: 600_000,
        },
    };
    let orch = fleet.start_with(vec![a2b1c1()], policy).await;
    let mut a = fleet.cell("a", &full_stock()).await;
    let mut b = fleet.cell("b", &full_stock()).await;
    a.auto_failing(STEP, "arm failure at its first command");
    b.auto(STEP);
    eventually("both cells known", || fleet.knows(&["a", "b"])).await;
    fleet
        .submit("kit_design_a2b1c1", 6, msg::Priority::Normal)
        .await;
    eventually("every kit built", || fleet.all_built(6)).await;
    assert!(fleet.kits().await.iter().all(|k| k.cell == "b"));
    let health = fleet.health().await;
    let a_health = health.iter().find(|c| c.cell == "a").unwrap();
    assert_eq!(a_health.breaker(), msg::CellBreaker::Open, "{health:?}");
    assert!(a_health.quarantined_until_ms > sql_now_ms(), "{a_health:?}");
    assert_eq!(fleet.breaker("b").await, msg::CellBreaker::Closed);
    assert_eq!(orch.stats().await.failed, 2, "quarantined at the threshold");
    // While quarantined it is given nothing.
    let quarantined_at = sql_now_ms();
    fleet
        .submit("kit_design_a2b1c1", 2, msg::Priority::Normal)
        .await;
    eventually("the next kits built", || fleet.all_built(8)).await;
    let given_since = |since: i64| {
        a.received()
            .into_iter()
            .filter(|x| !x.revoked && x.assigned_at_ms > since)
            .count()
    };
    assert_eq!(given_since(quarantined_at), 0);
    // An operator's reset makes it assignable at once.
    let unknown = orchestrator::client::reset_cell(&fleet.client, &fleet.keys, "nobody", ASK).await;
    assert!(
        matches!(&unknown, Err(orchestrator::client::ClientError::Refused { reason }) if reason.contains("unknown cell")),
        "{unknown:?}"
    );
    let reset_at = sql_now_ms();
    orchestrator::client::reset_cell(&fleet.client, &fleet.keys, "a", ASK)
        .await
        .unwrap();
    assert_eq!(fleet.breaker("a").await, msg::CellBreaker::Closed);
    fleet
        .submit("kit_design_a2b1c1", 4, msg::Priority::Normal)
        .await;
    eventually("a given a kit after the reset", || async {
        given_since(reset_at) > 0
    })
    .await;
    eventually("every kit built", || fleet.all_built(12)).await;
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
