//! The assignment core: priority, capability, reassignment, blocked kits, exactly-once completion.

mod common;

use common::*;
use orchestrator::{
    CellId, Change, Completion, KitId, KitState, OrderId, Priority, Refusal, Schedule,
};
use std::collections::BTreeMap;

fn kit(order: i64) -> KitId {
    KitId {
        order: OrderId(order),
        index: 0,
    }
}

fn assigned_to(changes: &[Change], id: KitId) -> Option<(CellId, u32)> {
    changes.iter().rev().find_map(|c| match c {
        Change::Assigned { kit, cell, epoch } if *kit == id => Some((cell.clone(), *epoch)),
        _ => None,
    })
}

/// Dispatch and start the next kit of `cell`.
fn start_next(s: &mut Schedule, cell: &CellId) -> Option<(KitId, u32)> {
    let next = s.next_kit(cell)?;
    s.kit_started(next.kit, cell, next.epoch, "take-kit-tray")
        .expect("a dispatched kit starts");
    Some((next.kit, next.epoch))
}

/// Run every queue to the end in simulated time; returns each kit's start time.
fn run_to_end(
    s: &mut Schedule,
    cells: &[CellId],
    running: Vec<(usize, KitId, u32, f64)>,
) -> BTreeMap<KitId, f64> {
    let mut starts = BTreeMap::new();
    // (finish time, cell index, kit, epoch)
    let mut busy: Vec<(f64, usize, KitId, u32)> = running
        .into_iter()
        .map(|(ci, k, e, start)| (start + s.kit_secs(k), ci, k, e))
        .collect();
    while let Some(i) = (0..busy.len()).min_by(|&a, &b| busy[a].0.total_cmp(&busy[b].0)) {
        let (now, ci, k, e) = busy.swap_remove(i);
        assert_eq!(s.kit_done(k, &cells[ci], e, true, 0), Completion::Recorded);
        if let Some((next, epoch)) = start_next(s, &cells[ci]) {
            starts.insert(next, now);
            busy.push((now + s.kit_secs(next), ci, next, epoch));
        }
    }
    starts
}

#[test]
fn a_high_priority_order_after_ten_normal_ones_starts_before_the_unstarted_normal_ones() {
    for cell_count in [1, 3] {
        let cells: Vec<CellId> = (0..cell_count).map(|i| CellId(format!("c{i}"))).collect();
        let mut s = Schedule::new([m2l1()]);
        for c in &cells {
            s.report_cell(cell(&c.0, 100));
        }
        for id in 1..=10 {
            s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
        }
        let running: Vec<_> = cells
            .iter()
            .enumerate()
            .filter_map(|(ci, c)| start_next(&mut s, c).map(|(k, e)| (ci, k, e, 0.0)))
            .collect();
        let started: Vec<KitId> = running.iter().map(|r| r.1).collect();
        let changes = s.submit(order(11, "kit-m2l1", Priority::High)).unwrap();
        assert!(assigned_to(&changes, kit(11)).is_some());

        let starts = run_to_end(&mut s, &cells, running);
        let high = starts[&kit(11)];
        let unstarted: Vec<KitId> = (1..=10).map(kit).filter(|k| !started.contains(k)).collect();
        assert_eq!(unstarted.len(), 10 - cell_count);
        for k in unstarted {
            assert!(
                high <= starts[&k],
                "{cell_count} cells: high kit started at {high}, normal {k} at {}",
                starts[&k]
            );
        }
        if cell_count == 1 {
            // One cell: the high kit is strictly the next one.
            assert!(starts.values().filter(|&&t| t < high).count() == 0);
        }
        assert!(s.kits().all(|k| matches!(k.state, KitState::Done { .. })));
    }
}

#[test]
fn a_cell_without_a_sku_never_receives_a_kit_needing_it() {
    let mut s = Schedule::new([m2l1(), ringed()]);
    let mut no_ring = cell("no-ring", 100);
    no_ring.stock.remove(RING);
    no_ring.speed = 5.0; // the fastest cell, so quickest finish would love to use it
    s.report_cell(no_ring);
    s.report_cell(cell("a", 100));
    s.report_cell(cell("b", 100));
    let mut changes = Vec::new();
    for id in 1..=40 {
        let design = if id % 2 == 0 { "kit-ring" } else { "kit-m2l1" };
        changes.extend(s.submit(order(id, design, Priority::Normal)).unwrap());
    }
    // Losing a cell moves its kits; the SKU-less cell must still get none of the ring kits.
    changes.extend(s.cell_lost(&CellId("a".into())));
    let mut no_ring_kits = 0;
    for change in &changes {
        if let Change::Assigned { kit, cell, .. } = change
            && cell.0 == "no-ring"
        {
            no_ring_kits += 1;
            assert_eq!(
                s.kit(*kit).unwrap().design,
                "kit-m2l1",
                "{kit} sent to no-ring"
            );
        }
    }
    assert!(
        no_ring_kits > 0,
        "the fast cell should have taken m2l1 kits"
    );
}

#[test]
fn a_cell_lacking_an_effector_or_a_skill_is_not_eligible() {
    let mut s = Schedule::new([m2l1(), inspected()]);
    let mut no_gripper = cell("no-gripper", 100);
    no_gripper.effectors[0].skus.remove(LARGE);
    let mut no_skill = cell("no-skill", 100);
    no_skill.speed = 3.0;
    let mut skilled = cell("skilled", 100);
    skilled.skills.insert("inspect-part".into());
    for report in [no_gripper, no_skill, skilled] {
        s.report_cell(report);
    }
    for id in 1..=10 {
        let changes = s
            .submit(order(id, "kit-inspected", Priority::Normal))
            .unwrap();
        assert_eq!(assigned_to(&changes, kit(id)).unwrap().0.0, "skilled");
    }
    for id in 11..=20 {
        let changes = s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
        assert_ne!(assigned_to(&changes, kit(id)).unwrap().0.0, "no-gripper");
    }
}

#[test]
fn quickest_finish_prefers_the_faster_cell_and_counts_its_queue() {
    let mut s = Schedule::new([m2l1()]);
    let mut fast = cell("fast", 100);
    fast.speed = 2.0;
    s.report_cell(cell("slow", 100));
    s.report_cell(fast);
    let mut per_cell: BTreeMap<String, u32> = BTreeMap::new();
    for id in 1..=30 {
        let changes = s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
        *per_cell
            .entry(assigned_to(&changes, kit(id)).unwrap().0.0)
            .or_default() += 1;
    }
    // Twice as fast: about twice the kits, and both cells finish within one kit of each other.
    assert_eq!(per_cell["fast"], 20);
    assert_eq!(per_cell["slow"], 10);
}

#[test]
fn stock_is_reserved_for_queued_kits() {
    let mut s = Schedule::new([m2l1()]);
    let mut small = cell("small", 100);
    small.stock.insert(LARGE.into(), 2);
    small.speed = 10.0;
    s.report_cell(small);
    s.report_cell(cell("big", 100));
    let mut on_small = 0;
    for id in 1..=10 {
        let changes = s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
        on_small += u32::from(assigned_to(&changes, kit(id)).unwrap().0.0 == "small");
    }
    assert_eq!(on_small, 2, "two large gears make two kits");
}

#[test]
fn unknown_or_unbuildable_designs_are_refused_with_the_reason() {
    let mut s = Schedule::new([m2l1(), ringed(), inspected()]);
    let mut a = cell("a", 100);
    a.stock.remove(RING);
    s.report_cell(a);
    assert_eq!(
        s.check("kit-nope", 1),
        Err(Refusal::UnknownDesign {
            design: "kit-nope".into()
        })
    );
    assert_eq!(s.check("kit-m2l1", 0), Err(Refusal::ZeroQuantity));
    let ring = s.check("kit-ring", 1).unwrap_err().to_string();
    assert!(
        ring.contains("a: has 0 of SKU sku_part_ring_gear free"),
        "{ring}"
    );
    let skill = s.check("kit-inspected", 1).unwrap_err().to_string();
    assert!(skill.contains("lacks skill inspect-part"), "{skill}");
    assert!(s.check("kit-m2l1", 5).is_ok());
    s.cell_lost(&CellId("a".into()));
    let lost = s.check("kit-m2l1", 1).unwrap_err().to_string();
    assert!(lost.contains("a: lost"), "{lost}");
}

#[test]
fn a_lost_cells_kits_are_reassigned_under_a_new_epoch() {
    let mut s = Schedule::new([m2l1()]);
    let (a, b) = (CellId("a".into()), CellId("b".into()));
    s.report_cell(cell("a", 100));
    s.report_cell(cell("b", 100));
    for id in 1..=6 {
        s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
    }
    let on_a = s.queue(&a);
    assert_eq!(on_a.len(), 3);
    let (building, epoch) = start_next(&mut s, &a).unwrap();

    let changes = s.cell_lost(&a);
    assert!(s.queue(&a).is_empty());
    for k in &on_a {
        let (to, new_epoch) = assigned_to(&changes, *k).expect("every kit of a reassigned");
        assert_eq!(to, b);
        assert_eq!(new_epoch, 2);
    }
    assert_eq!(s.queue(&b).len(), 6);
    // Reports quoting the old epoch are stale, and a's start report is refused.
    assert!(s.kit_started(building, &a, epoch, "put-part").is_err());
    assert!(s.next_kit(&a).is_none());
}

#[test]
fn a_stale_completion_is_reconciled_once_and_never_counted_twice() {
    let mut s = Schedule::new([m2l1()]);
    let (a, b) = (CellId("a".into()), CellId("b".into()));
    s.report_cell(cell("a", 100));
    s.report_cell(cell("b", 100));
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    s.submit(order(2, "kit-m2l1", Priority::Normal)).unwrap();
    let (k1, e1) = start_next(&mut s, &a).unwrap();
    s.cell_lost(&a);
    assert_eq!(
        s.kit(k1).unwrap().state,
        KitState::Assigned { cell: b.clone() }
    );

    // b is dispatched the moved kit, then a comes back and says it had finished it.
    let mut dispatched = Vec::new();
    while let Some(d) = s.next_kit(&b) {
        dispatched.push(d);
    }
    let moved = dispatched.iter().find(|d| d.kit == k1).unwrap().clone();
    s.report_cell(cell("a", 100));
    assert_eq!(
        s.kit_done(k1, &a, e1, true, 0),
        Completion::Reconciled {
            revoked: Some(b.clone())
        }
    );
    assert_eq!(
        s.kit(k1).unwrap().state,
        KitState::Done {
            cell: a.clone(),
            verified: true
        }
    );
    assert!(!s.queue(&b).contains(&k1));
    // b's own completion of it, and a's repeat, are duplicates.
    assert_eq!(
        s.kit_done(k1, &b, moved.epoch, true, 0),
        Completion::Duplicate
    );
    assert_eq!(s.kit_done(k1, &a, e1, true, 0), Completion::Duplicate);
}

#[test]
fn a_faulted_cell_is_emptied_and_told_to_drop_its_kits() {
    let mut s = Schedule::new([m2l1()]);
    let (a, b) = (CellId("a".into()), CellId("b".into()));
    s.report_cell(cell("a", 100));
    s.report_cell(cell("b", 100));
    for id in 1..=4 {
        s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
    }
    let (k, _) = start_next(&mut s, &a).unwrap();
    let changes = s.cell_fault(&a, "gripper jammed");
    assert!(changes.contains(&Change::Revoked {
        kit: k,
        cell: a.clone()
    }));
    assert_eq!(assigned_to(&changes, k).unwrap().0, b);
    assert!(s.queue(&a).is_empty());
    assert_eq!(s.queue(&b).len(), 4);
    // While faulted it gets nothing; a report without the fault brings it back.
    let changes = s.submit(order(5, "kit-m2l1", Priority::Normal)).unwrap();
    assert_eq!(assigned_to(&changes, kit(5)).unwrap().0, b);
    s.report_cell(cell("a", 100));
    let changes = s.submit(order(6, "kit-m2l1", Priority::Normal)).unwrap();
    assert_eq!(assigned_to(&changes, kit(6)).unwrap().0, a);
}

#[test]
fn a_blocked_kit_moves_to_another_cell_or_stays_blocked_without_looping() {
    let mut s = Schedule::new([m2l1()]);
    let (a, b) = (CellId("a".into()), CellId("b".into()));
    s.report_cell(cell("a", 100));
    s.report_cell(cell("b", 100));
    s.submit(order(1, "kit-m2l1", Priority::Normal)).unwrap();
    let (k, e) = start_next(&mut s, &a).unwrap();

    let changes = s
        .kit_blocked(k, &a, e, "not enough parts: sku_part_large_gear")
        .unwrap();
    let (to, e2) = assigned_to(&changes, k).unwrap();
    assert_eq!(to, b);

    let (k2, e2b) = start_next(&mut s, &b).unwrap();
    assert_eq!((k2, e2b), (k, e2));
    let changes = s
        .kit_blocked(k, &b, e2, "not enough parts: sku_part_large_gear")
        .unwrap();
    let [
        Change::Blocked {
            kit: blocked,
            reason,
        },
    ] = changes.as_slice()
    else {
        panic!("expected one Blocked change, got {changes:?}");
    };
    assert_eq!(*blocked, k);
    assert!(reason.contains("b reported: not enough parts"), "{reason}");
    assert!(reason.contains("a: reported this kit blocked"), "{reason}");
    assert!(matches!(s.kit(k).unwrap().state, KitState::Blocked { .. }));

    // The same reports again change nothing: no retry loop.
    for _ in 0..3 {
        assert!(s.report_cell(cell("a", 100)).is_empty());
        assert!(s.report_cell(cell("b", 100)).is_empty());
    }
    assert!(s.next_kit(&a).is_none() && s.next_kit(&b).is_none());
    // A restocked cell (its report changed) gets one more try.
    let changes = s.report_cell(cell("a", 200));
    assert_eq!(assigned_to(&changes, k).unwrap().0, a);
}

#[test]
fn kits_wait_queued_until_a_cell_reports_and_an_order_submitted_twice_is_placed_once() {
    let mut s = Schedule::new([m2l1()]);
    assert!(
        s.submit(order_of(1, "kit-m2l1", 3, Priority::Normal))
            .unwrap()
            .is_empty()
    );
    assert!(s.kits().all(|k| k.state == KitState::Queued));
    let changes = s.report_cell(cell("a", 100));
    assert_eq!(changes.len(), 3);
    assert!(
        s.submit(order_of(1, "kit-m2l1", 3, Priority::Normal))
            .unwrap()
            .is_empty()
    );
    assert_eq!(s.queue(&CellId("a".into())).len(), 3);
}

#[test]
fn rebalance_never_moves_dispatched_kits_nor_lengthens_the_makespan() {
    let mut s = Schedule::new([m2l1(), ringed()]);
    for (name, speed) in [("a", 1.0), ("b", 1.3), ("c", 0.7)] {
        let mut report = cell(name, 100);
        report.speed = speed;
        s.report_cell(report);
    }
    for id in 1..=31 {
        let design = if id % 3 == 0 { "kit-ring" } else { "kit-m2l1" };
        s.submit(order(id, design, Priority::Normal)).unwrap();
    }
    let cells: Vec<CellId> = ["a", "b", "c"].map(CellId::from).to_vec();
    let heads: Vec<KitId> = cells.iter().map(|c| s.next_kit(c).unwrap().kit).collect();
    let latest = |s: &Schedule| s.finish_secs().iter().map(|f| f.1).fold(0.0, f64::max);
    let before = latest(&s);
    let changes = s.rebalance();
    assert!(latest(&s) <= before + 1e-9);
    for (c, head) in cells.iter().zip(&heads) {
        assert_eq!(
            s.queue(c).first(),
            Some(head),
            "dispatched kit moved off {c}"
        );
    }
    for change in &changes {
        let Change::Assigned { kit, epoch, .. } = change else {
            panic!("rebalance only reassigns: {change:?}");
        };
        assert!(!heads.contains(kit));
        assert!(*epoch >= 2);
    }
    // Rebalanced twice, nothing moves.
    assert!(s.rebalance().is_empty());
}

#[test]
fn one_schedule_places_by_either_policy_and_round_robin_takes_the_cells_in_turn() {
    let cells: Vec<CellId> = (0..3).map(|i| CellId(format!("c{i}"))).collect();
    let placed = |policy: orchestrator::PolicyName| {
        let mut s = Schedule::new([m2l1()]);
        s.set_assign_policy(policy.build());
        for c in &cells {
            s.report_cell(cell(&c.0, 100));
        }
        let mut on = Vec::new();
        for id in 1..=6 {
            let changes = s.submit(order(id, "kit-m2l1", Priority::Normal)).unwrap();
            on.push(assigned_to(&changes, kit(id)).unwrap().0.0);
        }
        (s.assign_policy(), on)
    };
    let (name, on) = placed(orchestrator::PolicyName::RoundRobin);
    assert_eq!(name, "round-robin");
    assert_eq!(on, ["c0", "c1", "c2", "c0", "c1", "c2"]);
    // Equal cells: quickest finish spreads the kits too, always onto the least loaded cell.
    let (name, on) = placed(orchestrator::PolicyName::QuickestFinish);
    assert_eq!(name, "quickest-finish");
    for c in &cells {
        assert_eq!(on.iter().filter(|x| **x == c.0).count(), 2, "{on:?}");
    }
}
