//! `kitfleet bench rollout`: skill push to every cell applied, against a raw Zenoh fan-out.
//!
//! For each cell count N, in one process: a kb-store on a SQLite file serves on a listening
//! Zenoh peer session; N cells, each a `FleetLink` with its own `SkillHandle` on its own peer
//! session connected over loopback TCP to kb-store's (as N cell processes would be), join the
//! fleet. The rollout figure is, per cell, the time from sending a push to kb-store's push
//! queryable (with `KbClient`, as `kitfleet skill push` does) to that cell's `SkillApplied`
//! ack arriving back at kb-store's session. The floor, on the same N sessions: one raw put of
//! a payload the size of the pushed document from kb-store's session to a plain subscriber on
//! each, one way, and the same with each subscriber putting a small echo back (the shape of
//! push-then-ack without kb-store or cells in the path). The raw rounds are interleaved with
//! the pushes, so both are measured through the same moments of a shared machine.
//!
//! Everything runs on this machine's cores at once, so the N cells' work on each push (each
//! parses the pushed document and merges the set before it swaps) is serialised here, where
//! a real fleet does it on N machines; the bench prints that per-cell cost so the figures can
//! be read with it.
//!
//! The memory of one agent is measured on real child processes: a `kitfleet cell run --kit`
//! that builds a kit on the bench's fleet (its peak, see [`cell_run`]), and the fleet link
//! alone (`--agent-child`, see [`child`]) after it has applied the set and one push.

mod cell_run;
mod child;
mod secured;

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::process::{ExitCode, Stdio};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

use anyhow::Context;
use cell_agent::buildkit::SkillHandle;
use cell_agent::fleet::FleetLink;
use clap::Args;
use kb_client::{KbClient, VersionedSet};
use kb_store::{KbServer, ServeOptions, Store};
use ontology::skill::SkillSet;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::sync::mpsc;
use wire::{FleetKeys, msg};
use zenoh::{Session, Wait};

use crate::measure::{Series, load_average, median, proc_status_kib};

/// p99 wanted for 100 cells, in milliseconds.
const TARGET_P99_MS: f64 = 50.0;
/// p99 wanted for 1,000 cells, in milliseconds.
const TARGET_P99_1000_MS: f64 = 100.0;
/// Rollout p99 wanted within this factor of the raw fan-out's p99.
const TARGET_RATIO: f64 = 3.0;
/// Resident memory of one agent wanted below this, in MiB.
const TARGET_RSS_MIB: f64 = 30.0;
/// Only a hang fails on it: a rollout or fan-out round that takes longer is an error.
const ROUND_TIMEOUT: Duration = Duration::from_secs(60);
/// Pause between rounds so that each starts from a quiet fleet: longer than a cell waits after
/// its acks to free the set it replaced and refresh its status.
const SETTLE: Duration = Duration::from_millis(100);
/// Pause after a raw round: it leaves no work behind, only its own callbacks to finish.
const RAW_SETTLE: Duration = Duration::from_millis(20);

/// `kitfleet bench rollout`.
#[derive(Args)]
pub struct RolloutBenchArgs {
    /// Cell counts to measure, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [10, 100])]
    cells: Vec<usize>,
    /// Measured pushes per cell count, each a new version (a push that the machine stalls
    /// delays every cell at once, so fewer than 100 leave the p99 to one stall).
    #[arg(long, default_value_t = 100)]
    pushes: usize,
    /// Measured raw puts per cell count and mode (cheap, so more than pushes: a steadier p99).
    #[arg(long, default_value_t = 100)]
    raw_puts: usize,
    /// kb-store's database; default: a scratch SQLite file in the temp dir (on disk, so every
    /// push waits for a durable commit as in production).
    #[arg(long, value_name = "URL")]
    db: Option<String>,
    /// Skip the one-agent resident memory measurement.
    #[arg(long)]
    no_memory: bool,
    /// Run it as a secured fleet does: mutual TLS, each cell with its own certificate, the
    /// operator's pushes and kb-store's documents signed and checked (no memory figure).
    #[arg(long)]
    secured: bool,
    /// NIST's el-robotics-core folder, for the workstations of the measured `cell run`.
    #[arg(long, default_value = "data/nist/el-robotics-core")]
    nist_dir: PathBuf,
    /// Internal: run as the one-agent child, joined through this endpoint.
    #[arg(long, hide = true, value_name = "ENDPOINT")]
    agent_child: Option<String>,
    /// Internal: the fleet the child joins.
    #[arg(long, hide = true, default_value = "bench-rollout")]
    fleet: String,
}

/// Run the benchmark (or, with `--agent-child`, be the measured agent process).
pub fn run(args: RolloutBenchArgs) -> anyhow::Result<ExitCode> {
    if let Some(endpoint) = &args.agent_child {
        return child::run(endpoint, &args.fleet);
    }
    if args.pushes == 0 || args.raw_puts == 0 || args.cells.is_empty() || args.cells.contains(&0) {
        anyhow::bail!("--pushes, --raw-puts and every --cells count must be at least 1");
    }
    if cfg!(debug_assertions) {
        eprintln!("note: a debug build; run `cargo run --release` for figures worth quoting");
    }
    crate::measure::runtime()?.block_on(bench(args))
}

/// Everything measured at one cell count.
#[derive(Default)]
struct Row {
    cells: usize,
    rollout: Series,
    rollout_last: Series,
    push_reply: Series,
    published: Series,
    applied_after_publish: Series,
    raw: Series,
    raw_last: Series,
    echo: Series,
    echo_last: Series,
}

/// The pushed document: inspect-part with a comment naming the push, so each is new.
fn inspect_part(base: &str, tag: &str) -> String {
    base.replacen(
        "<SkillDocument",
        &format!("<!-- bench rollout push {tag} -->\n<SkillDocument"),
        1,
    )
}

fn push_of(xml: String) -> msg::SkillPush {
    msg::SkillPush {
        sources: vec![msg::SkillSource {
            file: "inspect-part.xml".into(),
            xml,
        }],
        origin: "bench-rollout".into(),
        ..Default::default()
    }
}

/// Push (sealed by `seal` when given) and return the new inspect-part version.
async fn push(client: &KbClient, seal: Option<&trust::Seal>, xml: String) -> anyhow::Result<u64> {
    let mut request = push_of(xml);
    if let Some(seal) = seal {
        seal.skill_push(&mut request);
    }
    let reply = client.push(&request).await?;
    match reply.outcome {
        Some(msg::skill_push_reply::Outcome::Accepted(a)) => a
            .skills
            .iter()
            .find(|d| d.name == "inspect-part")
            .map(|d| d.version)
            .context("the push reply does not name inspect-part"),
        Some(msg::skill_push_reply::Outcome::Rejected(r)) => {
            anyhow::bail!("kb-store rejected the bench's push: {:?}", r.errors)
        }
        None => anyhow::bail!("kb-store sent an empty push reply"),
    }
}

/// The bench's pushes, each a new version of inspect-part: a comment names the push.
struct Pusher<'a> {
    client: &'a KbClient,
    /// The operator's seal, on a secured run.
    seal: Option<&'a trust::Seal>,
    base: &'a str,
    count: usize,
}

impl Pusher<'_> {
    /// The next pushed document, labelled `what` and the push's number.
    fn next_xml(&mut self, what: &str) -> String {
        self.count += 1;
        inspect_part(self.base, &format!("{what} {}", self.count))
    }

    /// Push the next document, labelled `what`; its version.
    async fn push_next(&mut self, what: &str) -> anyhow::Result<u64> {
        let xml = self.next_xml(what);
        push(self.client, self.seal, xml).await
    }
}

/// kb-store's side of the bench: its session (where the acks are seen), the endpoint cells
/// connect to, the fleet's keys and the server.
struct Hub<'a> {
    session: &'a Session,
    endpoint: &'a str,
    keys: &'a FleetKeys,
    kb: &'a KbServer,
    /// The fleet's keys, on a secured run.
    secured: Option<&'a secured::Secured>,
}

/// One ack as seen on kb-store's session, with when it arrived.
struct SeenAck {
    at: Instant,
    ack: msg::SkillApplied,
}

/// Wait until every cell in `cells` has acked inspect-part at `version`; each cell's arrival.
async fn acks_of(
    acks: &mut mpsc::UnboundedReceiver<SeenAck>,
    cells: &BTreeSet<String>,
    version: u64,
) -> anyhow::Result<BTreeMap<String, Instant>> {
    let mut seen = BTreeMap::new();
    let wait = async {
        while seen.len() < cells.len() {
            let Some(a) = acks.recv().await else {
                anyhow::bail!("the ack subscriber stopped");
            };
            if a.ack.skill == "inspect-part"
                && a.ack.version == version
                && cells.contains(&a.ack.cell)
            {
                seen.entry(a.ack.cell).or_insert(a.at);
            }
        }
        Ok(())
    };
    tokio::time::timeout(ROUND_TIMEOUT, wait)
        .await
        .with_context(|| format!("waiting for {} acks of version {version}", cells.len()))??;
    Ok(seen)
}

/// Open `n` cell sessions connected to `endpoint`, concurrently (each open waits on scouting).
async fn open_cells(
    n: usize,
    endpoint: &str,
    secured: Option<&secured::Secured>,
) -> anyhow::Result<Vec<Session>> {
    let mut set = tokio::task::JoinSet::new();
    for i in 0..n {
        let config = match secured {
            Some(s) => s.cell_config(i, endpoint)?,
            None => wire::config::loopback(None, &[endpoint.to_string()])?,
        };
        set.spawn(async move { (i, wire::session::open(config).await) });
    }
    let mut sessions = Vec::with_capacity(n);
    while let Some(done) = set.join_next().await {
        let (i, session) = done.context("opening a cell session")?;
        sessions.push((i, session?));
    }
    sessions.sort_by_key(|(i, _)| *i);
    Ok(sessions.into_iter().map(|(_, s)| s).collect())
}

/// The raw floor on the cells' sessions: a publisher on kb-store's session and a plain
/// subscriber on each cell's, one way (each subscriber notes when the put arrived) or with
/// echo (each puts the sequence number back from its callback, z_pong's way, and the hub
/// notes when each echo arrived).
struct Fanout {
    publisher: zenoh::pubsub::Publisher<'static>,
    arrivals: mpsc::UnboundedReceiver<(usize, u32, Instant)>,
    payload: Vec<u8>,
    subscribers: usize,
    _declared: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Fanout {
    /// Declare it on `sessions` (keys under `bench/<mode>`) and wait until every subscriber
    /// (and echo) is known to the hub.
    async fn start(
        hub: &Session,
        sessions: &[Session],
        keys: &FleetKeys,
        size: usize,
        echo: bool,
    ) -> anyhow::Result<Self> {
        let mode = if echo { "echo" } else { "oneway" };
        let put_key = format!("{}/bench/{mode}/put", keys.prefix());
        let back_key = format!("{}/bench/{mode}/back", keys.prefix());
        let (tx, arrivals) = mpsc::unbounded_channel::<(usize, u32, Instant)>();
        let mut declared = Vec::new();
        for (i, session) in sessions.iter().enumerate() {
            let back = if echo {
                Some(
                    session
                        .declare_publisher(format!("{back_key}/{i}"))
                        .await
                        .map_err(|e| anyhow::anyhow!("echo publisher: {e}"))?,
                )
            } else {
                None
            };
            let tx = tx.clone();
            let sub = session
                .declare_subscriber(&put_key)
                .callback(move |sample| {
                    let at = Instant::now();
                    let Some(seq) = seq_of(&sample) else { return };
                    match &back {
                        Some(p) => {
                            if let Err(e) = p.put(seq.to_le_bytes().to_vec()).wait() {
                                tracing::warn!("echo put: {e}");
                            }
                        }
                        None => {
                            let _ = tx.send((i, seq, at));
                        }
                    }
                })
                .await
                .map_err(|e| anyhow::anyhow!("raw subscriber: {e}"))?;
            declared.push(sub);
        }
        if echo {
            let tx = tx.clone();
            let sub = hub
                .declare_subscriber(format!("{back_key}/*"))
                .callback(move |sample| {
                    let at = Instant::now();
                    let i = sample
                        .key_expr()
                        .as_str()
                        .rsplit('/')
                        .next()
                        .and_then(|s| s.parse::<usize>().ok());
                    if let (Some(i), Some(seq)) = (i, seq_of(&sample)) {
                        let _ = tx.send((i, seq, at));
                    }
                })
                .await
                .map_err(|e| anyhow::anyhow!("echo subscriber: {e}"))?;
            declared.push(sub);
        }
        let publisher = hub
            .declare_publisher(put_key)
            .await
            .map_err(|e| anyhow::anyhow!("raw publisher: {e}"))?;
        let mut fanout = Fanout {
            publisher,
            arrivals,
            payload: vec![0u8; size.max(4)],
            subscribers: sessions.len(),
            _declared: declared,
        };
        tokio::time::timeout(ROUND_TIMEOUT, fanout.warm_up())
            .await
            .context("waiting for the raw subscribers")??;
        Ok(fanout)
    }

    /// Put round 0 until every subscriber has answered it once.
    async fn warm_up(&mut self) -> anyhow::Result<()> {
        let mut answered = BTreeSet::new();
        while answered.len() < self.subscribers {
            self.put(0).await?;
            let until = tokio::time::sleep(Duration::from_millis(50));
            tokio::pin!(until);
            loop {
                tokio::select! {
                    got = self.arrivals.recv() => match got {
                        Some((i, 0, _)) => { answered.insert(i); }
                        Some(_) => {}
                        None => anyhow::bail!("the raw subscribers stopped"),
                    },
                    () = &mut until => break,
                }
            }
        }
        tokio::time::sleep(SETTLE).await;
        while self.arrivals.try_recv().is_ok() {}
        Ok(())
    }

    async fn put(&mut self, seq: u32) -> anyhow::Result<()> {
        self.payload[..4].copy_from_slice(&seq.to_le_bytes());
        self.publisher
            .put(self.payload.clone())
            .await
            .map_err(|e| anyhow::anyhow!("raw put: {e}"))
    }

    /// One measured round `seq` (from 1): each subscriber's latency into `each`, the last
    /// one's into `last`.
    async fn round(
        &mut self,
        seq: u32,
        each: &mut Series,
        last: &mut Series,
    ) -> anyhow::Result<()> {
        let start = Instant::now();
        self.put(seq).await?;
        let mut got = BTreeSet::new();
        let mut latest = start;
        let collect = async {
            while got.len() < self.subscribers {
                match self.arrivals.recv().await {
                    Some((i, s, at)) if s == seq && got.insert(i) => {
                        each.push(at.duration_since(start));
                        latest = latest.max(at);
                    }
                    Some(_) => {}
                    None => anyhow::bail!("the raw subscribers stopped"),
                }
            }
            anyhow::Ok(())
        };
        tokio::time::timeout(ROUND_TIMEOUT, collect)
            .await
            .with_context(|| format!("raw round {seq}"))??;
        last.push(latest.duration_since(start));
        Ok(())
    }
}

/// The sequence number a raw round's payload starts with.
fn seq_of(sample: &zenoh::sample::Sample) -> Option<u32> {
    let bytes = sample.payload().to_bytes();
    let seq = bytes.get(..4).and_then(|b| <[u8; 4]>::try_from(b).ok())?;
    Some(u32::from_le_bytes(seq))
}

/// What one cell's apply costs in CPU, median of 21 runs each.
struct ApplyCost {
    /// Parsing the changed document and merging it into the running set without checks
    /// (`SkillSet::from_validated_like`): what a cell's feed does on a push of a set kb-store
    /// vouched for.
    build: Duration,
    /// A warm `ParsedDocs::build` after one document changed, validating the set in full (a
    /// set nobody vouched for).
    build_full: Duration,
    /// `VersionedSet::build` of the whole set from nothing (a cell joining).
    cold: Duration,
    /// Of which: parsing every document.
    parse_all: Duration,
    /// Of which: validating the parsed documents as one set.
    validate: Duration,
    /// Parsing only the pushed document.
    parse_pushed: Duration,
    /// Documents in the set.
    documents: usize,
}

fn apply_cost(set: &VersionedSet) -> anyhow::Result<ApplyCost> {
    use ontology::skill;
    let bad = |e: &dyn std::fmt::Debug| anyhow::anyhow!("the served set does not build: {e:?}");
    let cold = median(|| {
        VersionedSet::build(set.documents.values().cloned()).map_err(|e| bad(&e))?;
        Ok(())
    })?;
    // A feed that has the set, then sees inspect-part change: each run is a new version.
    let mut feed = kb_client::skillset::ParsedDocs::default();
    feed.build(set.documents.values().cloned())
        .map_err(|e| bad(&e))?;
    let mut version = set.documents.get("inspect-part").map_or(1, |d| d.version);
    // Each run is the next version of inspect-part, so the feed parses it again.
    let mut next_docs = || {
        version += 1;
        set.documents.values().cloned().map(move |mut d| {
            if d.name == "inspect-part" {
                // A copy, as a cell decodes the pushed document; the others are shared.
                Arc::make_mut(&mut d).version = version;
            }
            d
        })
    };
    let build_full = median(|| {
        feed.build(next_docs()).map_err(|e| bad(&e))?;
        Ok(())
    })?;
    let parse = |d: &msg::SkillDocument| skill::parse_str(&d.name, &d.xml).map_err(|e| bad(&e));
    let parse_all = median(|| {
        for d in set.documents.values() {
            parse(d)?;
        }
        Ok(())
    })?;
    let parsed: Vec<skill::SkillDocument> = set
        .documents
        .values()
        .map(|d| parse(d))
        .collect::<Result<_, _>>()?;
    let validate = median(|| {
        SkillSet::from_documents(parsed.clone()).map_err(|e| bad(&e))?;
        Ok(())
    })?;
    let pushed = set
        .documents
        .get("inspect-part")
        .context("inspect-part is not in the served set")?;
    let parse_pushed = median(|| parse(pushed).map(|_| ()))?;
    // What a cell's feed does on a push of a set kb-store vouched for, through the ontology's
    // public API: parse the changed document and merge it with the parsed others, without the
    // cross-reference checks kb-store already made (the feed's own entry to it is internal).
    let shared: Vec<Arc<skill::SkillDocument>> = parsed.iter().cloned().map(Arc::new).collect();
    let running = SkillSet::from_shared(shared.clone()).map_err(|e| bad(&e))?;
    let at = set
        .documents
        .keys()
        .position(|name| name == "inspect-part")
        .context("inspect-part is not in the served set")?;
    let build = median(|| {
        let mut docs = shared.clone();
        docs[at] = Arc::new(parse(pushed)?);
        SkillSet::from_validated_like(&running, docs).map_err(|e| bad(&e))?;
        Ok(())
    })?;
    Ok(ApplyCost {
        build,
        build_full,
        cold,
        parse_all,
        validate,
        parse_pushed,
        documents: set.documents.len(),
    })
}

/// Start `sessions.len()` FleetLinks and wait until each has applied `hash`.
async fn start_links(
    sessions: &[Session],
    keys: &FleetKeys,
    hash: &str,
    secured: Option<&secured::Secured>,
) -> anyhow::Result<Vec<FleetLink>> {
    let mut links = Vec::new();
    for (i, session) in sessions.iter().enumerate() {
        let handle: SkillHandle = Arc::new(RwLock::new(Arc::new(SkillSet::default())));
        let verifier = secured.map(|s| s.verifier()).transpose()?;
        let link =
            FleetLink::start_verified(session, keys, &secured::cell(i), handle, verifier).await?;
        links.push(link);
    }
    for link in &links {
        let mut applied = link.watch_applied();
        tokio::time::timeout(
            ROUND_TIMEOUT,
            applied.wait_for(|s| s.as_ref().is_some_and(|s| s.hash == hash)),
        )
        .await
        .with_context(|| format!("{} applying the current set", link.cell()))?
        .with_context(|| format!("{}'s link stopped", link.cell()))?;
    }
    Ok(links)
}

/// What a push round reads: kb-store's session's view of the acks and of its own puts.
struct Seen<'a> {
    acks: &'a mut mpsc::UnboundedReceiver<SeenAck>,
    published: &'a mut mpsc::UnboundedReceiver<(u64, Instant)>,
}

/// Measure one cell count. The raw rounds are interleaved with the pushes (a one-way put, an
/// echoed put, a push, and again), so that the floor and the rollout are measured through
/// the same moments of the machine: run one after the other, a stall that hit only one of
/// them moved the ratio by several times.
async fn measure(
    n: usize,
    rounds: usize,
    raw_rounds: usize,
    hub: &Hub<'_>,
    mut seen: Seen<'_>,
    pusher: &mut Pusher<'_>,
) -> anyhow::Result<Row> {
    let keys = hub.keys;
    eprintln!("{n} cells: opening sessions");
    let sessions = open_cells(n, hub.endpoint, hub.secured).await?;
    let current = hub.kb.current().await;
    let doc = current
        .documents
        .get("inspect-part")
        .context("inspect-part is not in the served set")?;
    let size = msg::encode(&**doc).len();

    eprintln!("{n} cells: raw subscribers ({size} B payload), joining the fleet");
    let mut oneway = Fanout::start(hub.session, &sessions, keys, size, false).await?;
    let mut echo = Fanout::start(hub.session, &sessions, keys, size, true).await?;
    let links = start_links(&sessions, keys, &current.hash, hub.secured).await?;
    let names: BTreeSet<String> = links.iter().map(|l| l.cell().to_string()).collect();
    // One unmeasured push, so the ack subscription has reached every cell and the first
    // measured push is like the others.
    let version = pusher.push_next("warm-up").await?;
    acks_of(seen.acks, &names, version).await?;
    tokio::time::sleep(SETTLE).await;
    while seen.acks.try_recv().is_ok() {}
    while seen.published.try_recv().is_ok() {}

    eprintln!("{n} cells: {rounds} pushes, interleaved with {raw_rounds} raw rounds of each kind");
    let mut row = Row {
        cells: n,
        ..Row::default()
    };
    for round in 1..=rounds.max(raw_rounds) {
        if round <= raw_rounds {
            let seq = u32::try_from(round).context("too many raw rounds")?;
            oneway.round(seq, &mut row.raw, &mut row.raw_last).await?;
            tokio::time::sleep(RAW_SETTLE).await;
            echo.round(seq, &mut row.echo, &mut row.echo_last).await?;
            tokio::time::sleep(RAW_SETTLE).await;
        }
        if round <= rounds {
            let xml = pusher.next_xml("measured");
            push_round(pusher, &mut seen, &names, xml, &mut row).await?;
            tokio::time::sleep(SETTLE).await;
        }
    }
    drop((oneway, echo));
    for link in links {
        link.close().await?;
    }
    for session in sessions {
        session
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("closing a cell session: {e}"))?;
    }
    Ok(row)
}

/// One measured push: until every cell in `names` acked it, with each stage's time.
async fn push_round(
    pusher: &Pusher<'_>,
    seen: &mut Seen<'_>,
    names: &BTreeSet<String>,
    xml: String,
    row: &mut Row,
) -> anyhow::Result<()> {
    let start = Instant::now();
    let version = push(pusher.client, pusher.seal, xml).await?;
    row.push_reply.push(start.elapsed());
    let acked = acks_of(seen.acks, names, version).await?;
    for at in acked.values() {
        row.rollout.push(at.duration_since(start));
    }
    if let Some(latest) = acked.values().max() {
        row.rollout_last.push(latest.duration_since(start));
    }
    // kb-store's own put, seen by a local subscriber on its session as it is made.
    let mut put_at = None;
    while let Ok((v, at)) = seen.published.try_recv() {
        if v == version {
            put_at = Some(at);
        }
    }
    let put_at = put_at.with_context(|| format!("no put of inspect-part v{version} seen"))?;
    row.published.push(put_at.duration_since(start));
    for at in acked.values() {
        row.applied_after_publish
            .push(at.saturating_duration_since(put_at));
    }
    Ok(())
}

/// Resident memory of one agent child process, after it applied the set and one push.
struct Memory {
    /// Peak resident memory of a `cell run --kit` that built a kit (see [`cell_run`]).
    cell_run_kib: i64,
    /// The fleet link alone.
    link: LinkMemory,
}

/// Resident memory of the `--agent-child` process, now and at its peak.
struct LinkMemory {
    rss_kib: u64,
    hwm_kib: u64,
}

async fn agent_memory(
    hub: &Hub<'_>,
    acks: &mut mpsc::UnboundedReceiver<SeenAck>,
    pusher: &mut Pusher<'_>,
) -> anyhow::Result<LinkMemory> {
    let exe = std::env::current_exe().context("finding the kitfleet binary")?;
    let mut child = tokio::process::Command::new(exe)
        .args(["bench", "rollout", "--agent-child", hub.endpoint, "--fleet"])
        .arg(hub.keys.fleet())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .context("starting the agent child process")?;
    let pid = child.id().context("the agent child has no pid")?;
    let stdout = child.stdout.take().context("the agent child's stdout")?;
    let mut lines = BufReader::new(stdout).lines();
    let first = tokio::time::timeout(ROUND_TIMEOUT, lines.next_line())
        .await
        .context("waiting for the agent child to apply the set")??;
    if !first.is_some_and(|l| l.starts_with("applied ")) {
        anyhow::bail!("the agent child stopped before applying the set");
    }
    let version = pusher.push_next("rss").await?;
    let only: BTreeSet<String> = [child::CELL.to_string()].into();
    acks_of(acks, &only, version).await?;
    // Let the swap's garbage (the old set, decode buffers) be freed before reading.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let memory = LinkMemory {
        rss_kib: proc_status_kib(pid, "VmRSS:")?,
        hwm_kib: proc_status_kib(pid, "VmHWM:")?,
    };
    // Closing stdin asks the child to leave the fleet and exit.
    drop(child.stdin.take());
    match tokio::time::timeout(Duration::from_secs(10), child.wait()).await {
        Ok(status) => {
            status.context("waiting for the agent child")?;
        }
        Err(_) => child
            .kill()
            .await
            .context("stopping the agent child that did not exit")?,
    }
    Ok(memory)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn verdict(met: bool) -> &'static str {
    if met { "met" } else { "MISSED" }
}

async fn bench(args: RolloutBenchArgs) -> anyhow::Result<ExitCode> {
    let pid = std::process::id();
    let keys = FleetKeys::new(&format!("bench-rollout-{pid}")).context("fleet name")?;
    let db: PathBuf = std::env::temp_dir().join(format!("kitfleet-bench-rollout-{pid}.db"));
    let secured = if args.secured {
        let most = args.cells.iter().copied().max().unwrap_or(0);
        Some(secured::Secured::init(keys.fleet(), most)?)
    } else {
        None
    };
    // Port 0: the system picks it, and the cells are told the one the session got.
    let hub_config = match &secured {
        Some(s) => s.hub_config(0)?,
        None => wire::config::loopback(Some(0), &[])?,
    };
    let hub = wire::session::open(hub_config).await?;
    let endpoint = wire::session::loopback_port(&hub)
        .await
        .map(wire::config::loopback_endpoint)
        .context("kb-store's session listens on no loopback port")?;
    let url = args
        .db
        .clone()
        .unwrap_or_else(|| format!("sqlite://{}", db.display()));
    let store = Store::open(&url).await?;
    let options = ServeOptions {
        trust: secured.as_ref().map(|s| s.kb_trust()).transpose()?,
        ..ServeOptions::default()
    };
    let kb = KbServer::start(hub.clone(), keys.clone(), store, options).await?;
    let client = KbClient::new(hub.clone(), keys.clone());
    let (ack_tx, mut acks) = mpsc::unbounded_channel::<SeenAck>();
    let _ack_sub = hub
        .declare_subscriber(keys.cells_acks())
        .callback(move |sample| {
            let at = Instant::now();
            if let Ok(ack) = msg::decode_payload::<msg::SkillApplied>(sample.payload()) {
                let _ = ack_tx.send(SeenAck { at, ack });
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to {}: {e}", keys.cells_acks()))?;

    let (put_tx, mut puts) = mpsc::unbounded_channel::<(u64, Instant)>();
    let _put_sub = hub
        .declare_subscriber(keys.skills_all())
        .callback(move |sample| {
            let at = Instant::now();
            if let Ok(doc) = msg::decode_payload::<msg::SkillDocument>(sample.payload())
                && doc.name == "inspect-part"
            {
                let _ = put_tx.send((doc.version, at));
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to {}: {e}", keys.skills_all()))?;

    let base_path = ontology::skill::shipped_dir().join("extra/inspect-part.xml");
    let base = std::fs::read_to_string(&base_path)
        .with_context(|| format!("reading {}", base_path.display()))?;
    let mut pusher = Pusher {
        client: &client,
        seal: secured.as_ref().map(|s| &s.operator),
        base: &base,
        count: 0,
    };
    pusher.push_next("first").await?;
    let cost = apply_cost(&*kb.current().await)?;

    let kb_side = Hub {
        session: &hub,
        endpoint: &endpoint,
        keys: &keys,
        kb: &kb,
        secured: secured.as_ref(),
    };
    let mut rows = Vec::new();
    for &n in &args.cells {
        let seen = Seen {
            acks: &mut acks,
            published: &mut puts,
        };
        rows.push(measure(n, args.pushes, args.raw_puts, &kb_side, seen, &mut pusher).await?);
    }
    let signatures = match &secured {
        Some(s) => {
            let current = kb.current().await;
            let doc = current
                .documents
                .get("inspect-part")
                .context("inspect-part is not in the served set")?;
            Some(s.seal_and_check(doc)?)
        }
        None => None,
    };
    // The child agent joins without keys; a secured fleet would refuse it.
    let memory = if args.no_memory || args.secured {
        None
    } else {
        eprintln!("one agent process: resident memory");
        let link = agent_memory(&kb_side, &mut acks, &mut pusher).await?;
        eprintln!("one `cell run` building a kit: peak resident memory");
        let cell_run_kib = cell_run::peak_kib(&endpoint, keys.fleet(), &args.nist_dir).await?;
        Some(Memory { cell_run_kib, link })
    };
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    // Others' load on the machine moves the p99s most; say what it was.
    let load = load_average();
    kb.stop().await;
    if let Some(s) = secured {
        s.remove();
    }
    hub.close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))?;
    // The store is the bench's scratch file; a leftover one would only waste disk.
    if args.db.is_none() {
        for suffix in ["", "-wal", "-shm"] {
            let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
        }
    }

    let doc_size = base.len();
    println!(
        "bench rollout: skill push -> every cell applied, against a raw Zenoh fan-out ({cores} cores, one process; load average {load} at the end)"
    );
    println!(
        "  rollout: {} pushes per cell count of inspect-part.xml (~{doc_size} B, a changing comment, so each is a new version)",
        args.pushes
    );
    println!(
        "    through kb-store's push queryable (KbClient, as `kitfleet skill push`), store {}; per cell: push sent -> its SkillApplied ack received",
        if args.db.is_some() {
            url.as_str()
        } else {
            "a SQLite file in the temp dir"
        }
    );
    println!(
        "    each cell: FleetLink + SkillHandle on its own Zenoh peer session, {} to kb-store's session, where the acks are seen",
        if args.secured {
            "mutual TLS (its own certificate) on 127.0.0.1"
        } else {
            "tcp/127.0.0.1"
        }
    );
    if let Some((seal, check)) = signatures {
        println!(
            "  secured: the operator seals each push, kb-store checks it and seals each document, every cell checks it against its pinned roster; one document: seal {:.3} ms, check {:.3} ms (target: both < 0.1 ms)",
            ms(seal),
            ms(check)
        );
        println!(
            "    compare with the same run without --secured for what TLS and the signatures cost (target: 100-cell p99 within 1.5x)"
        );
    }
    println!(
        "  raw: {} puts of the same size from kb-store's session to one plain subscriber on each of the same sessions (one way; echo: until each subscriber's put comes back), interleaved with the pushes",
        args.raw_puts
    );
    println!(
        "  one cell's apply of a push (parsing the changed document, merging the set kb-store vouched for): median {:.3} ms ({:.3} ms validating it in full); from nothing (a joining cell) {:.3} ms = parsing {} documents {:.3} ms + validating the set {:.3} ms;",
        ms(cost.build),
        ms(cost.build_full),
        ms(cost.cold),
        cost.documents,
        ms(cost.parse_all),
        ms(cost.validate)
    );
    println!(
        "    of which parsing the pushed document {:.3} ms (the swap itself only moves a pointer)",
        ms(cost.parse_pushed)
    );
    println!(
        "    here N cells' applies share {cores} cores (N x {:.3} ms of CPU per push); in a fleet each cell has its own",
        ms(cost.build)
    );
    println!();
    println!(
        "{:>5}  {:<30} {:>8} {:>8} {:>8} {:>8}",
        "cells", "path", "p50 ms", "p99 ms", "max ms", "samples"
    );
    let line = |n: usize, what: &str, s: &Series| {
        println!(
            "{n:>5}  {what:<30} {:>8.2} {:>8.2} {:>8.2} {:>8}",
            s.p50(),
            s.p99(),
            s.max(),
            s.len()
        );
    };
    let mut met = true;
    for r in &rows {
        let cpu = ms(cost.build) * r.cells as f64 / cores.max(1) as f64;
        println!(
            "{:>5}  (the cells' applies alone keep {cores} cores busy {cpu:.1} ms per push)",
            r.cells
        );
        line(r.cells, "rollout, per cell", &r.rollout);
        line(r.cells, "rollout, last cell of a push", &r.rollout_last);
        line(r.cells, "  push -> kb-store's put", &r.published);
        line(r.cells, "  put -> cell applied", &r.applied_after_publish);
        line(r.cells, "  push reply", &r.push_reply);
        line(r.cells, "raw fan-out, per subscriber", &r.raw);
        line(r.cells, "raw fan-out, last subscriber", &r.raw_last);
        line(r.cells, "raw fan-out + echo, per sub", &r.echo);
        line(r.cells, "raw fan-out + echo, last sub", &r.echo_last);
        let ratio = r.rollout.p99() / r.raw.p99();
        let ratio_echo = r.rollout.p99() / r.echo.p99();
        println!(
            "{:>5}  rollout / raw: p99 {ratio:.1}x (one way), {ratio_echo:.1}x (with echo); p50 {:.1}x, {:.1}x",
            r.cells,
            r.rollout.p50() / r.raw.p50(),
            r.rollout.p50() / r.echo.p50()
        );
        if r.cells == 100 {
            let p99_met = r.rollout.p99() < TARGET_P99_MS;
            let ratio_met = ratio <= TARGET_RATIO;
            met &= p99_met && ratio_met;
            println!(
                "  target, 100 cells: applied p99 < {TARGET_P99_MS} ms: {:.2} ms {}; within {TARGET_RATIO}x of raw fan-out: {ratio:.1}x {}",
                r.rollout.p99(),
                verdict(p99_met),
                verdict(ratio_met)
            );
        }
        if r.cells == 1000 {
            let p99_met = r.rollout.p99() < TARGET_P99_1000_MS;
            met &= p99_met;
            println!(
                "  target, 1,000 cells: applied p99 < {TARGET_P99_1000_MS} ms: {:.2} ms {}; the floor, the raw fan-out + echo alone (no kb-store, no cell work): p99 {:.2} ms",
                r.rollout.p99(),
                verdict(p99_met),
                r.echo.p99()
            );
        }
    }
    if let Some(m) = memory {
        let mib = |kib: u64| kib as f64 / 1024.0;
        let cell_run = m.cell_run_kib as f64 / 1024.0;
        let rss_met = cell_run < TARGET_RSS_MIB;
        met &= rss_met;
        println!(
            "one real agent (`kitfleet cell run --kit {}` on this fleet, against `kitfleet sim serve` over CRCL, exiting once the kit is built and verified):",
            cell_run::DESIGN
        );
        println!(
            "  peak resident memory {cell_run:.1} MiB (over its whole life); target < {TARGET_RSS_MIB} MiB: {}",
            verdict(rss_met)
        );
        println!(
            "  of which the fleet link alone (`--agent-child`: FleetLink + SkillHandle, after the set and one push): VmRSS {:.1} MiB, peak VmHWM {:.1} MiB",
            mib(m.link.rss_kib),
            mib(m.link.hwm_kib)
        );
    }
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
