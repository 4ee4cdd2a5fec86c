//! The I/O shell's output side: an axum router serving the embedded page, JSON snapshots of
//! each view (`/api/view`) and a Server-Sent Events stream of them (`/api/stream`).
//!
//! Throttle: the model bumps its tick at most every [`crate::FRAME`] (10 per second), and each
//! stream waits on a `watch` of that tick, which keeps only the latest value: however many
//! inputs arrive, a page gets at most one snapshot a frame, and a slow page skips frames
//! instead of queueing them.
//!
//! Writes (`POST /api/orders`, `POST /api/skills`) exist only with an operator's
//! [`crate::write::Writer`]; each must carry the page's token in `X-Kitfleet-Token` and be
//! `application/json`, so that another site's page can neither forge one (it cannot read the
//! token) nor send one without a CORS preflight, which this server never grants.

use std::convert::Infallible;
use std::sync::Arc;

use axum::Router;
use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, Query, State};
use axum::http::{HeaderMap, StatusCode, Uri, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use futures::Stream;
use serde::de::DeserializeOwned;
use serde_json::json;

use crate::Shared;
use crate::snapshot::Ask;
use crate::write::{OrderForm, Pushed, SkillForm, WriteError, Writer, same_token};

const INDEX: &str = include_str!("../assets/index.html");
const SCRIPT: &str = include_str!("../assets/console.js");
const STYLE: &str = include_str!("../assets/console.css");
const WRITE: &str = include_str!("../assets/write.html");

/// The largest write body: a skill document is a few kB; this leaves room for a big one while
/// bounding what a client can make the console buffer.
pub const BODY_LIMIT: usize = 4 * 1024 * 1024;
/// The header a write carries the page's token in.
pub const TOKEN_HEADER: &str = "x-kitfleet-token";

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
        .route("/api/orders", post(submit_order))
        .route("/api/skills", post(push_skill))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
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
    let write = match &shared.writer {
        Some(writer) => write_controls(&ask.view, &writer.operator(), &shared.token),
        None => String::new(),
    };
    Html(
        INDEX
            .replace("<!--FIRST-->", &inline)
            .replace("<!--WRITE-->", &write),
    )
}

/// The operator's forms with the page's token; each form is shown on its own view only (the
/// script toggles them when the page moves to another view).
fn write_controls(view: &str, operator: &str, token: &str) -> String {
    let hidden = |on: &str| if view == on { "" } else { " hidden" };
    WRITE
        .replace("{{TOKEN}}", token)
        .replace("{{OPERATOR}}", &escaped(operator))
        .replace("{{ORDERS_HIDDEN}}", hidden("orders"))
        .replace("{{SKILLS_HIDDEN}}", hidden("skills"))
}

/// `text` safe inside HTML text and attribute values.
fn escaped(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// A JSON answer `{ok: false, error}` with `status`.
fn refusal(status: StatusCode, error: impl Into<String>) -> Response {
    let error: String = error.into();
    (status, axum::Json(json!({ "ok": false, "error": error }))).into_response()
}

/// The writer and the parsed body of a write, or the refusal: read-only console or wrong
/// token (403), not JSON (415), a body that does not parse (400).
fn guarded<T: DeserializeOwned>(
    shared: &Shared,
    headers: &HeaderMap,
    body: &[u8],
) -> Result<(std::sync::Arc<dyn Writer>, T), Response> {
    let Some(writer) = shared.writer.clone() else {
        return Err(refusal(
            StatusCode::FORBIDDEN,
            "this console is read-only: start it with an operator's identity \
             (--keys DIR --identity operator/NAME) to submit orders and push skills",
        ));
    };
    let token = headers
        .get(TOKEN_HEADER)
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default();
    if !same_token(token, &shared.token) {
        return Err(refusal(
            StatusCode::FORBIDDEN,
            format!("missing or wrong {TOKEN_HEADER}: reload the console's page and try again"),
        ));
    }
    let json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|v| v.trim().eq_ignore_ascii_case("application/json"));
    if !json {
        return Err(refusal(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "a write must be Content-Type: application/json",
        ));
    }
    let parsed = serde_json::from_slice(body)
        .map_err(|e| refusal(StatusCode::BAD_REQUEST, format!("the request's JSON: {e}")))?;
    Ok((writer, parsed))
}

/// A write the fleet did not take: a refusal is the fleet's answer (422), anything else
/// means it could not be asked (502).
fn write_failed(e: &WriteError) -> Response {
    let status = match e {
        WriteError::Refused(_) => StatusCode::UNPROCESSABLE_ENTITY,
        WriteError::Failed(_) => StatusCode::BAD_GATEWAY,
    };
    refusal(status, e.to_string())
}

/// `POST /api/orders`: submit an order as the console's operator; its id.
async fn submit_order(
    State(shared): State<Arc<Shared>>,
    headers: HeaderMap,
    body: Bytes,
) -> Response {
    let (writer, order) = match guarded::<OrderForm>(&shared, &headers, &body) {
        Ok(ok) => ok,
        Err(refused) => return refused,
    };
    if order.design.trim().is_empty() {
        return refusal(StatusCode::BAD_REQUEST, "name a kit design");
    }
    if order.quantity == 0 {
        return refusal(StatusCode::BAD_REQUEST, "an order is for one kit or more");
    }
    match writer.submit_order(order).await {
        Ok(id) => axum::Json(json!({ "ok": true, "order_id": id })).into_response(),
        Err(e) => write_failed(&e),
    }
}

/// `POST /api/skills`: push one skill document signed by the console's operator; the
/// accepted versions, or kb-store's validation errors at `file:line:column`.
async fn push_skill(
    State(shared): State<Arc<Shared>>,
    headers: HeaderMap,
    body: Bytes,
) -> Response {
    let (writer, skill) = match guarded::<SkillForm>(&shared, &headers, &body) {
        Ok(ok) => ok,
        Err(refused) => return refused,
    };
    if skill.name.trim().is_empty() || skill.xml.trim().is_empty() {
        return refusal(StatusCode::BAD_REQUEST, "give the skill's name and its XML");
    }
    match writer.push_skill(skill).await {
        Ok(Pushed::Accepted(accepted)) => {
            axum::Json(json!({ "ok": true, "accepted": accepted })).into_response()
        }
        Ok(Pushed::Rejected(errors)) => (
            StatusCode::UNPROCESSABLE_ENTITY,
            axum::Json(json!({
                "ok": false,
                "error": "rejected: nothing changed, the previous versions stay live",
                "rejected": errors,
            })),
        )
            .into_response(),
        Err(e) => write_failed(&e),
    }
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
