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

/// Each kit's final state as its cell put it, by (order, kit index).
type Finals = Arc<Mutex<BTreeMap<(String, u32), msg::KitState>>>;

/// Submit `count` kits and wait until `total` kits have ended, every one built and verified;
/// the plan sources of the kits of this batch (those not in `finals` before it).
async fn batch(fleet: &Fleet, finals: &Finals, count: u32, total: usize) -> Vec<PlanSource> {
    let before: Vec<(String, u32)> = finals.lock().unwrap().keys().cloned().collect();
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
            async || (finals.lock().unwrap().len() >= total).then_some(()),
        )
        .await;
    finals
        .lock()
        .unwrap()
        .iter()
        .filter(|(key, _)| !before.contains(key))
        .map(|(_, k)| PlanSource::try_from(k.plan_source).unwrap_or(PlanSource::Unspecified))
        .collect()
}

/// Wait until kb-store's liveliness token is on the fleet.
async fn kb_alive(fleet: &Fleet) {
    let alive = fleet.keys.alive_kb();
    fleet
        .wait_until("kb-store's token", Duration::from_secs(60), async || {
            let replies = fleet.session.liveliness().get(&alive).await.ok()?;
            replies.recv_async().await.ok().map(drop)
        })
        .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cells_plan_for_themselves_while_kb_store_is_down_and_pull_again_once_it_is_back() {
    let mut fleet = Fleet::start_with(2, "100", Router::Orchestrator).await;
    let finals: Finals = Arc::default();
    let sub = fleet
        .session
        .declare_subscriber(fleet.keys.cells_kits())
        .await
        .unwrap();
    let sink = Arc::clone(&finals);
    let _collect = tokio::spawn(async move {
        while let Ok(s) = sub.recv_async().await {
            if let Ok(k) = msg::decode::<msg::KitState>(&s.payload().to_bytes())
                && phase(&k) == KitPhase::Built
            {
                sink.lock()
                    .unwrap()
                    .insert((k.order_id.clone(), k.kit_index), k);
            }
        }
    });

    kb_alive(&fleet).await;
    let up = batch(&fleet, &finals, 2, 2).await;
    assert!(
        up.iter()
            .all(|s| matches!(s, PlanSource::KbPlanned | PlanSource::KbLibrary)),
        "with kb-store up every plan comes from it: {up:?}"
    );

    fleet.kill("kb");
    let down = batch(&fleet, &finals, 2, 4).await;
    assert_eq!(
        down,
        [PlanSource::Cell, PlanSource::Cell],
        "with kb-store down each cell plans for itself"
    );

    fleet.start_kb("kb-2");
    kb_alive(&fleet).await;
    let back = batch(&fleet, &finals, 2, 6).await;
    assert_eq!(
        back,
        [PlanSource::KbLibrary, PlanSource::KbLibrary],
        "kb-store back on the same file answers from the plan library it kept"
    );
}
