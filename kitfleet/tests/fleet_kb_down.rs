//! kb-store killed under a working fleet of real processes: the cells pull each kit's plan
//! from kb-store while it is up, plan for themselves with their cached skills while it is
//! down, and pull from its plan library again once it is back on the same SQLite file.
//!
//! The orchestrator is the Zenoh router here, so that killing kb-store (a client) leaves the
//! rest of the fleet connected. Where each plan came from is read from the cells' own final
//! kit states (`KitState.plan_source` on `cells/<cell>/kits`).

mod common;

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{Fleet, Router, phase};
use wire::msg::{self, KitPhase, PlanSource};

/// Every kit state the cells put.
type Puts = Arc<Mutex<Vec<msg::KitState>>>;

/// The final (built) state of each kit as its cell put it, by (order, kit index).
fn finals(puts: &Puts) -> BTreeMap<(String, u32), msg::KitState> {
    puts.lock()
        .unwrap()
        .iter()
        .filter(|k| phase(k) == KitPhase::Built)
        .map(|k| ((k.order_id.clone(), k.kit_index), k.clone()))
        .collect()
}

/// Submit `count` kits and wait until `total` kits have ended, every one built and verified;
/// the plan sources of the kits of this batch (those not built before it).
async fn batch(fleet: &Fleet, puts: &Puts, count: u32, total: usize) -> Vec<PlanSource> {
    let before: Vec<(String, u32)> = finals(puts).into_keys().collect();
    fleet.submit_accepted(count).await;
    for k in fleet.all_ended(total, Duration::from_secs(240)).await {
        assert_eq!(phase(&k), KitPhase::Built, "{k:?}");
        assert!(k.verified, "{k:?}");
    }
    // The cells' own final puts can trail the orchestrator's view by a moment.
    fleet
        .wait_until(
            "the cells' final kit states",
            Duration::from_secs(30),
            async || (finals(puts).len() >= total).then_some(()),
        )
        .await;
    let batch: Vec<msg::KitState> = finals(puts)
        .into_iter()
        .filter(|(key, _)| !before.contains(key))
        .map(|(_, k)| k)
        .collect();
    for k in &batch {
        // A plan that fits the cell runs as planned, wherever it was made.
        assert_eq!(k.recoveries, 0, "{k:?}");
    }
    batch
        .iter()
        .map(|k| PlanSource::try_from(k.plan_source).unwrap_or(PlanSource::Unspecified))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cells_plan_for_themselves_while_kb_store_is_down_and_pull_again_once_it_is_back() {
    let mut fleet = Fleet::start_with(2, "100", Router::Orchestrator).await;
    let puts = fleet
        .collect::<msg::KitState>(fleet.keys.cells_kits())
        .await;

    fleet.wait_for_kb().await;
    let up = batch(&fleet, &puts, 2, 2).await;
    assert!(
        up.iter()
            .all(|s| matches!(s, PlanSource::KbPlanned | PlanSource::KbLibrary)),
        "with kb-store up every plan comes from it: {up:?}"
    );

    fleet.kill("kb");
    let down = batch(&fleet, &puts, 2, 4).await;
    assert_eq!(
        down,
        [PlanSource::Cell, PlanSource::Cell],
        "with kb-store down each cell plans for itself"
    );

    fleet.start_kb("kb-2");
    fleet.wait_for_kb().await;
    let back = batch(&fleet, &puts, 2, 6).await;
    assert_eq!(
        back,
        [PlanSource::KbLibrary, PlanSource::KbLibrary],
        "kb-store back on the same file answers from the plan library it kept"
    );
}
