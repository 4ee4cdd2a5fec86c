//! The orchestrator's protocol as plain functions: events into a [`Dispatcher`], effects out,
//! no Zenoh and no SQL. The fake-cell tests in `service_fleet.rs` run the same rules over a
//! real bus and store.

mod common;

use std::collections::BTreeMap;

use common::{MEDIUM, cell, m2l1, order_of};
use orchestrator::dispatch::{DispatchConfig, KitReport, Reported, Unread};
use orchestrator::store::Completed;
use orchestrator::{
    CellId, CellReport, Dispatcher, Effect, Event, Kit, KitId, KitState, OrderId, Priority,
    Schedule,
};
use wire::msg;

const GRACE_MS: i64 = 3_000;

fn config() -> DispatchConfig {
    DispatchConfig {
        default_tool_change_secs: 8.0,
        restore_grace_ms: GRACE_MS,
        max_order_quantity: 100,
    }
}

fn dispatcher_over(kits: Vec<Kit>) -> Dispatcher {
    let design = m2l1();
    let mut schedule = Schedule::new([design.clone()]);
    schedule.restore(kits);
    let designs = BTreeMap::from([(design.name.clone(), design)]);
    Dispatcher::new(schedule, designs, config(), 0)
}

/// A cell's status on the wire, as `report` describes it.
fn status_of(report: &CellReport) -> Box<msg::CellStatus> {
    Box::new(msg::CellStatus {
        cell: report.cell.0.clone(),
        state: if report.fault.is_some() {
            msg::CellState::Faulted as i32
        } else {
            msg::CellState::Idle as i32
        },
        stock: report.stock.iter().map(|(k, v)| (k.clone(), *v)).collect(),
        capabilities: Some(msg::Capabilities {
            skills: report.skills.iter().cloned().collect(),
            effectors: report
                .effectors
                .iter()
                .map(|e| msg::EndEffectorCapability {
                    name: e.name.clone(),
                    skus: e.skus.iter().cloned().collect(),
                })
                .collect(),
            speed: report.speed,
            tool_change_secs: report.tool_change_secs,
            ..Default::default()
        }),
        ..Default::default()
    })
}

fn id(c: &str) -> CellId {
    CellId(c.into())
}

/// Bring `name` up with `per_sku` of every part.
fn join(d: &mut Dispatcher, name: &str, per_sku: u32) -> Vec<Effect> {
    let mut fx = d.handle(Event::CellAlive(id(name)), 0);
    fx.extend(d.handle(Event::Status(id(name), status_of(&cell(name, per_sku))), 0));
    fx
}

fn kit(order: i64, index: u32) -> KitId {
    KitId {
        order: OrderId(order),
        index,
    }
}

fn report(k: KitId, epoch: u32, phase: Reported) -> KitReport {
    KitReport {
        kit: k,
        epoch,
        phase,
        slots: Vec::new(),
    }
}

/// The assignments put (not revoked) in `fx`, as (cell, kit index, epoch), written or not.
fn sent(fx: &[Effect]) -> Vec<(String, u32, u64)> {
    fx.iter()
        .filter_map(|e| match e {
            Effect::Dispatch {
                cell, assignment, ..
            }
            | Effect::Put { cell, assignment }
                if !assignment.revoked =>
            {
                Some((cell.0.clone(), assignment.kit_index, assignment.epoch))
            }
            _ => None,
        })
        .collect()
}

/// The cells whose assignment `fx` revokes.
fn revoked(fx: &[Effect]) -> Vec<String> {
    fx.iter()
        .filter_map(|e| match e {
            Effect::Put { cell, assignment } if assignment.revoked => Some(cell.0.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn a_dispatch_is_written_before_it_is_put_and_put_again_until_the_cell_acknowledges_it() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    let fx = d
        .accept(order_of(1, "kit-m2l1", 2, Priority::Normal), 0)
        .unwrap();
    // Persisted first (the queued rows), then the one dispatch the cell gets at a time.
    assert!(matches!(fx.first(), Some(Effect::Apply(_))), "{fx:?}");
    assert!(
        matches!(fx.last(), Some(Effect::Dispatch { kit, .. }) if kit.state == KitState::Assigned { cell: id("a") })
    );
    assert_eq!(sent(&fx), [("a".to_string(), 0, 1)]);
    assert_eq!(d.outstanding(&id("a")), Some((kit(1, 0), 1)));

    // Unacknowledged: put again on every tick, nothing new dispatched.
    let fx = d.handle(Event::Tick, 500);
    assert!(
        matches!(fx.as_slice(), [Effect::Put { cell, assignment }]
            if *cell == id("a") && !assignment.revoked && assignment.epoch == 1
                && assignment.kit_index == 0),
        "{fx:?}"
    );
    // Building acknowledges it: its row is written once, and ticks put nothing more.
    let fx = d.handle(
        Event::Kit(
            id("a"),
            report(kit(1, 0), 1, Reported::Building("take-part".into())),
        ),
        600,
    );
    assert!(matches!(fx.as_slice(), [Effect::SaveKit(_)]), "{fx:?}");
    assert!(sent(&d.handle(Event::Tick, 1_000)).is_empty());
    assert_eq!(d.stats().dispatched, 1);
}

#[test]
fn a_dispatch_whose_row_was_not_written_is_written_and_put_on_the_next_tick() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    d.accept(order_of(1, "kit-m2l1", 1, Priority::Normal), 0)
        .unwrap();
    let fx = d.handle(
        Event::Unpersisted {
            cell: id("a"),
            kit: kit(1, 0),
            epoch: 1,
        },
        10,
    );
    assert!(fx.is_empty(), "{fx:?}");
    let fx = d.handle(Event::Tick, 500);
    assert!(
        matches!(fx.as_slice(), [Effect::Dispatch { cell, .. }] if *cell == id("a")),
        "{fx:?}"
    );
    // Written this time: put again as usual.
    assert!(matches!(
        d.handle(Event::Tick, 1_000).as_slice(),
        [Effect::Put { .. }]
    ));
}

#[test]
fn a_lost_cells_kit_is_revoked_from_it_and_dispatched_to_another() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    let fx = d
        .accept(order_of(1, "kit-m2l1", 1, Priority::Normal), 0)
        .unwrap();
    assert_eq!(sent(&fx), [("a".to_string(), 0, 1)]);
    join(&mut d, "b", 10);
    let fx = d.handle(Event::CellLost(id("a")), 100);
    // Revoked from a (it may only be partitioned), then a new epoch for b.
    assert_eq!(revoked(&fx), ["a"]);
    assert_eq!(sent(&fx), [("b".to_string(), 0, 2)]);
    assert_eq!(d.stats().revoked, 1);

    // a comes back and reports the old epoch built: the store says it is the first
    // completion, so it is reconciled, and b's assignment is taken back.
    d.handle(Event::CellAlive(id("a")), 200);
    let fx = d.handle(
        Event::Kit(id("a"), report(kit(1, 0), 1, Reported::Built(true))),
        300,
    );
    assert!(
        matches!(fx.as_slice(), [Effect::Complete { epoch: 1, .. }]),
        "{fx:?}"
    );
    let fx = d.handle(
        Event::Completed {
            cell: id("a"),
            kit: kit(1, 0),
            epoch: 1,
            verified: true,
            recorded: Completed::First { reconciled: true },
        },
        310,
    );
    assert_eq!(revoked(&fx), ["b"]);
    assert!(
        fx.iter()
            .any(|e| matches!(e, Effect::AddAttempt { number: 1, .. }))
    );
    assert_eq!(d.stats().reconciled, 1);
    assert!(matches!(
        d.schedule().kit(kit(1, 0)).unwrap().state,
        KitState::Done { .. }
    ));
}

#[test]
fn a_report_of_an_older_epoch_is_ignored() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    d.accept(order_of(1, "kit-m2l1", 1, Priority::Normal), 0)
        .unwrap();
    join(&mut d, "b", 10);
    d.handle(Event::CellLost(id("a")), 100);
    d.handle(Event::CellAlive(id("a")), 200);
    // a's failure of epoch 1 is stale: the kit is b's at epoch 2.
    let fx = d.handle(
        Event::Kit(
            id("a"),
            report(kit(1, 0), 1, Reported::Failed("dropped".into())),
        ),
        300,
    );
    assert!(fx.is_empty(), "{fx:?}");
    assert_eq!(d.stats().failed, 0);
    assert_eq!(d.outstanding(&id("b")), Some((kit(1, 0), 2)));
}

#[test]
fn a_duplicate_completion_is_counted_and_changes_nothing() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    d.accept(order_of(1, "kit-m2l1", 1, Priority::Normal), 0)
        .unwrap();
    let built = |recorded| Event::Completed {
        cell: id("a"),
        kit: kit(1, 0),
        epoch: 1,
        verified: true,
        recorded,
    };
    d.handle(built(Completed::First { reconciled: false }), 100);
    let fx = d.handle(
        built(Completed::Duplicate {
            cell: id("a"),
            epoch: 1,
        }),
        200,
    );
    assert!(fx.is_empty(), "{fx:?}");
    assert_eq!((d.stats().completed, d.stats().duplicates), (1, 1));
    assert_eq!(d.outstanding(&id("a")), None);
}

#[test]
fn an_old_blocked_report_answering_a_new_assignment_is_taken_for_it() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    d.accept(order_of(1, "kit-m2l1", 1, Priority::Normal), 0)
        .unwrap();
    let blocked = |epoch| {
        Event::Kit(
            id("a"),
            report(
                kit(1, 0),
                epoch,
                Reported::Blocked("not enough parts".into()),
            ),
        )
    };
    d.handle(blocked(1), 100);
    assert!(matches!(
        d.schedule().kit(kit(1, 0)).unwrap().state,
        KitState::Blocked { .. }
    ));
    // Restocked: the kit is given back under epoch 2, and the cell answers with its old
    // blocked report, which frees its dispatch slot instead of leaving it waiting.
    let mut restocked = cell("a", 20);
    restocked.stock.insert(MEDIUM.into(), 30);
    let fx = d.handle(Event::Status(id("a"), status_of(&restocked)), 200);
    assert_eq!(sent(&fx), [("a".to_string(), 0, 2)]);
    d.handle(blocked(1), 300);
    assert_eq!(d.stats().blocked, 2);
    assert_ne!(d.outstanding(&id("a")), Some((kit(1, 0), 2)));
}

#[test]
fn a_restored_building_kit_waits_out_the_grace_for_its_cell_then_moves() {
    let mut kits = order_of(1, "kit-m2l1", 1, Priority::Normal);
    kits[0].epoch = 1;
    kits[0].state = KitState::Building {
        cell: id("a"),
        action: "take-part".into(),
    };
    let mut d = dispatcher_over(kits);
    assert_eq!(d.outstanding(&id("a")), Some((kit(1, 0), 1)));
    join(&mut d, "b", 10);
    // Within the grace: put again to a (it may be back any moment), b gets nothing.
    let fx = d.handle(Event::Tick, GRACE_MS - 1);
    assert_eq!(sent(&fx), [("a".to_string(), 0, 1)]);
    // Past it, a has not shown its token: the kit is revoked from a and goes to b.
    let fx = d.handle(Event::Tick, GRACE_MS);
    assert_eq!(revoked(&fx), ["a"]);
    assert_eq!(sent(&fx), [("b".to_string(), 0, 2)]);
}

#[test]
fn a_faulted_cell_loses_its_kit_and_gets_none_until_it_clears() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    d.accept(order_of(1, "kit-m2l1", 2, Priority::Normal), 0)
        .unwrap();
    let mut faulted = cell("a", 10);
    faulted.fault = Some("gripper jammed".into());
    let fx = d.handle(Event::Status(id("a"), status_of(&faulted)), 100);
    assert_eq!(revoked(&fx), ["a"]);
    assert!(sent(&fx).is_empty());
    assert!(sent(&d.handle(Event::Tick, 600)).is_empty());
    let fx = d.handle(Event::Status(id("a"), status_of(&cell("a", 10))), 700);
    assert_eq!(sent(&fx).len(), 1, "{fx:?}");
}

#[test]
fn orders_are_admitted_or_refused_with_their_reason() {
    let mut d = dispatcher_over(Vec::new());
    join(&mut d, "a", 10);
    assert!(d.admit("kit-m2l1", 2, msg::Priority::High as i32).is_ok());
    let over = d.admit("kit-m2l1", 101, 0).unwrap_err();
    assert!(over.contains("cap of 100"), "{over}");
    let unknown = d.admit("kit-zzz", 1, 0).unwrap_err();
    assert!(unknown.contains("known designs are kit-m2l1"), "{unknown}");
    assert!(d.admit("kit-m2l1", 1, 99).unwrap_err().contains("priority"));
}

#[test]
fn a_kit_report_naming_another_cell_or_a_malformed_id_is_not_read() {
    let wire = msg::KitState {
        order_id: "7".into(),
        kit_index: 2,
        epoch: 3,
        cell: "b".into(),
        phase: msg::KitPhase::Blocked as i32,
        missing: [("sku_z".to_string(), 1), ("sku_a".to_string(), 2)].into(),
        ..Default::default()
    };
    assert_eq!(
        KitReport::read("a", &wire),
        Err(Unread::OtherCell {
            claimed: "b".into()
        })
    );
    let read = KitReport::read("b", &wire).unwrap();
    assert_eq!((read.kit, read.epoch), (kit(7, 2), 3));
    assert_eq!(
        read.phase,
        Reported::Blocked("not enough parts (missing sku_a x2, sku_z x1)".into())
    );
    let bad = msg::KitState {
        order_id: "seven".into(),
        ..wire.clone()
    };
    assert!(matches!(
        KitReport::read("b", &bad),
        Err(Unread::OrderId(_))
    ));
    let far = msg::KitState {
        epoch: u64::MAX,
        ..wire
    };
    assert!(matches!(KitReport::read("b", &far), Err(Unread::Epoch(_))));
}
