//! The assignment core with failed kits: attempts per kit, the soft preference for another cell,
//! and each cell's circuit breaker (quarantine, probe, reset), all in simulated time.

mod common;

use common::*;
use orchestrator::{
    BreakerConfig, CellId, Change, FailurePolicy, Health, KitId, KitState, Outcome, Priority,
    Schedule,
};

const POLICY: FailurePolicy = FailurePolicy {
    max_attempts: 3,
    breaker: BreakerConfig {
        threshold: 2,
        cool_down_ms: 30_000,
        max_cool_down_ms: 600_000,
    },
};

fn schedule(cells: &[&str]) -> Schedule {
    let mut s = Schedule::new([m2l1()]);
    s.set_policy(POLICY);
    for c in cells {
        s.report_cell(cell(c, 100));
    }
    s
}

/// Dispatch and start the next kit of `cell`.
fn start(s: &mut Schedule, cell: &CellId) -> Option<(KitId, u32)> {
    let next = s.next_kit(cell)?;
    s.kit_started(next.kit, cell, next.epoch, "take-kit-tray")
        .expect("a dispatched kit starts");
    Some((next.kit, next.epoch))
}

fn holder(s: &Schedule, kit: KitId) -> Option<CellId> {
    match &s.kit(kit)?.state {
        KitState::Assigned { cell } | KitState::Building { cell, .. } => Some(cell.clone()),
        _ => None,
    }
}

fn health(s: &Schedule, cell: &str) -> Health {
    s.health()
        .into_iter()
        .find(|(c, ..)| c.0 == cell)
        .map(|(_, _, h)| h)
        .expect("a known cell")
}

#[test]
fn a_failed_kit_goes_to_the_other_cell_and_keeps_both_attempts() {
    let mut s = schedule(&["a", "b"]);
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    let first = holder(&s, kit1()).unwrap();
    let other = CellId::from(if first.0 == "a" { "b" } else { "a" });
    let (k, e) = start(&mut s, &first).unwrap();
    let changes = s
        .kit_failed(k, &first, e, "gripper slipped", 1_000)
        .unwrap();
    assert!(
        changes.iter().any(
            |c| matches!(c, Change::Assigned { kit, cell, .. } if *kit == k && *cell == other)
        ),
        "{changes:?}"
    );
    let (k, e) = start(&mut s, &other).unwrap();
    s.kit_done(k, &other, e, true, 2_000);
    let attempts = s.attempts(k);
    assert_eq!(attempts.len(), 2);
    assert_eq!(
        (
            attempts[0].outcome,
            &attempts[0].cell,
            attempts[0].reason.as_str()
        ),
        (Outcome::Failed, &first, "gripper slipped")
    );
    assert_eq!(
        (attempts[1].outcome, &attempts[1].cell),
        (Outcome::Built, &other)
    );
}

#[test]
fn with_one_cell_the_failed_kit_goes_back_to_it() {
    let mut s = schedule(&["a"]);
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    let a = CellId::from("a");
    let (k, e) = start(&mut s, &a).unwrap();
    s.kit_failed(k, &a, e, "dropped", 0).unwrap();
    assert_eq!(holder(&s, k), Some(a), "a soft preference, not a ban");
}

#[test]
fn a_kit_failing_every_attempt_is_failed_with_every_reason() {
    let mut s = schedule(&["a", "b"]);
    s.set_policy(FailurePolicy {
        breaker: BreakerConfig {
            threshold: 0,
            ..POLICY.breaker
        },
        ..POLICY
    });
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    let mut last = Vec::new();
    for n in 1..=3 {
        let cell = holder(&s, kit1()).expect("placed again");
        let (k, e) = start(&mut s, &cell).unwrap();
        last = s.kit_failed(k, &cell, e, &format!("fault {n}"), n).unwrap();
    }
    let Some(KitState::Failed { reason }) = s.kit(kit1()).map(|k| k.state.clone()) else {
        panic!("{:?}", s.kit(kit1()))
    };
    for n in 1..=3 {
        assert!(reason.contains(&format!("#{n} failed")), "{reason}");
        assert!(reason.contains(&format!("fault {n}")), "{reason}");
    }
    assert!(
        matches!(&last[..], [Change::Failed { reason: r, .. }] if *r == reason),
        "{last:?}"
    );
    let cells: Vec<&str> = s
        .attempts(kit1())
        .iter()
        .map(|a| a.cell.0.as_str())
        .collect();
    assert!(
        cells.windows(2).all(|w| w[0] != w[1]),
        "alternates: {cells:?}"
    );
}

#[test]
fn one_failure_short_of_the_threshold_the_cell_still_gets_kits() {
    let mut s = schedule(&["a"]);
    s.submit(order_of(1, "kit-m2l1", 2, Priority::Normal))
        .unwrap();
    let a = CellId::from("a");
    let (k, e) = start(&mut s, &a).unwrap();
    s.kit_failed(k, &a, e, "dropped", 0).unwrap();
    assert_eq!(health(&s, "a"), Health::Healthy { failures: 1 });
    assert!(start(&mut s, &a).is_some());
}

#[test]
fn a_quarantined_cell_sheds_its_kits_to_the_healthy_one() {
    let mut s = schedule(&["a", "b"]);
    s.submit(order_of(1, "kit-m2l1", 6, Priority::Normal))
        .unwrap();
    let (a, b) = (CellId::from("a"), CellId::from("b"));
    for at in [0, 10] {
        let (k, e) = start(&mut s, &a).unwrap();
        s.kit_failed(k, &a, e, "arm stalls", at).unwrap();
    }
    assert_eq!(health(&s, "a"), Health::Quarantined { until_ms: 30_010 });
    assert!(s.queue(&a).is_empty(), "{:?}", s.queue(&a));
    assert_eq!(s.queue(&b).len(), 6);
    assert!(s.tick(30_009).is_empty(), "still quarantined");
    assert_eq!(health(&s, "a"), Health::Quarantined { until_ms: 30_010 });
}

/// Only a quarantined cell can build the kit: it waits, blocked with the reason, then is the probe.
#[test]
fn after_the_cool_down_one_probe_kit_then_healthy_again() {
    let mut s = schedule(&["a"]);
    s.submit(order_of(1, "kit-m2l1", 3, Priority::Normal))
        .unwrap();
    let a = CellId::from("a");
    for at in [0, 10] {
        let (k, e) = start(&mut s, &a).unwrap();
        s.kit_failed(k, &a, e, "arm stalls", at).unwrap();
    }
    let blocked: Vec<_> = s
        .kits()
        .filter_map(|k| match &k.state {
            KitState::Blocked { reason } => Some(reason.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(blocked.len(), 3, "{blocked:?}");
    assert!(blocked[0].contains("quarantined until"), "{blocked:?}");
    s.tick(30_010);
    assert_eq!(health(&s, "a"), Health::Probation);
    assert_eq!(s.queue(&a).len(), 1, "one probe at a time");
    let (k, e) = start(&mut s, &a).unwrap();
    s.kit_done(k, &a, e, true, 40_000);
    assert_eq!(health(&s, "a"), Health::Healthy { failures: 0 });
    s.tick(40_001);
    assert_eq!(s.queue(&a).len(), 2, "healthy: every waiting kit");
}

#[test]
fn a_failed_probe_quarantines_again_for_twice_as_long() {
    let mut s = schedule(&["a"]);
    s.submit(order_of(1, "kit-m2l1", 3, Priority::Normal))
        .unwrap();
    let a = CellId::from("a");
    for at in [0, 0] {
        let (k, e) = start(&mut s, &a).unwrap();
        s.kit_failed(k, &a, e, "arm stalls", at).unwrap();
    }
    s.tick(30_000);
    let (k, e) = start(&mut s, &a).unwrap();
    s.kit_failed(k, &a, e, "arm stalls", 31_000).unwrap();
    assert_eq!(health(&s, "a"), Health::Quarantined { until_ms: 91_000 });
}

#[test]
fn a_reset_makes_a_quarantined_cell_assignable_at_once() {
    let mut s = schedule(&["a"]);
    s.submit(order_of(1, "kit-m2l1", 3, Priority::Normal))
        .unwrap();
    let a = CellId::from("a");
    for at in [0, 0] {
        let (k, e) = start(&mut s, &a).unwrap();
        s.kit_failed(k, &a, e, "arm stalls", at).unwrap();
    }
    let changes = s.reset_cell(&a).expect("a known cell");
    assert_eq!(health(&s, "a"), Health::Healthy { failures: 0 });
    let placed = changes
        .iter()
        .filter(|c| matches!(c, Change::Assigned { cell, .. } if *cell == a))
        .count();
    assert_eq!(placed, 3, "{changes:?}");
    assert!(s.reset_cell(&CellId::from("nobody")).is_none());
}

#[test]
fn a_blocked_report_is_not_a_failure() {
    let mut s = schedule(&["a", "b"]);
    s.submit(order_of(1, "kit-m2l1", 2, Priority::Normal))
        .unwrap();
    let a = CellId::from("a");
    for _ in 0..2 {
        if let Some((k, e)) = start(&mut s, &a) {
            s.kit_blocked(k, &a, e, "not enough parts").unwrap();
        }
    }
    assert_eq!(health(&s, "a"), Health::Healthy { failures: 0 });
}

#[test]
fn restored_attempts_count_towards_the_limit() {
    let mut s = schedule(&["a", "b"]);
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    for n in 1..=2 {
        let cell = holder(&s, kit1()).unwrap();
        let (k, e) = start(&mut s, &cell).unwrap();
        s.kit_failed(k, &cell, e, "slipped", n).unwrap();
    }
    let kits: Vec<_> = s.kits().cloned().collect();
    let attempts: Vec<_> = s
        .attempts(kit1())
        .iter()
        .map(|a| (kit1(), a.clone()))
        .collect();
    let mut again = schedule(&["a", "b"]);
    again.restore(kits);
    again.restore_attempts(attempts);
    again.report_cell(cell("a", 99));
    let cell = holder(&again, kit1()).expect("placed after the restart");
    let (k, e) = start(&mut again, &cell).unwrap();
    again.kit_failed(k, &cell, e, "slipped", 3).unwrap();
    assert!(matches!(
        again.kit(k).map(|k| &k.state),
        Some(KitState::Failed { .. })
    ));
}

/// The state before a restart's placement was lost: the kit is restored building at the epoch
/// whose failure is already recorded, and the cell reports that failure again.
#[test]
fn a_failure_reported_again_after_a_restart_is_one_attempt() {
    let mut s = schedule(&["a", "b"]);
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    let on = holder(&s, kit1()).unwrap();
    let (k, e) = start(&mut s, &on).unwrap();
    let building: Vec<_> = s.kits().cloned().collect();
    s.kit_failed(k, &on, e, "slipped", 1).unwrap();
    let attempts: Vec<_> = s.attempts(k).iter().map(|a| (k, a.clone())).collect();
    let mut again = schedule(&[]);
    again.restore(building);
    again.restore_attempts(attempts);
    again.report_cell(cell(&on.0, 100));
    again.kit_failed(k, &on, e, "slipped", 2).unwrap();
    assert_eq!(again.attempts(k).len(), 1);
}

fn kit1() -> KitId {
    KitId {
        order: orchestrator::OrderId(1),
        index: 0,
    }
}
