//! The write side's HTTP guard with a stand-in writer: no writer, no form and 403; with one,
//! a write needs the page's token and JSON, and the writer's answer comes back as JSON.

use std::sync::{Arc, Mutex};

use kitfleet_console::Console;
use kitfleet_console::write::{
    Accepted, BoxFuture, Invalid, OrderForm, Pushed, SkillForm, WriteError, Writer,
};
use test_peers::http::request;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use wire::FleetKeys;

/// Takes every order (id `o-N`); accepts a skill unless its XML says `bad`.
#[derive(Default)]
struct Fake {
    orders: Mutex<Vec<OrderForm>>,
}

impl Writer for Fake {
    fn operator(&self) -> String {
        "operator/test".into()
    }

    fn submit_order(&self, order: OrderForm) -> BoxFuture<'_, Result<String, WriteError>> {
        Box::pin(async move {
            let mut orders = self.orders.lock().unwrap();
            orders.push(order);
            Ok(format!("o-{}", orders.len()))
        })
    }

    fn push_skill(&self, skill: SkillForm) -> BoxFuture<'_, Result<Pushed, WriteError>> {
        Box::pin(async move {
            Ok(if skill.xml.contains("bad") {
                Pushed::Rejected(vec![Invalid {
                    file: skill.name,
                    line: 3,
                    column: 7,
                    message: "bad".into(),
                }])
            } else {
                Pushed::Accepted(vec![Accepted {
                    name: skill.name,
                    version: 1,
                    content_hash: "abc".into(),
                }])
            })
        })
    }
}

fn token_of(page: &str) -> String {
    let at = page.find("data-token=\"").expect("no token in the page") + 12;
    page[at..].split('"').next().unwrap().to_string()
}

async fn console(writer: Option<Arc<dyn Writer>>) -> (zenoh::Session, Console) {
    let session = zenoh::open(wire::config::loopback(None, &[]).unwrap())
        .await
        .unwrap();
    let keys = FleetKeys::new("console-writes").unwrap();
    let console = Console::start_with(&session, &keys, "127.0.0.1:0".parse().unwrap(), writer)
        .await
        .unwrap();
    (session, console)
}

const JSON: &str = "Content-Type: application/json";
const ORDER: &str = r#"{"design":"kit_design_a2b1c1","quantity":2,"priority":"high"}"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_console_without_a_writer_has_no_form_and_refuses_writes() {
    let (_session, console) = console(None).await;
    let (status, page) = request(&console.url, "GET", "/orders", &[], "").await;
    assert_eq!(status, 200);
    assert!(
        !page.contains("<form") && !page.contains("data-token"),
        "{page}"
    );
    let (status, text) = request(&console.url, "POST", "/api/orders", &[JSON], ORDER).await;
    assert_eq!(status, 403, "{text}");
    assert!(text.contains("read-only"), "{text}");
    let skill = r#"{"name":"a.xml","xml":"<x/>"}"#;
    let (status, _) = request(&console.url, "POST", "/api/skills", &[JSON], skill).await;
    assert_eq!(status, 403);
    console.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_writer_s_console_writes_only_with_the_page_s_token_and_json() {
    let fake = Arc::new(Fake::default());
    let (_session, console) = console(Some(fake.clone())).await;
    let (_, orders) = request(&console.url, "GET", "/orders", &[], "").await;
    assert!(orders.contains("id=\"order-form\""), "{orders}");
    let (_, skills) = request(&console.url, "GET", "/skills", &[], "").await;
    assert!(skills.contains("id=\"skill-form\""), "{skills}");
    let token = token_of(&orders);
    assert_eq!(token, token_of(&skills), "one token per process");
    let with_token = format!("X-Kitfleet-Token: {token}");

    let (status, text) = request(&console.url, "POST", "/api/orders", &[JSON], ORDER).await;
    assert_eq!(status, 403, "no token: {text}");
    let wrong = "X-Kitfleet-Token: 00000000000000000000000000000000";
    let (status, _) = request(&console.url, "POST", "/api/orders", &[JSON, wrong], ORDER).await;
    assert_eq!(status, 403, "a wrong token");
    let form = "Content-Type: application/x-www-form-urlencoded";
    let (status, _) = request(
        &console.url,
        "POST",
        "/api/orders",
        &[form, &with_token],
        ORDER,
    )
    .await;
    assert_eq!(status, 415, "not JSON");
    assert!(fake.orders.lock().unwrap().is_empty());

    let (status, text) = request(
        &console.url,
        "POST",
        "/api/orders",
        &[JSON, &with_token],
        ORDER,
    )
    .await;
    assert_eq!(status, 200, "{text}");
    assert!(text.contains(r#""order_id":"o-1""#), "{text}");
    let zero = r#"{"design":"d","quantity":0}"#;
    let (status, _) = request(
        &console.url,
        "POST",
        "/api/orders",
        &[JSON, &with_token],
        zero,
    )
    .await;
    assert_eq!(status, 400, "no kit");
    assert_eq!(fake.orders.lock().unwrap().len(), 1);

    let good = r#"{"name":"pick.xml","xml":"<skill/>"}"#;
    let (status, text) = request(
        &console.url,
        "POST",
        "/api/skills",
        &[JSON, &with_token],
        good,
    )
    .await;
    assert_eq!(status, 200, "{text}");
    assert!(text.contains(r#""version":1"#), "{text}");
    let bad = r#"{"name":"pick.xml","xml":"<bad/>"}"#;
    let (status, text) = request(
        &console.url,
        "POST",
        "/api/skills",
        &[JSON, &with_token],
        bad,
    )
    .await;
    assert_eq!(status, 422, "{text}");
    assert!(
        text.contains(r#""line":3"#) && text.contains("pick.xml"),
        "{text}"
    );

    // Over the body limit: 413. The server answers once it has read up to the limit and then
    // drops the connection, so the answer is read while the rest is still being written.
    let huge = format!(
        r#"{{"name":"big.xml","xml":"{}"}}"#,
        "x".repeat(5 * 1024 * 1024)
    );
    let addr = console
        .url
        .trim_start_matches("http://")
        .trim_end_matches('/');
    let stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let (mut rx, mut tx) = tokio::io::split(stream);
    let request = format!(
        "POST /api/skills HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{JSON}\r\n\
         {with_token}\r\nContent-Length: {}\r\n\r\n{huge}",
        huge.len()
    );
    let writer = tokio::spawn(async move {
        // Cut off once the server has answered: expected.
        let _ = tx.write_all(request.as_bytes()).await;
    });
    let mut text = Vec::new();
    let _ = rx.read_to_end(&mut text).await;
    writer.abort();
    let text = String::from_utf8_lossy(&text);
    let status: u16 = text
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    assert_eq!(status, 413);
    console.stop().await;
}
