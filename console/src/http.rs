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
use axum::http::header;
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

/// One page for every path: the script reads the path and asks for its view.
async fn index() -> Html<&'static str> {
    Html(INDEX)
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
