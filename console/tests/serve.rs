//! The I/O shell on a real Zenoh session and a real socket: what is put on the bus shows in
//! the JSON, the page and the event stream; a token that goes marks its cell lost.

use std::time::{Duration, Instant};

use kitfleet_console::Console;
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use wire::{FleetKeys, msg};

/// `GET path` on the console; the response's head and body as text. With `first_line_only`,
/// only up to the first SSE `data:` line (the stream never ends).
async fn get(url: &str, path: &str, first_line_only: bool) -> String {
    let addr = url.trim_start_matches("http://").trim_end_matches('/');
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let request = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
    stream.write_all(request.as_bytes()).await.unwrap();
    if !first_line_only {
        let mut text = String::new();
        stream.read_to_string(&mut text).await.unwrap();
        return text;
    }
    let mut lines = BufReader::new(stream).lines();
    let mut seen = String::new();
    while let Some(line) = lines.next_line().await.unwrap() {
        let data = line.starts_with("data:");
        seen.push_str(&line);
        seen.push('\n');
        if data {
            break;
        }
    }
    seen
}

/// Poll the fleet view until `done` holds on it.
async fn view_until(url: &str, what: &str, done: impl Fn(&str) -> bool) -> String {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let text = get(url, "/api/view?view=fleet", false).await;
        if done(&text) {
            return text;
        }
        assert!(Instant::now() < deadline, "{what}; last view:\n{text}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cell_put_on_the_bus_shows_and_turns_lost_when_its_token_goes() {
    // One isolated peer: its own puts and tokens reach its own subscribers.
    let session = zenoh::open(wire::config::loopback(None, &[]).unwrap())
        .await
        .unwrap();
    let keys = FleetKeys::new("console-serve").unwrap();
    let console = Console::start(&session, &keys, "127.0.0.1:0".parse().unwrap())
        .await
        .unwrap();
    let token = session
        .liveliness()
        .declare_token(keys.alive_cell("cell-1").unwrap())
        .await
        .unwrap();
    let status = msg::CellStatus {
        cell: "cell-1".into(),
        state: msg::CellState::Building as i32,
        kits_built: 7,
        ..Default::default()
    };
    session
        .put(keys.cell_status("cell-1").unwrap(), msg::encode(&status))
        .await
        .unwrap();
    let url = console.url.clone();
    view_until(&url, "cell-1 alive and building", |v| {
        v.contains("\"liveness\":\"alive\"") && v.contains("\"kits_built\":7")
    })
    .await;

    let page = get(&url, "/cell/cell-1", false).await;
    assert!(
        page.contains("<script id=\"first\" type=\"application/json\">"),
        "{page}"
    );
    assert!(
        page.contains("\"cell\":\"cell-1\""),
        "the cell's first snapshot inline"
    );
    let script = get(&url, "/assets/console.js", false).await;
    assert!(script.contains("text/javascript") && script.contains("EventSource"));
    let sse = get(&url, "/api/stream?view=fleet", true).await;
    assert!(sse.contains("text/event-stream"), "{sse}");
    assert!(sse.contains("data: {") && sse.contains("cell-1"), "{sse}");

    token.undeclare().await.unwrap();
    view_until(&url, "cell-1 lost", |v| v.contains("\"liveness\":\"lost\"")).await;
    console.stop().await;
    session.close().await.unwrap();
}
