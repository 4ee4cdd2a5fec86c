//! Size limits at the orchestrator's door: an order over the kit cap and an oversized
//! submission are refused at once with the limit in the reason, nothing is written to SQLite,
//! and the orchestrator still takes a normal order after.

mod fleet;

use fleet::*;
use orchestrator::service::MAX_ORDER_QUANTITY;
use orchestrator::store::Store;
use wire::msg;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_order_of_200000_kits_is_refused_and_nothing_is_written() {
    let fleet = Fleet::sqlite("limits-quantity").await;
    let orch = fleet.start(vec![a2b1c1()]).await;
    let _cell = fleet.cell("c1", &full_stock()).await;

    let why = within("the refusal", fleet.refused("kit_design_a2b1c1", 200_000)).await;
    assert!(why.contains("200000"), "{why}");
    assert!(why.contains(&MAX_ORDER_QUANTITY.to_string()), "{why}");

    // An OrderSubmit over its kind's limit is refused before it is decoded.
    let oversized = msg::OrderSubmit {
        order: Some(order("kit_design_a2b1c1", 1, msg::Priority::Normal)),
        submitter: "x".repeat(100_000),
        request_id: String::new(),
    };
    let got = within(
        "the oversized refusal",
        orchestrator::client::submit_message(&fleet.client, &fleet.keys, &oversized, ASK),
    )
    .await;
    match got {
        Err(orchestrator::client::ClientError::Refused { reason }) => {
            assert!(reason.contains("OrderSubmit"), "{reason}");
            assert!(reason.contains("65536"), "{reason}");
        }
        other => panic!("expected the oversized submit refused, got {other:?}"),
    }

    let written = Store::open(&fleet.url).await.unwrap();
    assert!(written.orders().await.unwrap().is_empty());
    assert!(written.kits().await.unwrap().is_empty());
    written.close().await;

    let id = within("a normal order", async {
        loop {
            match orchestrator::client::submit(
                &fleet.client,
                &fleet.keys,
                order("kit_design_a2b1c1", 2, msg::Priority::Normal),
                ASK,
            )
            .await
            {
                Ok(id) => break id,
                // Until c1's first status arrives no cell can build it.
                Err(_) => tokio::time::sleep(std::time::Duration::from_millis(100)).await,
            }
        }
    })
    .await;
    assert!(!id.is_empty());
    let written = Store::open(&fleet.url).await.unwrap();
    assert_eq!(written.orders().await.unwrap().len(), 1);
    assert_eq!(written.kits().await.unwrap().len(), 2);
    written.close().await;
    orch.stop().await;
}
