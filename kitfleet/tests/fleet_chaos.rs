//! The chaos soak (issue 15, item 8): 50 kits flow through a 3-cell fleet of real processes
//! while a seeded schedule SIGKILLs a random service every few seconds and restarts it with the
//! same arguments on its same SQL file, and one cell is cut off the network and healed.
//!
//! **Processes.** A bare `kitfleet router`, kb-store (`kb.sqlite`, serving plans for NIST's
//! Goal1), the orchestrator (`orders.sqlite`), and per cell a sim and an agent (`cell-N.sqlite`),
//! every one a client of the router. The killed ones are kb-store, the orchestrator, any agent
//! and any sim. The router is not: it is the fleet's one switch, through which every process
//! and the test's own session meet (a host's router, as `wire/README.md` lays out); killing it
//! would test Zenoh's reconnection, and would blind the test to the reports it counts.
//!
//! **Partitions.** cell-3's sim and agent run inside a network namespace `kf-chaos-<pid>` that
//! the test creates, joined to the host by a veth pair with private addresses (nothing leaves
//! this host); the router also listens on the host end. A partition sets the host end down, a
//! heal sets it up. Some partitions outlast Zenoh's lease (10 s), so that the orchestrator loses
//! the cell and places its kit elsewhere; others do not. The namespace and the veth are removed
//! by a guard however the test ends. Without the right to create them (not root, no
//! CAP_NET_ADMIN) the test says so and runs without partitions.
//!
//! **Checked at the end.** Every kit of the 50 is BUILT, once: one completion row per kit in the
//! orchestrator's SQLite file (opened after it is stopped), at most one BUILT attempt per kit,
//! and no kit reported BUILT by two builds (a build is a (cell, epoch, time) of a BUILT report on
//! `cells/*/kits`; the same report put again is one build). Every restarted service rejoined:
//! the orchestrator lists three cells alive, kb-store answers `skill list`, and no process died
//! by itself. One line gives the figures:
//!
//! `chaos: seed S, kills N (kb a, orchestrator b, agent c, sim d), partitions P, kits 50, built
//! 50, duplicates 0, lost 0, wall T s`
//!
//! The seed is printed first; `KITFLEET_CHAOS_SEED=S` replays a run's schedule (the fleet's own
//! timing still differs).

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use common::{DESIGN, Fleet, nist_file, path, phase};
use orchestrator::attempt::Outcome;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use wire::msg::{self, KitPhase};

/// Kits ordered, in [`ORDERS`] orders.
const KITS: u32 = 50;
/// Orders the kits come in, submitted one after another while the chaos runs.
const ORDERS: u32 = 5;
/// How long services are killed and cells partitioned at most; then the fleet finishes in peace.
const CHAOS_FOR: Duration = Duration::from_secs(100);
/// How long the fleet may take to end every kit once the chaos stops.
const SETTLE_FOR: Duration = Duration::from_secs(240);
/// The time scale of every sim.
const TIME_SCALE: &str = "100";

/// What kind of service a kill hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Kb,
    Orchestrator,
    Agent,
    Sim,
}

impl Kind {
    const ALL: [Kind; 4] = [Kind::Kb, Kind::Orchestrator, Kind::Agent, Kind::Sim];

    fn label(self) -> &'static str {
        match self {
            Kind::Kb => "kb",
            Kind::Orchestrator => "orchestrator",
            Kind::Agent => "agent",
            Kind::Sim => "sim",
        }
    }
}

/// A killable process: how to start it again exactly as before.
struct Service {
    base: String,
    kind: Kind,
    wrapper: Vec<String>,
    args: Vec<String>,
    /// Starts so far; each start logs to its own file (`<base>.<n>.log` after the first).
    generation: u32,
    /// An agent whose sim was killed since it started: it reports its cell FAULTED (its
    /// controller went away mid-command) and exits, as designed; a supervisor restarts it.
    sim_lost: bool,
}

impl Service {
    fn name(&self) -> String {
        match self.generation {
            0 => self.base.clone(),
            n => format!("{}.{n}", self.base),
        }
    }
}

/// One cell cut off by a network namespace; removed (with its veth pair) when dropped.
struct CellNet {
    ns: String,
    host_veth: String,
    /// The host end's address, where the router listens for the namespace.
    host_addr: String,
}

/// Run `ip ARGS`; its stderr when it fails.
fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("running ip: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    Err(format!(
        "ip {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr).trim()
    ))
}

impl CellNet {
    /// A namespace `kf-chaos-<pid>` with loopback up, joined to the host by a veth pair on
    /// 10.213.<pid % 256>.0/30.
    fn create() -> Result<CellNet, String> {
        sweep_stale_namespaces();
        let pid = std::process::id();
        let inner_veth = format!("kfc{pid}n");
        let net = CellNet {
            ns: format!("kf-chaos-{pid}"),
            host_veth: format!("kfc{pid}h"),
            host_addr: format!("10.213.{}.1", pid % 256),
        };
        ip(&["netns", "add", &net.ns])?;
        // From here on a failure drops `net`, which removes whatever was made.
        let veth = ["link", "add", &net.host_veth, "type", "veth"];
        ip(&[&veth[..], &["peer", "name", &inner_veth]].concat())?;
        ip(&["link", "set", &inner_veth, "netns", &net.ns])?;
        ip(&[
            "addr",
            "add",
            &format!("{}/30", net.host_addr),
            "dev",
            &net.host_veth,
        ])?;
        ip(&["link", "set", &net.host_veth, "up"])?;
        let inner_addr = format!("10.213.{}.2/30", pid % 256);
        net.inside(&["addr", "add", &inner_addr, "dev", &inner_veth])?;
        net.inside(&["link", "set", &inner_veth, "up"])?;
        net.inside(&["link", "set", "lo", "up"])?;
        Ok(net)
    }

    fn inside(&self, args: &[&str]) -> Result<(), String> {
        ip(&[&["netns", "exec", &self.ns, "ip"][..], args].concat())
    }

    /// The command prefix that runs a process inside the namespace (`ip netns exec` execs it,
    /// so the child's pid is the process's own and SIGKILL reaches it).
    fn wrapper(&self) -> Vec<String> {
        ["ip", "netns", "exec", &self.ns].map(String::from).to_vec()
    }

    /// Cut the cell off (`up` false) or heal it.
    fn set_up(&self, up: bool) {
        let state = if up { "up" } else { "down" };
        ip(&["link", "set", &self.host_veth, state]).unwrap_or_else(|e| panic!("{e}"));
    }
}

impl Drop for CellNet {
    fn drop(&mut self) {
        // Deleting one end of a veth pair deletes both.
        let _ = ip(&["link", "del", &self.host_veth]);
        let _ = ip(&["netns", "del", &self.ns]);
    }
}

/// Remove namespaces of earlier runs that were themselves SIGKILLed (their guard never ran).
fn sweep_stale_namespaces() {
    let Ok(out) = Command::new("ip").args(["netns", "list"]).output() else {
        return;
    };
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let name = line.split_whitespace().next().unwrap_or_default();
        let Some(pid) = name.strip_prefix("kf-chaos-") else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = ip(&["link", "del", &format!("kfc{pid}h")]);
            let _ = ip(&["netns", "del", name]);
        }
    }
}

/// What the soak did and found.
#[derive(Default)]
struct Figures {
    kills: BTreeMap<Kind, u32>,
    partitions: u32,
    /// Why there were none, when the namespace could not be made.
    no_partitions: Option<String>,
    /// Services that ended without being killed, with how.
    died: Vec<String>,
    /// Agents that stopped FAULTED after their sim was killed, restarted by the test.
    faulted: u32,
}

/// The fleet and its killable services. `fleet` is declared before `net` so that its
/// processes are killed before the namespace goes.
struct Chaos {
    fleet: Fleet,
    services: Vec<Service>,
    net: Option<CellNet>,
}

impl Chaos {
    /// Router, kb-store, orchestrator and `cells` cells (the last inside `net`, when there is
    /// one); started once the orchestrator lists all three alive.
    async fn start(cells: usize, net: Option<CellNet>) -> Chaos {
        let via_net = net.as_ref().map(|n| format!("tcp/{}:0", n.host_addr));
        let fleet = Fleet::start_bare_router(via_net.as_slice()).await;
        // The port the system gave the router on the namespace's side.
        let via_net = net.as_ref().map(|n| {
            let prefix = format!("tcp/{}:", n.host_addr);
            fleet
                .router_locators
                .iter()
                .find(|l| l.starts_with(&prefix))
                .unwrap_or_else(|| panic!("the router listens on no {prefix}"))
                .clone()
        });
        let mut chaos = Chaos {
            fleet,
            services: Vec::new(),
            net,
        };
        let kb = chaos.fleet.kb_client_args();
        chaos.add(Kind::Kb, "kb", Vec::new(), kb);
        let orchestrator = chaos.fleet.orchestrator_client_args();
        chaos.add(Kind::Orchestrator, "orchestrator", Vec::new(), orchestrator);
        for i in 1..=cells {
            let inside = chaos.net.as_ref().filter(|_| i == cells);
            let (wrapper, flags) = match (inside, &via_net) {
                (Some(n), Some(endpoint)) => (n.wrapper(), chaos.client_flags(endpoint)),
                _ => (Vec::new(), chaos.fleet.flags()),
            };
            chaos.add_cell(i, wrapper, flags).await;
        }
        chaos.fleet.wait_for_cells(cells).await;
        chaos
    }

    /// The fleet flags of a client that reaches the router at `endpoint`.
    fn client_flags(&self, endpoint: &str) -> Vec<String> {
        let name = &self.fleet.name;
        ["--fleet", name, "--mode", "client", "--connect", endpoint]
            .map(String::from)
            .to_vec()
    }

    /// Sim `i` and its agent `cell-<i>` on NIST's Init1, the agent's world model in
    /// `cell-<i>.sqlite`. The sim's first start takes a port the system picks; its restarts
    /// take that same port, which its agent keeps connecting to.
    async fn add_cell(&mut self, i: usize, wrapper: Vec<String>, flags: Vec<String>) {
        let init = path(&nist_file("kittingInstancesInit1.xml"));
        let goal = path(&nist_file("kittingInstancesGoal1.xml"));
        let cell = format!("cell-{i}");
        let sim_name = format!("sim-{i}");
        let mut sim = common::sim_args(&cell, &init, "0", TIME_SCALE);
        sim.extend(flags.iter().cloned());
        self.add(Kind::Sim, &sim_name, wrapper.clone(), sim);
        let crcl = self.fleet.crcl_address(&sim_name).await;
        let port = crcl.rsplit(':').next().unwrap_or_default().to_string();
        let service = self.services.last_mut().expect("the sim was just added");
        service.args = common::sim_args(&cell, &init, &port, TIME_SCALE);
        service.args.extend(flags.iter().cloned());
        let db = self.fleet.db(&format!("{cell}.sqlite"));
        let mut agent = common::agent_args(&init, &goal, &crcl, &cell);
        agent.extend(["--db".to_string(), db]);
        agent.extend(flags);
        self.add(Kind::Agent, &cell, wrapper, agent);
    }

    /// Start a service and keep how to start it again.
    fn add(&mut self, kind: Kind, base: &str, wrapper: Vec<String>, args: Vec<String>) {
        let service = Service {
            base: base.to_string(),
            kind,
            wrapper,
            args,
            generation: 0,
            sim_lost: false,
        };
        self.fleet
            .spawn_wrapped(&service.name(), &service.wrapper, &service.args);
        self.services.push(service);
    }

    /// SIGKILL service `i`, wait `pause`, start it again with the same arguments.
    async fn kill_and_restart(&mut self, i: usize, pause: Duration) {
        let name = self.services[i].name();
        self.fleet.kill(&name);
        if self.services[i].kind == Kind::Sim {
            let agent = self.services[i].base.replace("sim-", "cell-");
            for s in self.services.iter_mut().filter(|s| s.base == agent) {
                s.sim_lost = true;
            }
        }
        tokio::time::sleep(pause).await;
        self.restart(i);
    }

    fn restart(&mut self, i: usize) {
        let service = &mut self.services[i];
        service.generation += 1;
        service.sim_lost = false;
        let name = service.name();
        self.fleet
            .spawn_wrapped(&name, &service.wrapper, &service.args);
    }

    /// Services that ended by themselves since the last look: noted, and started again as a
    /// supervisor would, so that one death does not hide what else goes wrong.
    fn reap(&mut self, figures: &mut Figures) {
        for i in 0..self.services.len() {
            let name = self.services[i].name();
            let Some(status) = self.fleet.exited(&name) else {
                continue;
            };
            if self.services[i].sim_lost {
                eprintln!("chaos: {name} stopped, its controller gone ({status}); restarted");
                figures.faulted += 1;
            } else {
                eprintln!("chaos: {name} ended by itself ({status})");
                figures.died.push(format!("{name}: {status}"));
            }
            self.restart(i);
        }
    }

    /// Kill a random service every 2-5 s, and now and then partition the netted cell for
    /// 4-16 s, for [`CHAOS_FOR`] or until every kit has ended.
    async fn run(&mut self, rng: &mut StdRng, figures: &mut Figures) {
        let start = Instant::now();
        let mut heal_at: Option<(Instant, Instant)> = None;
        while start.elapsed() < CHAOS_FOR && !self.all_ended().await {
            tokio::time::sleep(Duration::from_millis(rng.random_range(2_000..5_000))).await;
            self.reap(figures);
            if let (Some(net), Some((from, at))) = (&self.net, heal_at)
                && Instant::now() >= at
            {
                net.set_up(true);
                eprintln!(
                    "chaos: cell-3 healed after {:.1} s",
                    from.elapsed().as_secs_f64()
                );
                heal_at = None;
            }
            if let Some(net) = &self.net
                && heal_at.is_none()
                && rng.random_bool(0.25)
            {
                let secs = rng.random_range(4..=16);
                net.set_up(false);
                figures.partitions += 1;
                eprintln!("chaos: cell-3 partitioned for ~{secs} s");
                let now = Instant::now();
                heal_at = Some((now, now + Duration::from_secs(secs)));
                continue;
            }
            let i = rng.random_range(0..self.services.len());
            let pause = Duration::from_millis(rng.random_range(300..2_000));
            eprintln!(
                "chaos: t={:.0} s kill {} (back in {} ms)",
                start.elapsed().as_secs_f64(),
                self.services[i].name(),
                pause.as_millis()
            );
            *figures.kills.entry(self.services[i].kind).or_default() += 1;
            self.kill_and_restart(i, pause).await;
        }
        if let Some(net) = &self.net {
            net.set_up(true);
        }
    }

    /// Whether the orchestrator answers and lists [`KITS`] kits, every one settled.
    async fn all_ended(&self) -> bool {
        self.fleet.kits().await.is_some_and(|ks| {
            ks.len() == KITS as usize && ks.iter().all(|k| SETTLED.contains(&phase(k)))
        })
    }
}

/// Kits that no longer change in a healed fleet: built or failed. A blocked kit is not one:
/// in the soak it waits for a killed or partitioned cell (or one restocking), and the fleet
/// places it again once the cell is back; judging it lost then failed one run.
const SETTLED: [KitPhase; 2] = [KitPhase::Built, KitPhase::Failed];

/// The kits once all `n` have settled, or as they are when `timeout` runs out (the verdict
/// then names those that did not).
async fn settled(fleet: &Fleet, n: usize, timeout: Duration) -> Vec<msg::KitState> {
    let deadline = Instant::now() + timeout;
    let mut last = Vec::new();
    loop {
        if let Some(ks) = fleet.kits().await {
            if ks.len() == n && ks.iter().all(|k| SETTLED.contains(&phase(k))) {
                return ks;
            }
            last = ks;
        }
        if Instant::now() >= deadline {
            return last;
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
}

/// Submits the orders one after another, each retried under its own request id until taken
/// (the orchestrator may be down, or not yet know a cell), so that none is made twice.
struct Submitter {
    dir: PathBuf,
    data: PathBuf,
    endpoint: String,
    flags: Vec<String>,
    fleet: String,
}

impl Submitter {
    fn of(fleet: &Fleet) -> Submitter {
        Submitter {
            dir: fleet.dir.path().to_path_buf(),
            data: fleet.data_dir(),
            endpoint: fleet.endpoint.clone(),
            flags: fleet.flags(),
            fleet: fleet.name.clone(),
        }
    }

    fn command(&self, order: u32) -> Command {
        let mut command = Command::new(common::KITFLEET);
        let count = (KITS / ORDERS).to_string();
        let request = format!("{}-{order}", self.fleet);
        command
            .args(["order", "submit", "--design", DESIGN, "--count", &count])
            .args(["--request-id", &request])
            .args(&self.flags)
            .current_dir(&self.dir)
            .env(wire::config::HOST_ROUTER_ENV, &self.endpoint)
            .env("KITFLEET_DATA", &self.data);
        command
    }

    /// Submit every order, one every few seconds; `taken` counts those accepted.
    async fn submit_all(self, taken: Arc<AtomicU32>) {
        for order in 0..ORDERS {
            loop {
                let mut command = self.command(order);
                let ok = tokio::task::spawn_blocking(move || command.output())
                    .await
                    .ok()
                    .and_then(Result::ok)
                    .is_some_and(|out| out.status.success());
                if ok {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
            taken.fetch_add(1, Ordering::Relaxed);
            tokio::time::sleep(Duration::from_secs(3)).await;
        }
    }
}

/// A kit: its order and index.
type KitKey = (String, u32);
/// One build of a kit: the cell, the epoch it was given, and when it reported BUILT.
type Build = (String, u64, i64);

/// Distinct builds per kit, from the cells' BUILT reports: a build is its (cell, epoch, time);
/// the same final state put again (for a restarted orchestrator) is the same build.
fn builds(reports: &[msg::KitState]) -> BTreeMap<KitKey, BTreeSet<Build>> {
    let mut out: BTreeMap<_, BTreeSet<_>> = BTreeMap::new();
    for k in reports.iter().filter(|k| phase(k) == KitPhase::Built) {
        out.entry((k.order_id.clone(), k.kit_index))
            .or_default()
            .insert((k.cell.clone(), k.epoch, k.updated_at_ms));
    }
    out
}

fn seed() -> u64 {
    match std::env::var("KITFLEET_CHAOS_SEED") {
        Ok(s) => s.parse().expect("KITFLEET_CHAOS_SEED is a number"),
        Err(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(15, |d| d.as_nanos() as u64),
    }
}

/// Every restarted service rejoined: the orchestrator lists three cells alive, kb-store's
/// token is up and it answers `skill list`, and each cell's sim answers its supply queryable.
async fn rejoined(fleet: &Fleet) {
    fleet.wait_for_cells(3).await;
    fleet.wait_for_kb().await;
    fleet.run_ok(&["skill", "list"]);
    for i in 1..=3 {
        let key = fleet.keys.cell_supply(&format!("cell-{i}")).unwrap();
        let ask = msg::encode(&msg::SupplyRequest::default());
        fleet
            .wait_until(&format!("sim-{i}'s supply"), common::WAIT, async || {
                let replies = fleet.session.get(&key).payload(ask.clone()).await.ok()?;
                let reply = replies.recv_async().await.ok()?;
                let bytes = reply.result().ok()?.payload().to_bytes().into_owned();
                let r = msg::decode::<msg::SupplyReply>(&bytes).ok()?;
                r.error.is_empty().then_some(())
            })
            .await;
    }
}

/// What the records say of the 50 kits.
#[derive(Debug, Default)]
struct Verdict {
    built: usize,
    /// Kits that ended otherwise than BUILT.
    lost: Vec<msg::KitState>,
    /// Kits built twice: by two builds on `cells/*/kits`, or with two BUILT attempts in SQL.
    duplicates: BTreeSet<KitKey>,
    /// Completion rows in SQL, and how many distinct kits they name.
    completions: usize,
    completed_kits: usize,
    /// Failed attempts (each kit then built again, elsewhere or later).
    failed_attempts: usize,
}

/// Judge the run from the orchestrator's last listing, the cells' reports, and its SQLite
/// file, read once it is stopped.
async fn judge(chaos: &mut Chaos, end: &[msg::KitState], reports: &[msg::KitState]) -> Verdict {
    let mut verdict = Verdict {
        built: end.iter().filter(|k| phase(k) == KitPhase::Built).count(),
        lost: end
            .iter()
            .filter(|k| phase(k) != KitPhase::Built)
            .cloned()
            .collect(),
        ..Verdict::default()
    };
    for (kit, b) in builds(reports) {
        if b.len() > 1 {
            verdict.duplicates.insert(kit);
        }
    }
    let orchestrator = chaos.services[1].name();
    chaos.fleet.kill(&orchestrator);
    let url = format!("sqlite://{}", chaos.fleet.orders_db().display());
    let store = orchestrator::store::Store::open(&url).await.unwrap();
    let done = store.completions().await.unwrap();
    verdict.completions = done.len();
    verdict.completed_kits = done.iter().map(|c| c.kit).collect::<BTreeSet<_>>().len();
    let mut built_attempts: BTreeMap<KitKey, u32> = BTreeMap::new();
    for (kit, a) in store.attempts().await.unwrap() {
        match a.outcome {
            Outcome::Built => {
                *built_attempts
                    .entry((kit.order.to_string(), kit.index))
                    .or_default() += 1;
            }
            Outcome::Failed => verdict.failed_attempts += 1,
        }
    }
    let twice = built_attempts.into_iter().filter(|(_, n)| *n > 1);
    verdict.duplicates.extend(twice.map(|(kit, _)| kit));
    verdict
}

/// The one line of figures.
fn figures_line(seed: u64, figures: &Figures, verdict: &Verdict, wall: Duration) -> String {
    let kills: Vec<String> = Kind::ALL
        .iter()
        .map(|k| format!("{} {}", k.label(), figures.kills.get(k).unwrap_or(&0)))
        .collect();
    let total: u32 = figures.kills.values().sum();
    let not_permitted = figures
        .no_partitions
        .as_ref()
        .map(|why| format!(" (not permitted: {why})"))
        .unwrap_or_default();
    format!(
        "chaos: seed {seed}, kills {total} ({}), agents stopped by their sim's kill {}, \
         partitions {}{not_permitted}, kits {KITS}, built {}, failed attempts built again {}, \
         duplicates {}, lost {}, wall {:.0} s",
        kills.join(", "),
        figures.faulted,
        figures.partitions,
        verdict.built,
        verdict.failed_attempts,
        verdict.duplicates.len(),
        verdict.lost.len(),
        wall.as_secs_f64()
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_kits_survive_killed_services_and_a_partitioned_cell() {
    let wall = Instant::now();
    let seed = seed();
    eprintln!("chaos: seed {seed} (KITFLEET_CHAOS_SEED={seed} replays the schedule)");
    let mut rng = StdRng::seed_from_u64(seed);
    let mut figures = Figures::default();
    let net = CellNet::create()
        .map_err(|why| {
            eprintln!("chaos: partitions: 0 (not permitted: {why})");
            figures.no_partitions = Some(why);
        })
        .ok();
    let mut chaos = Chaos::start(3, net).await;
    let reports = chaos
        .fleet
        .collect::<msg::KitState>(chaos.fleet.keys.cells_kits())
        .await;
    let taken = Arc::new(AtomicU32::new(0));
    let submitting = tokio::spawn(Submitter::of(&chaos.fleet).submit_all(Arc::clone(&taken)));

    chaos.run(&mut rng, &mut figures).await;
    chaos.reap(&mut figures);
    let fleet = &chaos.fleet;
    fleet
        .wait_until("every order taken", SETTLE_FOR, async || {
            (taken.load(Ordering::Relaxed) == ORDERS).then_some(())
        })
        .await;
    submitting.await.unwrap();
    let end = settled(fleet, KITS as usize, SETTLE_FOR).await;
    rejoined(fleet).await;
    // The cells' BUILT reports can trail the orchestrator's view by a moment.
    let built = end.iter().filter(|k| phase(k) == KitPhase::Built).count();
    fleet
        .wait_until(
            "a BUILT report of every built kit",
            common::WAIT,
            async || (builds(&reports.lock().unwrap()).len() >= built).then_some(()),
        )
        .await;
    let seen = reports.lock().unwrap().clone();
    chaos.reap(&mut figures);
    let verdict = judge(&mut chaos, &end, &seen).await;

    eprintln!("{}", figures_line(seed, &figures, &verdict, wall.elapsed()));
    if !verdict.lost.is_empty() || !verdict.duplicates.is_empty() || !figures.died.is_empty() {
        chaos.fleet.dump();
    }
    assert!(
        verdict.lost.is_empty(),
        "kits not built: {:?}",
        verdict.lost
    );
    assert!(
        verdict.duplicates.is_empty(),
        "kits built twice: {verdict:?}"
    );
    assert_eq!(verdict.completions, KITS as usize, "one completion per kit");
    assert_eq!(
        verdict.completed_kits, KITS as usize,
        "no kit completed twice"
    );
    assert!(
        figures.died.is_empty(),
        "died by themselves: {:?}",
        figures.died
    );
    assert!(!figures.kills.is_empty(), "the chaos killed nothing");
    if figures.no_partitions.is_none() {
        assert!(figures.partitions > 0, "the chaos partitioned nothing");
    }
}

/// A service started while its router is away (restarted during an outage, as the soak's
/// partitioned cell is) says so, waits, and joins once the router is back, instead of exiting.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_service_started_while_its_router_is_down_joins_once_it_is_back() {
    let mut fleet = Fleet::start_bare_router(&[]).await;
    fleet.kill("router");
    fleet.start_orchestrator("orchestrator");
    let log = fleet.dir.path().join("orchestrator.log");
    fleet
        .wait_until(
            "the orchestrator to say it retries",
            common::WAIT,
            async || {
                let text = std::fs::read_to_string(&log).unwrap_or_default();
                text.contains("retrying every").then_some(())
            },
        )
        .await;
    assert!(
        fleet.exited("orchestrator").is_none(),
        "the orchestrator waits for its router"
    );
    let router: Vec<String> = [
        "router",
        "--fleet",
        &fleet.name,
        "--mode",
        "router",
        "--listen",
        &fleet.endpoint,
    ]
    .map(String::from)
    .to_vec();
    fleet.spawn_wrapped("router.1", &[], &router);
    let alive = fleet.keys.alive_orchestrator();
    fleet
        .wait_until("the orchestrator's token", common::WAIT, async || {
            let replies = fleet.session.liveliness().get(&alive).await.ok()?;
            replies.recv_async().await.ok().map(drop)
        })
        .await;
}

/// An agent SIGKILLed mid-kit leaves its half-built kit in the cell (the sim keeps running).
/// Started again on its same world-model file, it clears the cell before taking a kit, so the
/// kit it is given again is built at the first try instead of failing on the tray left on the
/// work table.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_agent_killed_mid_kit_clears_its_cell_when_it_starts_again() {
    let mut chaos = Chaos::start(1, None).await;
    let events = chaos
        .fleet
        .collect::<msg::BuildKitEvent>(chaos.fleet.keys.cell_events("cell-1").unwrap())
        .await;
    chaos.fleet.submit_accepted(2).await;
    // Killed once the kit tray is on the work table and parts are going into it.
    chaos
        .fleet
        .wait_until("cell-1 half way through a kit", SETTLE_FOR, async || {
            let events = events.lock().unwrap();
            events
                .iter()
                .any(|e| e.action.starts_with("place-part"))
                .then_some(())
        })
        .await;
    let agent = chaos.services.iter().position(|s| s.kind == Kind::Agent);
    chaos
        .kill_and_restart(agent.unwrap(), Duration::from_millis(300))
        .await;
    let end = chaos.fleet.all_ended(2, SETTLE_FOR).await;
    for k in &end {
        assert_eq!(phase(k), KitPhase::Built, "{k:?}");
        let failed = k
            .attempts
            .iter()
            .filter(|a| a.outcome != KitPhase::Built as i32);
        assert_eq!(failed.count(), 0, "built at the first try: {k:?}");
    }
    let log = std::fs::read_to_string(chaos.fleet.dir.path().join("cell-1.1.log")).unwrap();
    assert!(log.contains("left a kit unfinished"), "{log}");
}
