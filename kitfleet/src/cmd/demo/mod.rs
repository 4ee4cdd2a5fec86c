//! `kitfleet demo`: a whole fleet in one process on embedded defaults.
//!
//! kb-store (SQLite), the orchestrator (SQLite) and N simulated cells built from NIST's
//! Init1 workstation, each cell's sim and agent on their own Zenoh sessions, all clients of
//! one loopback router session (which outside watchers can join too). It submits a batch of kit orders (some high priority), pushes the
//! `inspect-part` skill partway through, kills one cell's agent mid-kit, and waits until every
//! kit is built and verified, or blocked with its reason. The view is fed only by Zenoh.

mod cells;
mod view;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Args;
use kb_client::KbClient;
use kb_store::{KbServer, ServeOptions};
use orchestrator::KitDesign;
use orchestrator::service::{Orchestrator, OrchestratorConfig};
use sim_cell::{FaultPlan, TimeScale};
use trust::{Identity, KeysDir};
use wire::msg::{self, KitPhase};
use wire::{FleetKeys, Mode, ZenohArgs};

use self::cells::{CellPlan, DemoCell, Shared};
use self::view::View;
use super::failure_args::FailureArgs;
use super::fleet_args::{FleetArgs, runtime};
use super::security::{self, Credentials, Security};

/// The skill the demo pushes partway through: the paper's own example (section 3.4).
use super::INSPECT_PART;

/// `kitfleet demo`.
#[derive(Args)]
pub struct DemoArgs {
    /// How many simulated cells.
    #[arg(long, default_value_t = 3)]
    cells: usize,
    /// How many kits to order.
    #[arg(long, default_value_t = 12)]
    kits: u32,
    /// Simulated seconds per wall second, or `instant` (a kit is about 6 simulated minutes).
    #[arg(long, default_value = "100")]
    time_scale: TimeScale,
    /// A fault plan (JSON, see sim-cell's `faults` module) for one cell's sim.
    #[arg(long, value_name = "FILE")]
    faults: Option<PathBuf>,
    /// Which cell the fault plan is for, 1-based (cell-1 has an endless stock room, cell-2
    /// stock for half the kits, cell-3 for one).
    #[arg(long, value_name = "N", default_value_t = 1)]
    fault_cell: usize,
    /// Where the SQLite files go (default: a new directory under the system temp dir).
    #[arg(long, value_name = "DIR")]
    data: Option<PathBuf>,
    /// An el-robotics-core folder of NIST's files to use instead of the copy shipped with
    /// kitfleet (its Init1 and Goal1 workstations).
    #[arg(long, value_name = "DIR")]
    nist: Option<PathBuf>,
    /// Do not kill a cell partway.
    #[arg(long)]
    no_kill: bool,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = 600)]
    timeout: u64,
    /// Serve the web console (`kitfleet console`) for the demo's fleet on this address and
    /// print its URL; the fleet then stays up after its kits until Ctrl-C.
    #[arg(long, value_name = "ADDR")]
    http: Option<std::net::SocketAddr>,
    /// Attempts per kit and the cells' circuit breaker, as `orchestrator serve` takes them.
    #[command(flatten)]
    failures: FailureArgs,
    /// The fleet's router: `--listen` sets where it listens (default: a free loopback port),
    /// `--connect` joins it to other routers, `--zenoh-config` is its config file.
    #[command(flatten)]
    fleet: FleetArgs,
}

/// Run the demo.
pub fn run(args: DemoArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(demo(args))
}

/// `--nist DIR`, or the shipped NIST files written out in the demo's data directory.
fn nist_dir(args: &DemoArgs, data: &std::path::Path) -> anyhow::Result<PathBuf> {
    let Some(dir) = &args.nist else {
        return crate::nist::write_to(&data.join("nist/el-robotics-core"));
    };
    if !dir.join("xml").is_dir() {
        bail!(
            "--nist {}: not an el-robotics-core folder (it has no xml/)",
            dir.display()
        );
    }
    Ok(dir.clone())
}

/// The demo's router: on `--listen` if given, else on the host's router endpoint
/// (tcp/localhost:7447) so that `kitfleet watch` finds it with no flag, else, when another
/// router has that port, on a free loopback port. Returns where it listens.
async fn open_hub(
    fleet: &FleetArgs,
    security: &Security,
) -> anyhow::Result<(zenoh::Session, Vec<String>)> {
    let hub_config = |listen: Vec<String>| -> anyhow::Result<zenoh::Config> {
        let mut config = ZenohArgs {
            mode: Some(Mode::Router),
            listen,
            connect: fleet.connect.clone(),
            config_file: fleet.zenoh_config.clone(),
            multicast: false,
        }
        .to_config()?;
        security.apply(&mut config)?;
        Ok(config)
    };
    if !fleet.listen.is_empty() {
        let config = hub_config(fleet.listen.clone())?;
        let hub = wire::session::open(config).await?;
        // A port 0 is the system's pick: the cells must be told the one it got.
        let listen = if fleet.listen.iter().any(|e| e.ends_with(":0")) {
            wire::session::listening(&hub).await
        } else {
            fleet.listen.clone()
        };
        return Ok((hub, listen));
    }
    let host = vec![wire::config::host_router()];
    match wire::session::open(hub_config(host.clone())?).await {
        Ok(hub) => Ok((hub, host)),
        Err(e) => {
            tracing::info!(
                "{} is taken ({e}); the demo's router takes a free port",
                host[0]
            );
            let config = hub_config(vec![wire::config::loopback_endpoint(0)])?;
            let hub = wire::session::open(config).await?;
            let free = wire::session::listening(&hub).await;
            Ok((hub, free))
        }
    }
}

/// The demo's keys: `--keys DIR`, or new ones in its data directory (reused on a rerun with
/// the same `--data`); `None` with `--insecure`, which says so.
fn demo_keys(
    args: &DemoArgs,
    data: &std::path::Path,
    fleet: &str,
    cells: &[String],
) -> anyhow::Result<Option<KeysDir>> {
    if args.fleet.insecure {
        eprintln!(
            "warning: insecure: the demo's fleet runs on plain TCP, with no authentication, no \
             access control and no signatures"
        );
        return Ok(None);
    }
    let path = args.fleet.keys.clone().unwrap_or_else(|| data.join("keys"));
    if !KeysDir::exists(&path) {
        KeysDir::init(&path, fleet, &super::keys::initial_identities(cells), &[])?;
    }
    let dir = KeysDir::new(&path);
    let roster = dir.roster()?;
    for id in super::keys::initial_identities(cells) {
        if !roster.has(&id) {
            dir.add(&id, &[])?;
        }
    }
    Ok(Some(dir))
}

/// The demo's first lines: where its router is, and how a watcher or a monitor joins it.
fn print_how_to_watch(
    keys: &FleetKeys,
    listen: &[String],
    dir: Option<&KeysDir>,
    data: &std::path::Path,
) {
    let mut watch = format!("kitfleet watch --fleet {}", keys.fleet());
    let endpoint = connect_to(&listen[0]);
    if listen[0] != wire::config::host_router() || dir.is_some() {
        watch.push_str(&format!(" --connect {endpoint}"));
    }
    let Some(dir) = dir else {
        println!(
            "kitfleet demo: fleet `{}` on {} (watch it: {watch}); data in {}",
            keys.fleet(),
            listen.join(", "),
            data.display()
        );
        return;
    };
    let tls = endpoint.replacen("tcp/", "tls/", 1);
    let watch = format!("kitfleet watch --fleet {} --connect {tls}", keys.fleet());
    println!(
        "kitfleet demo: fleet `{}` on {} (mutual TLS, access control, signed skills); data in {}",
        keys.fleet(),
        tls,
        data.display()
    );
    let monitor = security::monitor();
    println!(
        "  watch it: {watch} --keys {} --identity {monitor}",
        dir.path().display()
    );
    let d = dir.path().display();
    println!(
        "  a monitor connects to {tls} with root_ca_certificate {d}/ca.pem, connect_certificate \
         {d}/monitor/watch/cert.pem, connect_private_key {d}/monitor/watch/key.pem"
    );
}

/// Where a process on this host connects to reach a router listening on `endpoint`.
fn connect_to(endpoint: &str) -> String {
    endpoint.replace("0.0.0.0", "127.0.0.1")
}

/// The varied cells: a stock room that never runs out, one for half the kits, one with a
/// single restock and no part c beyond what the cell holds; then again.
fn cell_plans(
    n: usize,
    kits: u32,
    design: &KitDesign,
    faults: FaultPlan,
    fault_cell: usize,
) -> Vec<CellPlan> {
    let times = |k: u32, skip: Option<&str>| -> BTreeMap<String, u32> {
        design
            .needs()
            .into_iter()
            .filter(|(sku, _)| Some(*sku) != skip)
            .map(|(sku, n)| (sku.to_string(), n * k))
            .collect()
    };
    let short = design.parts.last().map(String::as_str);
    (0..n)
        .map(|i| {
            let (supply, speed) = match i % 3 {
                0 => (None, 1.0),
                1 => (Some(times(kits / 2, None)), 1.25),
                _ => (Some(times(1, short)), 0.8),
            };
            CellPlan {
                name: format!("cell-{}", i + 1),
                supply,
                speed,
                faults: if i + 1 == fault_cell {
                    faults.clone()
                } else {
                    FaultPlan::default()
                },
            }
        })
        .collect()
}

/// The orders: pairs of kits, every third order high priority.
fn order_batch(design: &str, kits: u32) -> Vec<msg::KitOrder> {
    let mut orders = Vec::new();
    let mut left = kits;
    while left > 0 {
        let quantity = left.min(2);
        let priority = if orders.len() % 3 == 2 {
            msg::Priority::High
        } else {
            msg::Priority::Normal
        };
        orders.push(msg::KitOrder {
            kit_design: design.to_string(),
            quantity,
            priority: priority as i32,
            ..Default::default()
        });
        left -= quantity;
    }
    orders
}

async fn demo(args: DemoArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let data = match &args.data {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("kitfleet-demo-{}", std::process::id())),
    };
    std::fs::create_dir_all(&data).with_context(|| format!("creating {}", data.display()))?;
    let nist = nist_dir(&args, &data)?;
    let xml = nist.join("xml/kittingWorkstation/xmlInstanceFiles");
    let init_file = xml.join("kittingInstancesInit1.xml");
    let goal_file = xml.join("kittingInstancesGoal1.xml");
    let init = ontology::workstation::load_file(&init_file)
        .with_context(|| format!("loading {}", init_file.display()))?;
    let goal = ontology::workstation::load_file(&goal_file)
        .with_context(|| format!("loading {}", goal_file.display()))?;
    let designs = KitDesign::all_from_workstation(&goal);
    let design = designs.first().context("Goal1 has no kit design")?.clone();
    let goals: BTreeMap<_, _> = goal
        .kit_designs
        .keys()
        .map(|d| (d.clone(), goal.clone()))
        .collect();
    let faults = match &args.faults {
        Some(path) => FaultPlan::load(path)?,
        None => FaultPlan::default(),
    };

    if args.fault_cell == 0 || args.fault_cell > args.cells {
        bail!(
            "--fault-cell {}: the demo has cells 1 to {}",
            args.fault_cell,
            args.cells
        );
    }
    let plans = cell_plans(args.cells, args.kits, &design, faults, args.fault_cell);
    let names: Vec<String> = plans.iter().map(|p| p.name.clone()).collect();

    // The router every other session of the demo (and any outside watcher) connects to.
    let keys = args.fleet.keys()?;
    let dir = demo_keys(&args, &data, keys.fleet(), &names)?;
    let as_identity = |identity: Identity| match &dir {
        Some(dir) => Security::Secured(Credentials {
            dir: dir.clone(),
            identity,
        }),
        None => Security::Insecure,
    };
    let (hub, listen) =
        open_hub(&args.fleet, &as_identity(Identity::Router("main".into()))).await?;
    let connect: Vec<String> = listen.iter().map(|e| connect_to(e)).collect();
    // Clients of the router: Zenoh peers that reach each other only through a router
    // without listening themselves are not routed to each other.
    let peer = |identity: Identity| -> anyhow::Result<zenoh::Config> {
        let mut config = ZenohArgs {
            mode: Some(Mode::Client),
            connect: connect.clone(),
            ..ZenohArgs::default()
        }
        .to_config()?;
        as_identity(identity).apply(&mut config)?;
        Ok(config)
    };
    print_how_to_watch(&keys, &listen, dir.as_ref(), &data);
    let console = match args.http {
        Some(addr) => {
            Some(super::console::serve_demo(&keys, peer(security::monitor())?, addr).await?)
        }
        None => None,
    };

    let sqlite = |name: &str| format!("sqlite://{}", data.join(name).display());
    let kb_store = kb_store::Store::open(&sqlite("kb.sqlite")).await?;
    // NIST's workstations, so that kb-store plans each kit from the goal of its design.
    kb_store::server::register_dir(&kb_store, &xml).await?;
    let kb_trust = match &dir {
        Some(dir) => Some(std::sync::Arc::new(kb_store::server::KbTrust {
            seal: trust::Seal::load(dir, &Identity::KbStore)?,
            operators: trust::Verifier::live(dir)?,
        })),
        None => None,
    };
    let kb_options = ServeOptions {
        trust: kb_trust,
        ..ServeOptions::default()
    };
    let kb = KbServer::start(hub.clone(), keys.clone(), kb_store, kb_options).await?;
    let orch_session = wire::session::open(peer(Identity::Orchestrator)?).await?;
    let orch = Orchestrator::start(
        &orch_session,
        &keys,
        orchestrator::store::Store::open(&sqlite("orders.sqlite")).await?,
        designs.clone(),
        OrchestratorConfig {
            failures: args.failures.policy(),
            ..OrchestratorConfig::default()
        },
    )
    .await?;

    // The demo's own view, orders and push: an operator's.
    let watcher = wire::session::open(peer(security::operator())?).await?;
    let seal = match &dir {
        Some(dir) => Some(trust::Seal::load(dir, &security::operator())?),
        None => None,
    };
    let view = View::start(&watcher, &keys, &names, u64::from(args.kits)).await?;
    let shared = Shared {
        keys: &keys,
        peer: &peer,
        verifier: dir.as_ref().map(trust::Verifier::pinned).transpose()?,
        init_file: &init_file,
        init: &init,
        goals: &goals,
        data: &data,
        time_scale: args.time_scale,
    };
    let mut cells = Vec::new();
    for plan in plans {
        let supply = match &plan.supply {
            None => "unlimited supply".to_string(),
            Some(s) => format!("supply {s:?}"),
        };
        view.say(&format!(
            "{}: Init1, speed {}, {supply}",
            plan.name, plan.speed
        ));
        cells.push(DemoCell::start(plan, &shared).await?);
    }

    let order_ids = submit_all(&watcher, &keys, &design.name, args.kits, &view).await?;
    let mut killed = None;
    let desk = Desk {
        session: &watcher,
        keys: &keys,
        seal: seal.as_ref(),
    };
    let result = drive(&args, &view, &desk, &mut cells, &order_ids, &mut killed).await;
    view.finish();
    if let Some(console) = console {
        console.linger().await?;
    }

    let snapshot = orch.snapshot().await;
    let listing = list_kits(&watcher, &keys).await;
    // Each cell's circuit breaker, for the state column: a cell whose kits kept failing says so.
    let health: BTreeMap<String, msg::CellHealth> =
        orchestrator::client::cells(&watcher, &keys, Duration::from_secs(5))
            .await
            .map(|l| l.cells.into_iter().map(|c| (c.cell.clone(), c)).collect())
            .unwrap_or_default();
    // The orchestrator goes first: cells leaving afterwards are not losses to reassign.
    orch.stop().await;
    // The summary counts what the fleet saw on Zenoh, not what each agent says of itself.
    for cell in cells {
        cell.stop().await;
    }
    kb.stop().await;
    let reassigned: u32 = snapshot.iter().map(|k| k.epoch.saturating_sub(1)).sum();
    let seen = view::lock(&view.seen);
    print_summary(
        &seen,
        &names,
        &health,
        killed.as_deref(),
        reassigned,
        started.elapsed(),
    );
    let listing = listing.context("listing the orders at the end")?;
    print_retries(&listing);
    let ok = report_kits(&listing, &seen);
    drop(seen);
    result?;
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Submit the batch; the orchestrator refuses until a cell that can build the design reported.
async fn submit_all(
    session: &zenoh::Session,
    keys: &FleetKeys,
    design: &str,
    kits: u32,
    view: &View,
) -> anyhow::Result<Vec<String>> {
    let mut ids = Vec::new();
    for order in order_batch(design, kits) {
        let deadline = Instant::now() + Duration::from_secs(30);
        let id = loop {
            match orchestrator::client::submit(session, keys, order.clone(), Duration::from_secs(5))
                .await
            {
                Ok(id) => break id,
                Err(e) if Instant::now() < deadline => {
                    tracing::debug!("submitting: {e}; retrying");
                    tokio::time::sleep(Duration::from_millis(200)).await;
                }
                Err(e) => return Err(e).context("submitting an order"),
            }
        };
        let high = order.priority == msg::Priority::High as i32;
        view.say(&format!(
            "order {id}: {} x {}{}",
            order.quantity,
            order.kit_design,
            if high { " (high priority)" } else { "" }
        ));
        ids.push(id);
    }
    Ok(ids)
}

/// Push the skill at a third of the kits, kill a cell mid-kit from then on, wait for every kit to end.
/// The demo's operator: its session, the fleet's keys, and its seal (`None` if insecure).
struct Desk<'a> {
    session: &'a zenoh::Session,
    keys: &'a FleetKeys,
    seal: Option<&'a trust::Seal>,
}

/// How long the demo waits for the orchestrator's list of kits, and how many unanswered asks
/// in a row end it.
const LIST_WAIT: Duration = Duration::from_secs(5);
const LIST_TRIES: u32 = 4;

/// The orchestrator's list of kits. One late answer on a loaded machine is no reason to end
/// the demo (warned, asked again); [`LIST_TRIES`] in a row are.
async fn list_kits(
    session: &zenoh::Session,
    keys: &FleetKeys,
) -> Result<msg::OrderListing, orchestrator::client::ClientError> {
    let mut tries = 1;
    loop {
        match orchestrator::client::list(session, keys, None, LIST_WAIT).await {
            Err(e) if tries < LIST_TRIES => {
                tracing::warn!("asking the orchestrator for its kits: {e}; asking again");
                tries += 1;
            }
            done => return done,
        }
    }
}

async fn drive(
    args: &DemoArgs,
    view: &View,
    desk: &Desk<'_>,
    cells: &mut [DemoCell],
    order_ids: &[String],
    killed_cell: &mut Option<String>,
) -> anyhow::Result<()> {
    let (session, keys) = (desk.session, desk.keys);
    let deadline = Instant::now() + Duration::from_secs(args.timeout);
    let mut pushed = false;
    let mut killed = args.no_kill || cells.len() < 2;
    let third = (args.kits as usize).div_ceil(3);
    loop {
        if !pushed && view.done() >= third {
            pushed = true;
            push_inspect_part(session, keys, view, desk.seal).await?;
        }
        // From a third of the kits on (not half: on a loaded machine the last kits can all end
        // on the first cell before another is caught mid-kit, and the demo then kills none).
        if !killed && pushed && view.done() >= third {
            // The last cell with a kit on the go, not the first: it never runs out of stock.
            let victim = view
                .building()
                .into_iter()
                .rfind(|(c, _)| c != &cells[0].name);
            if let Some((name, (order, kit))) = victim
                && let Some(cell) = cells.iter_mut().find(|c| c.name == name)
            {
                killed = true;
                *killed_cell = Some(name.clone());
                cell.kill().await;
                view.say(&format!(
                    "killed {name}'s agent mid-kit (order {order} kit {kit}): its kits go elsewhere"
                ));
            }
        }
        let listing = list_kits(session, keys).await?;
        let ours = listing.orders.iter().filter(|o| {
            o.order
                .as_ref()
                .is_some_and(|k| order_ids.contains(&k.order_id))
        });
        let kits: Vec<&msg::KitState> = ours.flat_map(|o| &o.kits).collect();
        let open = kits.iter().filter(|k| !is_final(k.phase)).count();
        let blocked = kits.iter().any(|k| k.phase == KitPhase::Blocked as i32);
        // A kit blocked while a cell sits out a quarantine is placed again when the cell's
        // probe comes: the batch is not over yet.
        if open == 0 && !(blocked && quarantine_pending(session, keys).await) {
            return Ok(());
        }
        if Instant::now() > deadline {
            bail!("{open} kits still open after {} s", args.timeout);
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
}

/// Whether a live cell is quarantined or on probation (its breaker not closed).
async fn quarantine_pending(session: &zenoh::Session, keys: &FleetKeys) -> bool {
    let Ok(listing) = orchestrator::client::cells(session, keys, Duration::from_secs(5)).await
    else {
        return false;
    };
    listing
        .cells
        .iter()
        .any(|c| c.alive && c.breaker() != msg::CellBreaker::Closed)
}

fn is_final(phase: i32) -> bool {
    matches!(
        KitPhase::try_from(phase),
        Ok(KitPhase::Built | KitPhase::Blocked | KitPhase::Failed | KitPhase::Cancelled)
    )
}

async fn push_inspect_part(
    session: &zenoh::Session,
    keys: &FleetKeys,
    view: &View,
    seal: Option<&trust::Seal>,
) -> anyhow::Result<()> {
    let client = KbClient::new(session.clone(), keys.clone());
    let mut push = msg::SkillPush {
        sources: vec![msg::SkillSource {
            file: "inspect-part.xml".into(),
            xml: INSPECT_PART.into(),
        }],
        origin: "kitfleet demo".into(),
        ..Default::default()
    };
    if let Some(seal) = seal {
        seal.skill_push(&mut push);
    }
    let reply = client.push(&push).await.context("pushing inspect-part")?;
    match reply.outcome {
        Some(msg::skill_push_reply::Outcome::Accepted(a)) => {
            let versions: Vec<String> = a
                .skills
                .iter()
                .map(|s| format!("{} v{}", s.name, s.version))
                .collect();
            view.say(&format!(
                "pushed {} to the fleet: kits started from now on plan with it",
                versions.join(", ")
            ));
            Ok(())
        }
        Some(msg::skill_push_reply::Outcome::Rejected(r)) => {
            let errors: Vec<String> = r
                .errors
                .iter()
                .map(|e| format!("{}:{}:{}: {}", e.file, e.line, e.column, e.message))
                .collect();
            bail!("kb-store rejected inspect-part: {}", errors.join("; "))
        }
        None => bail!("kb-store sent an empty push reply"),
    }
}

fn print_summary(
    seen: &view::Seen,
    names: &[String],
    health: &BTreeMap<String, msg::CellHealth>,
    killed: Option<&str>,
    reassigned: u32,
    wall: Duration,
) {
    println!();
    println!(
        "{:<8} {:>6} {:>10} {:>17} {:>11}  state",
        "cell", "built", "not built", "actions verified", "recoveries"
    );
    for name in names {
        let t = seen.cells.get(name).cloned().unwrap_or_default();
        let acked = seen
            .acks
            .keys()
            .any(|(c, s)| c == name && s == "inspect-part");
        let state = match (killed == Some(name.as_str()), acked) {
            (true, _) => "lost (killed)",
            (false, true) => "alive, inspect-part applied",
            (false, false) => "alive",
        };
        let mut state = match health.get(name) {
            Some(h) if h.breaker() != msg::CellBreaker::Closed => {
                format!("{state}, {}", crate::cmd::watch::health_text(Some(h)))
            }
            _ => state.to_string(),
        };
        if let Some(why) = seen.faults.get(name) {
            state = format!("{state}, FAULTED: {why}");
        }
        println!(
            "{:<8} {:>6} {:>10} {:>17} {:>11}  {state}",
            name, t.built, t.not_built, t.actions_verified, t.recoveries
        );
    }
    let with_inspection = seen
        .actions
        .iter()
        .filter(|(k, a)| seen.done.contains(k) && a.contains("inspect-part"))
        .count();
    let moved = seen.builders.values().filter(|c| c.len() > 1).count();
    println!(
        "kits built and verified: {} ({} with inspect-part); reassignments: {reassigned} \
         ({moved} kits started on more than one cell); wall time {:.1} s",
        seen.done.len(),
        with_inspection,
        wall.as_secs_f64()
    );
    if !seen.causes.is_empty() {
        let causes: Vec<String> = seen
            .causes
            .iter()
            .map(|(c, n)| format!("{c} {n}"))
            .collect();
        println!("recoveries by cause: {}", causes.join(", "));
    }
}

/// How many kits a cell failed and another attempt built, when any did.
fn print_retries(listing: &msg::OrderListing) {
    let kits = listing.orders.iter().flat_map(|o| &o.kits);
    let failed = |k: &msg::KitState| {
        k.attempts
            .iter()
            .filter(|a| a.outcome == KitPhase::Failed as i32)
            .count()
    };
    let (retried, attempts) = kits
        .filter(|k| failed(k) > 0)
        .fold((0, 0), |(n, f), k| (n + 1, f + failed(k)));
    if retried > 0 {
        println!(
            "kits failed on a cell and tried again: {retried} ({attempts} failed attempt(s); \
             `kitfleet order status ID` lists them)"
        );
    }
}

/// Every kit's end; true when each was built and verified, or blocked with a reason.
fn report_kits(listing: &msg::OrderListing, seen: &view::Seen) -> bool {
    let mut ok = true;
    for o in &listing.orders {
        for k in &o.kits {
            let phase = KitPhase::try_from(k.phase).unwrap_or(KitPhase::Unspecified);
            let fine = match phase {
                KitPhase::Built => {
                    k.verified || seen.done.contains(&(k.order_id.clone(), k.kit_index))
                }
                KitPhase::Blocked => !k.reason.is_empty(),
                _ => false,
            };
            if !fine {
                ok = false;
                println!(
                    "  order {} kit {}: {} {}",
                    k.order_id,
                    k.kit_index,
                    phase.as_str_name(),
                    k.reason
                );
            } else if phase == KitPhase::Blocked {
                println!(
                    "  order {} kit {}: blocked: {}",
                    k.order_id, k.kit_index, k.reason
                );
            }
        }
    }
    ok
}
