//! kitfleet's web console: a view of the fleet for line operators and cell engineers, fed
//! only by what the bus says (Zenoh subscriptions, queries and liveliness, as
//! `kitfleet watch`), read-only unless started with an operator's [`write::Writer`], served by axum as plain HTML and JavaScript embedded in the binary.
//!
//! A pure core ([`model::FleetView`]: inputs in, state; [`snapshot`]: state to JSON pages)
//! and a thin shell: [`feed`] merges the Zenoh sources into one bounded channel, one model
//! task folds it in and ticks at most once a [`FRAME`], and [`http`] serves pages, JSON and
//! Server-Sent Events. Nothing writes to the fleet but [`write::Writer`], and only when one
//! is given.

pub mod diff;
pub mod error;
pub mod feed;
pub mod http;
pub mod layout;
pub mod model;
pub mod snapshot;
pub mod write;

use std::net::SocketAddr;
use std::sync::{Arc, PoisonError, RwLock};
use std::time::Duration;

use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use wire::FleetKeys;

pub use error::ConsoleError;
use model::{FleetView, Input};

/// The shortest time between two snapshots a page is sent: 10 per second at most.
pub const FRAME: Duration = Duration::from_millis(100);
/// Inputs folded in under one write lock at most, so that pages are not starved.
const BATCH: usize = 512;
/// Frames between two ticks sent even when nothing changed, so that a page's clocks ("2 s
/// ago", lateness) move on a quiet fleet: once a second.
const HEARTBEAT_FRAMES: u32 = 10;

/// What the model task and the HTTP handlers share.
pub struct Shared {
    /// The state; written by the model task only.
    view: RwLock<FleetView>,
    /// Bumped at most once a [`FRAME`], when anything changed.
    ticks: watch::Sender<u64>,
    /// An operator's hands on the fleet; `None`: the console only reads.
    writer: Option<Arc<dyn write::Writer>>,
    /// This process's anti-forgery token: in every page of a writer's console, and required
    /// on every write.
    token: String,
}

impl Shared {
    /// The JSON of one view now.
    pub fn snapshot(&self, ask: &snapshot::Ask) -> serde_json::Value {
        let view = self.view.read().unwrap_or_else(PoisonError::into_inner);
        snapshot::view(&view, ask, now_ms())
    }
}

/// Unix milliseconds now.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_millis()).unwrap_or(i64::MAX))
}

/// A running console.
pub struct Console {
    /// Where it serves, e.g. `http://127.0.0.1:8080/`.
    pub url: String,
    /// Kept for as long as the console runs.
    _feed: feed::Feed,
    model: JoinHandle<()>,
    server: JoinHandle<Result<(), ConsoleError>>,
    stop: tokio::sync::oneshot::Sender<()>,
}

impl Console {
    /// Subscribe to fleet `keys` on `session` and serve on `addr` (port 0: any free port),
    /// read-only.
    pub async fn start(
        session: &zenoh::Session,
        keys: &FleetKeys,
        addr: SocketAddr,
    ) -> Result<Console, ConsoleError> {
        Console::start_with(session, keys, addr, None).await
    }

    /// As [`Console::start`]; with `writer`, the pages also submit orders and push skills
    /// through it.
    pub async fn start_with(
        session: &zenoh::Session,
        keys: &FleetKeys,
        addr: SocketAddr,
        writer: Option<Arc<dyn write::Writer>>,
    ) -> Result<Console, ConsoleError> {
        let token = write::new_token().map_err(ConsoleError::Token)?;
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|source| ConsoleError::Bind { addr, source })?;
        let bound = listener
            .local_addr()
            .map_err(|source| ConsoleError::Bind { addr, source })?;
        let (tx, rx) = mpsc::channel(feed::CHANNEL);
        let shared = Arc::new(Shared {
            view: RwLock::new(FleetView::new(keys.fleet())),
            ticks: watch::Sender::new(0),
            writer,
            token,
        });
        let feed = feed::start(session, keys, tx).await?;
        let model = tokio::spawn(fold(Arc::clone(&shared), rx));
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let app = http::router(shared);
        let server = tokio::spawn(async move {
            axum::serve(listener, app)
                .with_graceful_shutdown(async move {
                    let _ = stopped.await;
                })
                .await
                .map_err(ConsoleError::Serve)
        });
        Ok(Console {
            url: format!("http://{bound}/"),
            _feed: feed,
            model,
            server,
            stop,
        })
    }

    /// Stop serving and following the bus.
    pub async fn stop(self) {
        let _ = self.stop.send(());
        self.model.abort();
        match self.server.await {
            Ok(Err(e)) => tracing::warn!("{e}"),
            Err(e) if e.is_panic() => tracing::warn!("the console's server panicked"),
            _ => {}
        }
    }
}

/// The model task: fold inputs in batches, tick at most once a frame when anything changed.
async fn fold(shared: Arc<Shared>, mut rx: mpsc::Receiver<Input>) {
    let mut frame = tokio::time::interval(FRAME);
    frame.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut dirty = false;
    let mut quiet = 0;
    loop {
        tokio::select! {
            input = rx.recv() => {
                let Some(input) = input else { return };
                let now = now_ms();
                let mut view = shared.view.write().unwrap_or_else(PoisonError::into_inner);
                view.apply(input, now);
                for _ in 0..BATCH {
                    match rx.try_recv() {
                        Ok(more) => view.apply(more, now),
                        Err(_) => break,
                    }
                }
                dirty = true;
            }
            _ = frame.tick() => {
                quiet += 1;
                if dirty || quiet >= HEARTBEAT_FRAMES {
                    shared.ticks.send_modify(|t| *t += 1);
                    dirty = false;
                    quiet = 0;
                }
            }
        }
    }
}
