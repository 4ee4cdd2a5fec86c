//! The I/O shell's output side: an axum router serving the embedded page, JSON snapshots of
//! each view (`/api/view`) and a Server-Sent Events stream of them (`/api/stream`).
//!
//! Throttle: the model bumps its tick at most every [`crate::FRAME`] (10 per second), and each
//! stream waits on a `watch` of that tick, which keeps only the latest value: however many
//! inputs arrive, a page gets at most one snapshot a frame, and a slow page skips frames
//! instead of queueing them.

use std::convert::Infallible;
use std::sync::Arc;

use axum::Router;
use axum::extract::{Query, State};
use axum::http::{Uri, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse};
use axum::routing::get;
use futures::Stream;

use crate::Shared;
use crate::snapshot::Ask;

const INDEX: &str = include_str!("../assets/index.html");
const SCRIPT: &str = include_str!("../assets/console.js");
const STYLE: &str = include_str!("../assets/console.css");

/// Every route of the console.
pub fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/cell/{cell}", get(index))
        .route("/orders", get(index))
        .route("/skills", get(index))
        .route("/events", get(index))
        .route("/assets/console.js", get(script))
        .route("/assets/console.css", get(style))
        .route("/api/view", get(view))
        .route("/api/stream", get(stream))
        .with_state(shared)
}

/// One page for every path, with its view's first snapshot inline: the page is drawn before
/// it has loaded (no empty frame, and a browser that takes the page at its load event sees
/// the data); the script then follows the stream.
async fn index(
    State(shared): State<Arc<Shared>>,
    uri: Uri,
    Query(mut ask): Query<Ask>,
) -> Html<String> {
    let path = uri.path();
    ask.view = match path {
        "/orders" => "orders",
        "/skills" => "skills",
        "/events" => "events",
        _ if path.starts_with("/cell/") => "cell",
        _ => "fleet",
    }
    .to_string();
    if let Some(cell) = path.strip_prefix("/cell/") {
        ask.cell = Some(percent_decoded(cell));
    }
    // `</` would end the script element early; JSON reads `<\/` as `</`.
    let first = shared.snapshot(&ask).to_string().replace("</", "<\\/");
    let inline = format!(r#"<script id="first" type="application/json">{first}</script>"#);
    Html(INDEX.replace("<!--FIRST-->", &inline))
}

/// A path segment with its `%XX` escapes decoded (cell names are plain key chunks, so this
/// only ever meets what a browser escaped).
fn percent_decoded(segment: &str) -> String {
    let bytes = segment.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

async fn script() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        SCRIPT,
    )
}

async fn style() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STYLE)
}

async fn view(State(shared): State<Arc<Shared>>, Query(ask): Query<Ask>) -> impl IntoResponse {
    (
        [(header::CACHE_CONTROL, "no-store")],
        axum::Json(shared.snapshot(&ask)),
    )
}

/// The view now, then again each frame in which anything changed.
async fn stream(
    State(shared): State<Arc<Shared>>,
    Query(ask): Query<Ask>,
) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    let ticks = shared.ticks.subscribe();
    let frames = futures::stream::unfold(
        (shared, ask, ticks, true),
        |(shared, ask, mut ticks, first)| async move {
            if !first {
                // The model is gone: the stream ends.
                ticks.changed().await.ok()?;
            }
            let data = shared.snapshot(&ask).to_string();
            Some((Ok(Event::default().data(data)), (shared, ask, ticks, false)))
        },
    );
    Sse::new(frames).keep_alive(KeepAlive::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_escaped_cell_name_is_decoded() {
        assert_eq!(percent_decoded("cell%2D1"), "cell-1");
        assert_eq!(percent_decoded("cell-1%"), "cell-1%");
    }
}
