//! The material flow: a finished kit shipped, the cell restocked from a finite supply, the
//! stock counted, and the same over the `cells/<cell>/supply` queryable.

mod common;

use std::collections::BTreeMap;
use std::time::Duration;

use sim_cell::supply::UNLIMITED;
use sim_cell::{SimCell, SimConfig, TimeScale};
use wire::msg::{self, SupplyReply, SupplyRequest};

const PART_A: &str = "stock_keeping_unit_part_a";
const PART_B: &str = "stock_keeping_unit_part_b";

fn with_supply(supply: Option<BTreeMap<String, u32>>) -> SimCell {
    let config = SimConfig {
        time_scale: TimeScale::Instant,
        supply,
        ..SimConfig::default()
    };
    SimCell::load(&common::init1(), config).expect("Init1 loads")
}

#[test]
fn restocking_draws_from_the_supply_until_it_runs_out() {
    let unlimited = with_supply(None).stock();
    let in_cell = |sku: &str| unlimited.by_sku[sku] - UNLIMITED;
    let (a, b) = (in_cell(PART_A), in_cell(PART_B));
    assert!(a >= 2 && b >= 1, "Init1 has parts a and b: {unlimited:?}");

    // One restock's worth of part a, none of part b.
    let cell = with_supply(Some([(PART_A.to_string(), a)].into()));
    let start = cell.stock();
    assert_eq!(start.by_sku[PART_A], 2 * a);
    assert_eq!(start.by_sku[PART_B], b);

    let first = cell.ship_and_restock().expect("restock");
    assert_eq!(first.kits_shipped, 1);
    assert_eq!(first.by_sku[PART_A], a, "the supply refilled part a once");
    assert_eq!(
        first.by_sku.get(PART_B).copied().unwrap_or(0),
        0,
        "no part b left"
    );
    let names = |cell: &SimCell, sku: &str| {
        cell.snapshot()
            .objects
            .values()
            .filter(|o| o.sku.as_deref() == Some(sku))
            .count() as u32
    };
    assert_eq!(names(&cell, PART_A), a);
    assert_eq!(names(&cell, PART_B), 0);

    let second = cell.ship_and_restock().expect("restock");
    assert_eq!(second.by_sku[PART_A], 0, "the supply of part a is used up");
    assert_eq!(names(&cell, PART_A), 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_supply_queryable_ships_and_counts() {
    let cell = with_supply(None);
    let (a, endpoint) = test_peers::bus::listener().await;
    let b = test_peers::bus::connector(&endpoint).await;
    let keys = wire::FleetKeys::new("sim-supply-test").unwrap();
    let key = keys.cell_supply("cell-1").unwrap();
    let _served = sim_cell::net::supply::serve_supply(&a, &key, cell.clone())
        .await
        .unwrap();
    let ask = |ship: bool| {
        let (b, key) = (b.clone(), key.clone());
        async move {
            for _ in 0..200 {
                let request = SupplyRequest {
                    ship_finished_kit: ship,
                };
                let replies = b.get(&key).payload(msg::encode(&request)).await.unwrap();
                if let Ok(reply) = replies.recv_async().await {
                    let bytes = reply.result().unwrap().payload().to_bytes().into_owned();
                    return msg::decode::<SupplyReply>(&bytes).unwrap();
                }
                tokio::time::sleep(Duration::from_millis(25)).await;
            }
            panic!("the supply queryable never answered");
        }
    };
    let counted = ask(false).await;
    assert_eq!(counted.error, "");
    assert_eq!(counted.kits_shipped, 0);
    assert!(counted.stock[PART_A] > UNLIMITED);
    let shipped = ask(true).await;
    assert_eq!(shipped.kits_shipped, 1);
    assert_eq!(
        shipped.stock, counted.stock,
        "an unlimited supply restocks to the same count"
    );
}
