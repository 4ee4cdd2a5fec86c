//! `kitfleet console`'s write controls on a secured fleet of real processes: as the default
//! monitor it has no form and refuses writes; as `operator/admin` a write without the page's
//! token is refused, one with it submits an order that then shows in the orders listing, and
//! a skill push comes back accepted, or rejected at `file:line:col`.

mod common;

use std::time::Duration;

use common::{DESIGN, Fleet};
use test_peers::http::request;

/// The value of JSON string field `field` in `text`.
fn field<'a>(text: &'a str, field: &str) -> Option<&'a str> {
    let at = text.find(&format!("\"{field}\":\""))? + field.len() + 4;
    text[at..].split('"').next()
}

const JSON: &str = "Content-Type: application/json";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_an_operator_s_console_writes_and_only_with_its_page_s_token() {
    let mut fleet = Fleet::start_secured(1, "100").await;
    fleet.wait_for_kb().await;
    let monitor = fleet.start_console("console-monitor", &[]).await;
    let operator = fleet
        .start_console("console-operator", &["--identity", "operator/admin"])
        .await;
    let order = format!(r#"{{"design":"{DESIGN}","quantity":1,"priority":"high"}}"#);

    // (a) The monitor's console: no form, writes refused.
    let (status, page) = request(&monitor, "GET", "/orders", &[], "").await;
    assert_eq!(status, 200, "{page}");
    assert!(
        !page.contains("<form"),
        "a monitor's page has a form:\n{page}"
    );
    let (status, text) = request(&monitor, "POST", "/api/orders", &[JSON], &order).await;
    assert_eq!(status, 403, "{text}");
    assert!(text.contains("read-only"), "{text}");

    // (c) The operator's console without the page's token: refused.
    let (_, page) = request(&operator, "GET", "/orders", &[], "").await;
    assert!(page.contains("id=\"order-form\""), "no order form:\n{page}");
    let token = page
        .split("data-token=\"")
        .nth(1)
        .and_then(|t| t.split('"').next())
        .expect("no token in the operator's page")
        .to_string();
    let (status, text) = request(&operator, "POST", "/api/orders", &[JSON], &order).await;
    assert_eq!(status, 403, "{text}");

    // (b) With it: an order id, and the order in the console's own listing.
    let with_token = format!("X-Kitfleet-Token: {token}");
    let id = fleet
        .wait_until(
            "the console's order to be accepted",
            Duration::from_secs(60),
            async || {
                let (status, text) = request(
                    &operator,
                    "POST",
                    "/api/orders",
                    &[JSON, &with_token],
                    &order,
                )
                .await;
                (status == 200).then(|| field(&text, "order_id").map(str::to_string))?
            },
        )
        .await;
    fleet
        .wait_until(
            "the order in the orders listing",
            Duration::from_secs(30),
            async || {
                let (_, text) = request(&operator, "GET", "/api/view?view=orders", &[], "").await;
                text.contains(&format!("\"order_id\":\"{id}\""))
                    .then_some(())
            },
        )
        .await;

    // A skill push: accepted with its version, then a broken one rejected at file:line:col.
    let xml =
        std::fs::read_to_string(ontology::skill::shipped_dir().join("extra/inspect-part.xml"))
            .unwrap();
    let push =
        |xml: &str| serde_json::json!({ "name": "inspect-part.xml", "xml": xml }).to_string();
    // About 1 run in 20 the first push on the console's fresh session comes back 502 ("no
    // reply from kb-store on .../kb/push") although kb-store's token is up: the same kind of
    // race as the one commit a79695a narrowed in `KbClient`, cause not yet found. The page
    // shows it and the operator pushes again, so the test does too, but only on a 502.
    let text = fleet
        .wait_until(
            "the console's skill push to be answered",
            Duration::from_secs(30),
            async || {
                let (status, text) = request(
                    &operator,
                    "POST",
                    "/api/skills",
                    &[JSON, &with_token],
                    &push(&xml),
                )
                .await;
                assert!(status == 200 || status == 502, "{text}");
                (status == 200).then_some(text)
            },
        )
        .await;
    assert!(text.contains(r#""name":"inspect-part""#), "{text}");
    let broken = xml.replace(
        "<Precondition predicate=\"part-is-inspected\">",
        "<Precondition predicate=\"part-is-frobbed\">",
    );
    let (status, text) = request(
        &operator,
        "POST",
        "/api/skills",
        &[JSON, &with_token],
        &push(&broken),
    )
    .await;
    assert_eq!(status, 422, "{text}");
    assert!(
        text.contains(r#""file":"inspect-part.xml""#) && text.contains("part-is-frobbed"),
        "{text}"
    );
}
