//! The I/O shell's input side: Zenoh subscriptions, liveliness and periodic queries, merged
//! into one bounded channel of [`Input`]s. The same sources as `kitfleet watch`, nothing else.
//!
//! Queue policy: the channel holds [`CHANNEL`] inputs. BuildKitEvents are the only flood
//! (one per phase of every action of every cell): when the channel is full an event is
//! dropped and counted (the count reaches the model as [`Input::Dropped`] and the events page
//! shows it). Everything else (status, kits, acks, liveliness, documents, listings) waits for
//! room, which holds back that subscriber's own bounded Zenoh FIFO: those carry state the
//! pages must not miss, a lost token above all.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{Notify, mpsc};
use tokio::task::JoinHandle;
use wire::{FleetKey, FleetKeys, msg};
use zenoh::Session;
use zenoh::query::ConsolidationMode;
use zenoh::sample::{Sample, SampleKind};

use crate::error::ConsoleError;
use crate::model::Input;

/// Inputs waiting for the model at most.
pub const CHANNEL: usize = 4_096;
/// How often the orchestrator's kits and cells are asked for.
const ORCHESTRATOR_EVERY: Duration = Duration::from_secs(1);
/// How often kb-store's skills and workstations are asked for (also whenever kb-store's
/// token appears); live puts arrive in between.
const KB_EVERY: Duration = Duration::from_secs(10);
/// How long one query waits for its replies.
const QUERY_WAIT: Duration = Duration::from_secs(3);

/// The running feed's tasks; dropping it stops them.
pub struct Feed {
    tasks: Vec<JoinHandle<()>>,
}

impl Drop for Feed {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

fn zerr(what: String) -> impl FnOnce(zenoh::Error) -> ConsoleError {
    move |e| ConsoleError::Zenoh(format!("{what}: {e}"))
}

/// Declare every subscription and start every poll, each sending into `tx`.
pub async fn start(
    session: &Session,
    keys: &FleetKeys,
    tx: mpsc::Sender<Input>,
) -> Result<Feed, ConsoleError> {
    let mut tasks = Vec::new();
    for key in [
        keys.cells_status(),
        keys.cells_events(),
        keys.cells_kits(),
        keys.cells_acks(),
        keys.skills_all(),
        keys.ontology_workstations(),
    ] {
        let sub = session
            .declare_subscriber(key.clone())
            .await
            .map_err(zerr(key.clone()))?;
        let (keys, tx) = (keys.clone(), tx.clone());
        tasks.push(tokio::spawn(async move {
            let mut dropped = 0;
            while let Ok(sample) = sub.recv_async().await {
                let Some(input) = decode(&keys, &sample) else {
                    continue;
                };
                if !forward(&tx, input, &mut dropped).await {
                    return;
                }
            }
        }));
    }
    let alive = session
        .liveliness()
        .declare_subscriber(keys.alive_cells())
        .history(true)
        .await
        .map_err(zerr(keys.alive_cells()))?;
    let (k, t) = (keys.clone(), tx.clone());
    tasks.push(tokio::spawn(async move {
        while let Ok(sample) = alive.recv_async().await {
            if let Ok(FleetKey::AliveCell(cell)) = k.parse(sample.key_expr().as_str()) {
                let alive = sample.kind() == SampleKind::Put;
                if t.send(Input::Alive { cell, alive }).await.is_err() {
                    return;
                }
            }
        }
    }));
    let kb_up = Arc::new(Notify::new());
    let kb_token = session
        .liveliness()
        .declare_subscriber(keys.alive_kb())
        .history(true)
        .await
        .map_err(zerr(keys.alive_kb()))?;
    let notify = Arc::clone(&kb_up);
    tasks.push(tokio::spawn(async move {
        while let Ok(sample) = kb_token.recv_async().await {
            if sample.kind() == SampleKind::Put {
                notify.notify_one();
            }
        }
    }));
    tasks.push(tokio::spawn(poll_orchestrator(
        session.clone(),
        keys.clone(),
        tx.clone(),
    )));
    tasks.push(tokio::spawn(poll_kb(
        session.clone(),
        keys.clone(),
        tx,
        kb_up,
    )));
    Ok(Feed { tasks })
}

/// Send one input under the queue policy above; false once the model is gone.
async fn forward(tx: &mpsc::Sender<Input>, input: Input, dropped: &mut u64) -> bool {
    if !matches!(input, Input::Event(_)) {
        return tx.send(input).await.is_ok();
    }
    match tx.try_send(input) {
        Ok(()) => {
            if *dropped > 0 && tx.try_send(Input::Dropped(*dropped)).is_ok() {
                *dropped = 0;
            }
            true
        }
        Err(mpsc::error::TrySendError::Full(_)) => {
            *dropped += 1;
            true
        }
        Err(mpsc::error::TrySendError::Closed(_)) => false,
    }
}

/// A sample of a subscribed key as an input; `None` (logged) when it does not decode.
fn decode(keys: &FleetKeys, sample: &Sample) -> Option<Input> {
    let key = keys.parse(sample.key_expr().as_str()).ok()?;
    if sample.kind() != SampleKind::Put {
        return None;
    }
    let payload = sample.payload();
    let decoded = match key {
        FleetKey::CellStatus(_) => msg::decode_payload(payload).map(Input::Status),
        FleetKey::CellEvents(_) => msg::decode_payload(payload).map(Input::Event),
        FleetKey::CellKits(_) => msg::decode_payload(payload).map(Input::Kit),
        FleetKey::CellAcks(_) => msg::decode_payload(payload).map(Input::Ack),
        FleetKey::Skill(_) => msg::decode_payload(payload).map(Input::Skill),
        FleetKey::OntologyWorkstation(_) => msg::decode_payload(payload).map(Input::Workstation),
        _ => return None,
    };
    decoded
        .inspect_err(|e| tracing::warn!("{}: {e}", sample.key_expr()))
        .ok()
}

/// Every reply of a query, decoded (undecodable and error replies logged and skipped).
async fn ask<M>(session: &Session, selector: &str, payload: Option<Vec<u8>>) -> Vec<M>
where
    M: prost::Message + prost::Name + Default,
{
    let mut get = session
        .get(wire::admission::ask_as(selector, session))
        .consolidation(ConsolidationMode::None)
        .timeout(QUERY_WAIT);
    if let Some(p) = payload {
        get = get.payload(p);
    }
    let replies = match get.await {
        Ok(r) => r,
        Err(e) => {
            tracing::debug!("get {selector}: {e}");
            return Vec::new();
        }
    };
    let mut out = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        match reply.result() {
            Ok(sample) => match msg::decode_payload(sample.payload()) {
                Ok(m) => out.push(m),
                Err(e) => tracing::warn!("{selector}: {e}"),
            },
            Err(e) => tracing::debug!("{selector}: error reply {:?}", e.payload().try_to_string()),
        }
    }
    out
}

/// `orchestrator/kits` and `orchestrator/cells`, every [`ORCHESTRATOR_EVERY`].
async fn poll_orchestrator(session: Session, keys: FleetKeys, tx: mpsc::Sender<Input>) {
    let mut tick = tokio::time::interval(ORCHESTRATOR_EVERY);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let every = msg::encode(&msg::OrderQuery::default());
    loop {
        tick.tick().await;
        let listing = ask(&session, &keys.orchestrator_kits(), Some(every.clone())).await;
        let health = ask(&session, &keys.orchestrator_cells(), None).await;
        let inputs = listing
            .into_iter()
            .take(1)
            .map(Input::Orders)
            .chain(health.into_iter().take(1).map(Input::Health));
        for input in inputs {
            if tx.send(input).await.is_err() {
                return;
            }
        }
    }
}

/// kb-store's current skills (every version of a skill the console has not all of) and
/// workstation documents, every [`KB_EVERY`] and whenever kb-store's token appears.
async fn poll_kb(session: Session, keys: FleetKeys, tx: mpsc::Sender<Input>, kb_up: Arc<Notify>) {
    let mut known: std::collections::BTreeMap<String, u64> = Default::default();
    loop {
        let current: Vec<msg::SkillDocument> = ask(&session, &keys.skills_all(), None).await;
        let mut docs = Vec::new();
        for doc in current {
            let had = known.get(&doc.name).copied().unwrap_or(0);
            if doc.version > had {
                if let Ok(key) = keys.skill(&doc.name) {
                    let all = ask(&session, &format!("{key}?version=all"), None).await;
                    docs.extend(all);
                }
                known.insert(doc.name.clone(), doc.version);
            }
            docs.push(doc);
        }
        let workstations: Vec<msg::OntologyDocument> =
            ask(&session, &keys.ontology_workstations(), None).await;
        let inputs = docs
            .into_iter()
            .map(Input::Skill)
            .chain(workstations.into_iter().map(Input::Workstation));
        for input in inputs {
            if tx.send(input).await.is_err() {
                return;
            }
        }
        tokio::select! {
            () = tokio::time::sleep(KB_EVERY) => {}
            () = kb_up.notified() => {}
        }
    }
}
