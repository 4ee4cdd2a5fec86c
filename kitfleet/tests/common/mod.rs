//! A fleet of real `kitfleet` processes on loopback: kb-store (or the orchestrator) as the
//! Zenoh router, the other of the two, and sim-cells with their agents, every process a client
//! of the router. Children are killed when the [`Fleet`] drops, however the test ends.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[allow(unused_imports)] // each test binary uses some of them
pub use test_peers::wait::{WAIT, within};
use wire::msg::{self, KitPhase};

/// What a listening `kitfleet` service says at start-up, before its endpoints.
pub const LISTENING: &str = wire::session::LISTENING_LINE;
/// What `kitfleet sim serve` says at start-up, before its CRCL address.
pub const SERVING_CRCL: &str = sim_cell::net::crcl::SERVING_LINE;

pub use wire::session::loopback_endpoint_in as loopback_in;

/// `sim serve` of `workstation` for `cell` on CRCL port `port`, without fleet flags.
pub fn sim_args(cell: &str, workstation: &str, port: &str, time_scale: &str) -> Vec<String> {
    [
        "sim",
        "serve",
        "--workstation",
        workstation,
        "--port",
        port,
        "--time-scale",
        time_scale,
        "--cell",
        cell,
    ]
    .map(String::from)
    .to_vec()
}

/// The binary under test.
pub const KITFLEET: &str = env!("CARGO_BIN_EXE_kitfleet");
/// The kit every test orders.
pub const DESIGN: &str = "kit_design_a2b1c1";

/// A NIST workstation instance file.
pub fn nist_file(name: &str) -> PathBuf {
    test_peers::nist(&format!("xml/kittingWorkstation/xmlInstanceFiles/{name}"))
}

/// The running processes, their logs, and a client session on their router.
pub struct Fleet {
    children: Vec<(String, Child)>,
    /// Where logs and databases go.
    pub dir: tempfile::TempDir,
    /// The router's loopback endpoint (`tcp/127.0.0.1:0` until [`Fleet::attach`] reads the
    /// port the router got, unless [`Fleet::flagless`]).
    pub endpoint: String,
    /// Every endpoint the router listens on, as it said at start-up (after
    /// [`Fleet::attach`]).
    pub router_locators: Vec<String>,
    /// The fleet's name (unique per test).
    pub name: String,
    /// The fleet's keys.
    pub keys: wire::FleetKeys,
    /// A client session of the test's own.
    pub session: zenoh::Session,
    /// Processes get no endpoint flag and find the router through the host default
    /// (`$KITFLEET_ROUTER`, set to [`Fleet::endpoint`], the path that picks tcp/localhost:7447).
    pub flagless: bool,
    /// The fleet's keys directory (`kitfleet keys init`) when it runs secured: every process
    /// gets `--keys` and its own identity, and the test's session is `operator/admin`.
    pub secured: Option<PathBuf>,
}

impl Drop for Fleet {
    fn drop(&mut self) {
        for (_, child) in &mut self.children {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Which process is the fleet's Zenoh router (the one process the fleet cannot lose).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Router {
    /// kb-store routes; its store has no goals, so every cell plans for itself.
    KbStore,
    /// The orchestrator routes; kb-store is a client serving plans for NIST's Goal1 designs,
    /// so it can be killed and restarted under the fleet.
    Orchestrator,
}

impl Fleet {
    /// kb-store (the router), the orchestrator and `cells` sims with their agents.
    pub async fn start(cells: usize, time_scale: &str) -> Fleet {
        Self::start_with(cells, time_scale, Router::KbStore).await
    }

    /// kb-store, the orchestrator and `cells` sims with their agents, `router` routing.
    pub async fn start_with(cells: usize, time_scale: &str, router: Router) -> Fleet {
        Self::start_on(cells, time_scale, router, Secure::No).await
    }

    /// As a user on one host starts it: kb-store the router, every process without endpoint
    /// flags, each cell's world model in the default data directory.
    pub async fn start_flagless(cells: usize, time_scale: &str) -> Fleet {
        Self::start_on(cells, time_scale, Router::KbStore, Secure::Flagless).await
    }

    /// As [`Fleet::start`], secured: `kitfleet keys init` first, then every process on mutual
    /// TLS as its own identity, the router enforcing the fleet's policy.
    pub async fn start_secured(cells: usize, time_scale: &str) -> Fleet {
        Self::start_on(cells, time_scale, Router::KbStore, Secure::Yes).await
    }

    async fn start_on(cells: usize, time_scale: &str, router: Router, how: Secure) -> Fleet {
        let mut fleet = Fleet::empty("procs", how == Secure::Flagless).await;
        if how == Secure::Yes {
            fleet.init_keys(cells);
        }
        match router {
            Router::KbStore => {
                let args = fleet.kb_router_args();
                fleet.spawn_owned("kb", args);
            }
            Router::Orchestrator => {
                let mut args = fleet.orchestrator_args();
                args.extend(fleet.router_flags());
                fleet.spawn_owned("orchestrator", args);
            }
        }
        // Clients that find no router at start give up, so the router goes first.
        fleet
            .attach(match router {
                Router::KbStore => "kb",
                Router::Orchestrator => "orchestrator",
            })
            .await;
        match router {
            Router::KbStore => fleet.start_orchestrator("orchestrator"),
            Router::Orchestrator => fleet.start_kb("kb"),
        }
        for i in 1..=cells {
            fleet.start_cell(i, time_scale).await;
        }
        // Kits ordered before a cell has joined all go to the others, and a test about that
        // cell then waits for ever: the fleet is started when the orchestrator knows every cell.
        fleet.wait_for_cells(cells).await;
        fleet
    }

    /// Wait until the orchestrator lists `n` live cells (each joined and reported its stock).
    pub async fn wait_for_cells(&self, n: usize) {
        self.wait_until(
            "every cell known to the orchestrator",
            Duration::from_secs(120),
            async || {
                let listing =
                    orchestrator::client::cells(&self.session, &self.keys, Duration::from_secs(2))
                        .await
                        .ok()?;
                (listing.cells.iter().filter(|c| c.alive).count() >= n).then_some(())
            },
        )
        .await
    }

    /// A fleet with a name of its own and no process yet; its router is to listen on a
    /// loopback port the system picks (a free one chosen now when [`Fleet::flagless`]: the
    /// host default is read from the environment before the router starts), and its session
    /// is isolated until [`Fleet::attach`].
    async fn empty(prefix: &str, flagless: bool) -> Fleet {
        static FLEETS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = FLEETS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let name = format!("{prefix}{}n{n}", std::process::id());
        let port = if flagless { test_peers::free_port() } else { 0 };
        Fleet {
            children: Vec::new(),
            dir: tempfile::tempdir().unwrap(),
            endpoint: wire::config::loopback_endpoint(port),
            router_locators: Vec::new(),
            keys: wire::FleetKeys::new(&name).unwrap(),
            name,
            // An isolated peer (no endpoints, no scouting), replaced once the router is up.
            session: zenoh::open(wire::config::loopback(None, &[]).unwrap())
                .await
                .unwrap(),
            flagless,
            secured: None,
        }
    }

    /// The router's flags: `--fleet F --mode router --listen E`, or only `--fleet F` when
    /// [`Fleet::flagless`] (the host default makes it the router).
    fn router_flags(&self) -> Vec<String> {
        if self.flagless {
            return vec!["--fleet".into(), self.name.clone()];
        }
        let mut flags: Vec<String> = [
            "--fleet",
            &self.name,
            "--mode",
            "router",
            "--listen",
            &self.endpoint,
        ]
        .map(String::from)
        .to_vec();
        flags.extend(self.keys_flag());
        flags
    }

    /// `--keys DIR` when the fleet is secured.
    fn keys_flag(&self) -> Vec<String> {
        match &self.secured {
            Some(dir) => vec!["--keys".into(), path(dir)],
            None => Vec::new(),
        }
    }

    /// Wait until kb-store's liveliness token is on the fleet.
    pub async fn wait_for_kb(&self) {
        let alive = self.keys.alive_kb();
        self.wait_until("kb-store's token", Duration::from_secs(60), async || {
            let replies = self.session.liveliness().get(&alive).await.ok()?;
            replies.recv_async().await.ok().map(drop)
        })
        .await;
    }

    /// Wait for process `router` to listen, read back its endpoints, then make the test's
    /// session its client.
    async fn attach(&mut self, router: &str) {
        if self.flagless {
            let port = self
                .endpoint
                .rsplit(':')
                .next()
                .and_then(|p| p.parse().ok())
                .expect("a loopback endpoint has a port");
            self.wait_for_port("the router", port).await;
        } else {
            let said = self.logged(router, LISTENING).await;
            self.router_locators = said.split(", ").map(str::to_string).collect();
            self.endpoint = loopback_in(&said)
                .unwrap_or_else(|| panic!("{router} listens on no loopback endpoint: {said}"));
        }
        let me = self.secured.as_ref().map(|_| "operator/admin");
        self.session = zenoh::open(self.client_config(me)).await.unwrap();
    }

    /// A client config for the router; on a secured fleet, mutual TLS as `identity` (which
    /// must then be given).
    pub fn client_config(&self, identity: Option<&str>) -> zenoh::Config {
        let mut config = wire::ZenohArgs {
            mode: Some(wire::Mode::Client),
            connect: vec![self.endpoint.clone()],
            ..Default::default()
        }
        .to_config()
        .unwrap();
        if let (Some(dir), Some(who)) = (&self.secured, identity) {
            let dir = trust::KeysDir::new(dir);
            let tls = dir.tls(&who.parse().unwrap()).unwrap();
            wire::tls::secure(&mut config, &tls, None).unwrap();
        }
        config
    }

    /// `kitfleet keys init` for this fleet and cells `cell-1..=cells`, in `<dir>/keys`.
    fn init_keys(&mut self, cells: usize) {
        let dir = self.dir.path().join("keys");
        let names: Vec<String> = (1..=cells).map(|i| format!("cell-{i}")).collect();
        let out = Command::new(KITFLEET)
            .args(["keys", "init", &path(&dir), "--fleet", &self.name])
            .args(["--cells", &names.join(",")])
            .output()
            .unwrap();
        assert!(out.status.success(), "keys init: {}", text(&out));
        self.secured = Some(dir);
    }

    /// A SQLite URL in the fleet's directory.
    pub fn db(&self, file: &str) -> String {
        format!("sqlite://{}", self.dir.path().join(file).display())
    }

    /// The orchestrator's SQLite file.
    pub fn orders_db(&self) -> PathBuf {
        self.dir.path().join("orders.sqlite")
    }

    /// `--fleet F --mode client --connect E` (only `--fleet F` when [`Fleet::flagless`]).
    pub fn flags(&self) -> Vec<String> {
        if self.flagless {
            return vec!["--fleet".into(), self.name.clone()];
        }
        let mut flags: Vec<String> = [
            "--fleet",
            &self.name,
            "--mode",
            "client",
            "--connect",
            &self.endpoint,
        ]
        .map(String::from)
        .to_vec();
        flags.extend(self.keys_flag());
        flags
    }

    /// Start (or restart) the orchestrator, a client of the router, as `name`.
    pub fn start_orchestrator(&mut self, name: &str) {
        let args = self.orchestrator_client_args();
        self.spawn_owned(name, args);
    }

    /// What [`Fleet::start_orchestrator`] runs: `orchestrator serve ...` and the client flags.
    pub fn orchestrator_client_args(&self) -> Vec<String> {
        let mut args = self.orchestrator_args();
        args.extend(self.flags());
        args
    }

    /// `orchestrator serve` on the fleet's orders database, without Zenoh flags.
    fn orchestrator_args(&self) -> Vec<String> {
        let goal = path(&nist_file("kittingInstancesGoal1.xml"));
        vec![
            "orchestrator".to_string(),
            "serve".into(),
            "--db".into(),
            path(&self.orders_db()),
            "--designs".into(),
            goal,
            "--redispatch-ms".into(),
            "300".into(),
        ]
    }

    /// Start (or restart, on the same database) kb-store as a client of the router, as
    /// `name`, with NIST's Goal1 workstation registered so that it serves plans.
    pub fn start_kb(&mut self, name: &str) {
        let args = self.kb_client_args();
        self.spawn_owned(name, args);
    }

    /// What [`Fleet::start_kb`] runs: `kb serve ...` and the client flags (the goals folder
    /// made first).
    pub fn kb_client_args(&self) -> Vec<String> {
        let goals = self.dir.path().join("goals");
        std::fs::create_dir_all(&goals).unwrap();
        std::fs::copy(
            nist_file("kittingInstancesGoal1.xml"),
            goals.join("kittingInstancesGoal1.xml"),
        )
        .unwrap();
        let mut args: Vec<String> = ["kb", "serve", "--db", &self.db("kb.sqlite")]
            .map(String::from)
            .to_vec();
        args.extend(["--ontology".to_string(), path(&goals)]);
        args.extend(self.flags());
        args
    }

    async fn start_cell(&mut self, i: usize, time_scale: &str) {
        let (init, goal) = (
            path(&nist_file("kittingInstancesInit1.xml")),
            path(&nist_file("kittingInstancesGoal1.xml")),
        );
        let cell = format!("cell-{i}");
        let crcl = self
            .start_sim(&format!("sim-{i}"), &cell, &init, time_scale)
            .await;
        let mut agent = agent_args(&init, &goal, &crcl, &cell);
        if !self.flagless {
            agent.extend(["--db".into(), self.db(&format!("{cell}.sqlite"))]);
        }
        agent.extend(self.flags());
        self.spawn_owned(&cell, agent);
    }

    /// Start `kitfleet sim serve` of `workstation` as process `name`, for `cell`, with its
    /// CRCL server on a loopback port the system picks; the `HOST:PORT` it got.
    pub async fn start_sim(
        &mut self,
        name: &str,
        cell: &str,
        workstation: &str,
        time_scale: &str,
    ) -> String {
        let mut sim = sim_args(cell, workstation, "0", time_scale);
        sim.extend(self.flags());
        self.spawn_owned(name, sim);
        self.crcl_address(name).await
    }

    /// The `HOST:PORT` sim process `name` serves CRCL on, once it says so.
    pub async fn crcl_address(&self, name: &str) -> String {
        let said = self.logged(name, SERVING_CRCL).await;
        said.split(',').next().unwrap_or_default().to_string()
    }

    /// The rest of the first whole line of process `name`'s log that contains `marker`, after
    /// it; waited for.
    pub async fn logged(&self, name: &str, marker: &str) -> String {
        let log = self.dir.path().join(format!("{name}.log"));
        let what = format!("{name} to say {marker:?}");
        self.wait_until(&what, WAIT, async || {
            let text = std::fs::read_to_string(&log).ok()?;
            // A line still being written is not read: stderr takes it in several writes.
            text.split_inclusive('\n')
                .filter(|l| l.ends_with('\n'))
                .find_map(|l| {
                    l.split_once(marker)
                        .map(|(_, rest)| rest.trim().to_string())
                })
        })
        .await
    }

    /// Run `kitfleet ARGS... <fleet flags>` to its end; its stdout, once it exited 0 (the
    /// panic shows both streams otherwise).
    pub fn run_ok(&self, args: &[&str]) -> String {
        let out = self
            .command()
            .args(args)
            .args(self.flags())
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", text(&out));
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn spawn_owned(&mut self, name: &str, args: Vec<String>) {
        self.spawn_wrapped(name, &[], &args);
    }

    /// The data directory the fleet's processes default to (`$KITFLEET_DATA`).
    pub fn data_dir(&self) -> PathBuf {
        self.dir.path().join("data")
    }

    /// `kitfleet` in the fleet's directory, with its host router and data directory.
    pub fn command(&self) -> Command {
        self.command_under(&[])
    }

    /// [`Fleet::command`] run under `wrapper` (`ip netns exec NS`); none runs kitfleet itself.
    fn command_under(&self, wrapper: &[String]) -> Command {
        let mut command = match wrapper.split_first() {
            None => Command::new(KITFLEET),
            Some((program, rest)) => {
                let mut c = Command::new(program);
                c.args(rest).arg(KITFLEET);
                c
            }
        };
        command
            .current_dir(self.dir.path())
            .env(wire::config::HOST_ROUTER_ENV, &self.endpoint)
            .env("KITFLEET_DATA", self.data_dir());
        command
    }

    /// Start `kitfleet ARGS...` as `name`, its output to `name.log`.
    pub fn spawn(&mut self, name: &str, args: &[&str]) {
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        self.spawn_wrapped(name, &[], &args);
    }

    /// Start `kitfleet console` as `name` with `extra` flags on a free port; its URL.
    pub async fn start_console(&mut self, name: &str, extra: &[&str]) -> String {
        let mut args = vec!["console".to_string(), "--http".into(), "127.0.0.1:0".into()];
        args.extend(self.flags());
        args.extend(extra.iter().map(|a| a.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        self.spawn(name, &args);
        let log = self.dir.path().join(format!("{name}.log"));
        self.wait_until("the console's URL", Duration::from_secs(60), async || {
            let text = std::fs::read_to_string(&log).ok()?;
            let url = text
                .split(" at ")
                .nth(1)?
                .lines()
                .next()?
                .trim()
                .to_string();
            url.starts_with("http://").then_some(url)
        })
        .await
    }

    /// SIGKILL a child: no goodbye, no token undeclared.
    pub fn kill(&mut self, name: &str) {
        let (_, child) = self
            .children
            .iter_mut()
            .find(|(n, _)| n == name)
            .expect("a child of that name");
        child.kill().unwrap();
        child.wait().unwrap();
    }

    /// Every log, for a failing test's output.
    pub fn dump(&self) {
        for (name, _) in &self.children {
            let text = std::fs::read_to_string(self.dir.path().join(format!("{name}.log")));
            eprintln!("---- {name} ----\n{}", text.unwrap_or_default());
        }
    }

    /// Poll `probe` until it gives a value; dump the logs and panic after `timeout`.
    pub async fn wait_until<T>(
        &self,
        what: &str,
        timeout: Duration,
        mut probe: impl AsyncFnMut() -> Option<T>,
    ) -> T {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(v) = probe().await {
                return v;
            }
            if Instant::now() > deadline {
                self.dump();
                panic!("timed out waiting for {what}");
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    }

    /// Wait until something accepts TCP connections on loopback `port`.
    pub async fn wait_for_port(&self, what: &str, port: u16) {
        self.wait_until(what, Duration::from_secs(60), async || {
            std::net::TcpStream::connect(("127.0.0.1", port))
                .ok()
                .map(drop)
        })
        .await;
    }

    /// `kitfleet order submit` of `count` kits; true when accepted.
    pub fn submit(&self, count: u32) -> bool {
        let out = self
            .command()
            .args([
                "order",
                "submit",
                "--design",
                DESIGN,
                "--count",
                &count.to_string(),
            ])
            .args(self.flags())
            .output()
            .unwrap();
        out.status.success()
    }

    /// Submit, retrying while no cell has reported yet (the orchestrator refuses until one can
    /// build the design).
    pub async fn submit_accepted(&self, count: u32) {
        self.wait_until(
            "an order to be accepted",
            Duration::from_secs(60),
            async || self.submit(count).then_some(()),
        )
        .await;
    }

    /// Every `M` put on `key` from now on, decoded, in the order they arrive (for as long as
    /// the test runs).
    pub async fn collect<M>(&self, key: String) -> Arc<Mutex<Vec<M>>>
    where
        M: prost::Message + prost::Name + Default + Send + 'static,
    {
        let sub = self.session.declare_subscriber(key).await.unwrap();
        let seen = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&seen);
        tokio::spawn(async move {
            while let Ok(s) = sub.recv_async().await {
                if let Ok(m) = msg::decode::<M>(&s.payload().to_bytes()) {
                    sink.lock().unwrap().push(m);
                }
            }
        });
        seen
    }

    /// Every kit's state, from the orchestrator.
    pub async fn kits(&self) -> Option<Vec<msg::KitState>> {
        let l = orchestrator::client::list(&self.session, &self.keys, None, Duration::from_secs(3))
            .await
            .ok()?;
        Some(l.orders.iter().flat_map(|o| o.kits.clone()).collect())
    }

    /// Wait until there are `n` kits and every one has ended.
    pub async fn all_ended(&self, n: usize, timeout: Duration) -> Vec<msg::KitState> {
        self.wait_until("every kit to end", timeout, async || {
            let ks = self.kits().await?;
            let finals = [KitPhase::Built, KitPhase::Blocked, KitPhase::Failed];
            (ks.len() == n && ks.iter().all(|k| finals.contains(&phase(k)))).then_some(ks)
        })
        .await
    }
}

/// `cell run` of `cell` from `init` towards `goal`, commanding the sim at `crcl`, without
/// `--db` or fleet flags.
pub fn agent_args(init: &str, goal: &str, crcl: &str, cell: &str) -> Vec<String> {
    [
        "cell",
        "run",
        "--workstation",
        init,
        "--goal",
        goal,
        "--crcl",
        crcl,
        "--cell",
        cell,
    ]
    .map(String::from)
    .to_vec()
}

/// How a fleet is started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Secure {
    /// Explicit loopback flags, plain TCP.
    No,
    /// No endpoint flags (the host default), plain TCP.
    Flagless,
    /// Explicit flags, mutual TLS and the fleet's policy.
    Yes,
}

/// Run the real binary off the async runtime's threads (it blocks until the CLI exits).
pub async fn kitfleet(args: Vec<String>) -> Output {
    tokio::task::spawn_blocking(move || {
        Command::new(KITFLEET)
            .args(&args)
            .output()
            .expect("the kitfleet binary runs")
    })
    .await
    .unwrap()
}

/// Both streams of a finished command, for a failing assertion.
pub fn text(out: &Output) -> String {
    format!(
        "--- stdout\n{}--- stderr\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A kit's phase.
pub fn phase(k: &msg::KitState) -> KitPhase {
    KitPhase::try_from(k.phase).unwrap_or(KitPhase::Unspecified)
}

/// A path as a string argument.
pub fn path(p: &Path) -> String {
    p.display().to_string()
}

/// Fleets whose ontology comes from kb-store (`kitfleet ontology push`), for
/// `fleet_ontology.rs`.
impl Fleet {
    /// kb-store as the router on an empty store, and nothing else yet.
    pub async fn start_kb_router() -> Fleet {
        let mut fleet = Fleet::empty("onto", false).await;
        let args = fleet.kb_router_args();
        fleet.spawn_owned("kb", args);
        fleet.attach("kb").await;
        // The router's port opens before kb-store's queryables are declared; its token last.
        fleet.wait_for_kb().await;
        fleet
    }

    /// `kb serve` on the fleet's store as its router.
    fn kb_router_args(&self) -> Vec<String> {
        let mut args: Vec<String> = ["kb", "serve", "--db", &self.db("kb.sqlite")]
            .map(String::from)
            .to_vec();
        args.extend(self.router_flags());
        args
    }

    /// SIGKILL kb-store, the router, and start it again on its store as `name`; wait for its
    /// token.
    pub async fn restart_kb_router(&mut self, name: &str) {
        self.kill("kb");
        let args = self.kb_router_args();
        self.spawn_owned(name, args);
        self.wait_for_kb().await;
    }

    /// `orchestrator serve` with no `--designs`: every design comes from kb-store.
    pub fn start_orchestrator_without_designs(&mut self, name: &str) {
        let mut args: Vec<String> = [
            "orchestrator",
            "serve",
            "--db",
            &path(&self.orders_db()),
            "--redispatch-ms",
            "300",
        ]
        .map(String::from)
        .to_vec();
        args.extend(self.flags());
        self.spawn_owned(name, args);
    }

    /// Sim `i` on NIST's Init1 and its agent `cell-<i>` given only `--cell` and `--crcl`
    /// (and the fleet flags); its world model goes to `$KITFLEET_DATA`, the fleet's directory.
    pub async fn start_cell_from_ontology(&mut self, i: usize, time_scale: &str) {
        let cell = format!("cell-{i}");
        let init = path(&nist_file("kittingInstancesInit1.xml"));
        let crcl = self
            .start_sim(&format!("sim-{i}"), &cell, &init, time_scale)
            .await;
        let mut args: Vec<String> = ["cell", "run", "--cell", &cell, "--crcl", &crcl]
            .map(String::from)
            .to_vec();
        args.extend(self.flags());
        let log = std::fs::File::create(self.dir.path().join(format!("{cell}.log"))).unwrap();
        let child = Command::new(KITFLEET)
            .args(&args)
            .env("KITFLEET_DATA", self.dir.path())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("spawning {cell}: {e}"));
        self.children.push((cell, child));
    }

    /// Run `kitfleet ARGS... <fleet flags>` to its end, whatever its exit code.
    pub async fn run(&self, args: &[&str]) -> Output {
        let mut all: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        all.extend(self.flags());
        kitfleet(all).await
    }

    /// Wait until every kit of the orchestrator is built and verified; there are `n`.
    pub async fn all_built(&self, n: usize) {
        for k in self.all_ended(n, Duration::from_secs(240)).await {
            if phase(&k) != KitPhase::Built || !k.verified {
                self.dump();
                panic!("kit not built and verified: {k:?}");
            }
        }
    }
}

/// Fleets whose router is a bare `kitfleet router` process, and processes started under a
/// wrapper (`ip netns exec NS`), for `fleet_chaos.rs`.
impl Fleet {
    /// `kitfleet router` as process `router`, listening on the fleet's endpoint and on each of
    /// `extra`; nothing else yet.
    pub async fn start_bare_router(extra: &[String]) -> Fleet {
        let mut fleet = Fleet::empty("chaos", false).await;
        let mut args = vec!["router".to_string()];
        args.extend(fleet.router_flags());
        for endpoint in extra {
            args.extend(["--listen".to_string(), endpoint.clone()]);
        }
        fleet.spawn_owned("router", args);
        fleet.attach("router").await;
        fleet
    }

    /// Start `WRAPPER... kitfleet ARGS...` as `name`, its output to `name.log`, with the
    /// environment and directory of [`Fleet::command`]; an empty wrapper runs kitfleet itself.
    pub fn spawn_wrapped(&mut self, name: &str, wrapper: &[String], args: &[String]) {
        let log = std::fs::File::create(self.dir.path().join(format!("{name}.log"))).unwrap();
        let child = self
            .command_under(wrapper)
            .args(args)
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("spawning {name}: {e}"));
        self.children.push((name.to_string(), child));
    }

    /// How child `name` ended, if it has (without waiting): a service that died by itself.
    pub fn exited(&mut self, name: &str) -> Option<std::process::ExitStatus> {
        let (_, child) = self
            .children
            .iter_mut()
            .find(|(n, _)| n == name)
            .expect("a child of that name");
        child.try_wait().ok().flatten()
    }
}
