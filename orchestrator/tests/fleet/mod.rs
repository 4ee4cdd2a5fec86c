//! The orchestrator's fleet harness on real Zenoh (peers on loopback) with real SQL stores:
//! the orchestrator's peer and store ([`Fleet`]) and cells that speak the cell side of the
//! protocol ([`TestCell`]), shared by the service tests.
//!
//! A test cell has a liveliness token, publishes `CellStatus` on `cells/<cell>/status`, takes
//! assignments from `cells/<cell>/orders` and answers them with `KitState` on
//! `cells/<cell>/kits`, and publishes its recent final states again whenever
//! `alive/orchestrator` appears. It is driven by the test step by step ([`TestCell::next`],
//! [`TestCell::report`]) or builds on its own ([`TestCell::auto`]).

#![allow(dead_code)]

use std::collections::HashSet;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use orchestrator::service::{Orchestrator, OrchestratorConfig};
use orchestrator::store::Store;
use orchestrator::{FailurePolicy, KitDesign};
#[allow(unused_imports)] // each test binary uses some of them
pub use test_peers::bus::connector;
#[allow(unused_imports)] // each test binary uses some of them
pub use test_peers::wait::{WAIT, eventually, within};
use tokio::sync::mpsc;
use tokio::task::JoinHandle;
use wire::{FleetKeys, msg};
use zenoh::Session;
use zenoh::liveliness::LivelinessToken;
use zenoh::sample::SampleKind;

pub const ASK: Duration = Duration::from_secs(10);

pub const TRAY: &str = "stock_keeping_unit_kit_tray";
pub const PART_A: &str = "stock_keeping_unit_part_a";
pub const PART_B: &str = "stock_keeping_unit_part_b";
pub const PART_C: &str = "stock_keeping_unit_part_c";
pub const PART_D: &str = "stock_keeping_unit_part_d";

/// NIST's kit_design_a2b1c1 from the Goal1 workstation file.
pub fn a2b1c1() -> KitDesign {
    let file =
        test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesGoal1.xml");
    let designs = KitDesign::from_files(&[file]).unwrap();
    assert_eq!(designs.len(), 1);
    designs.into_iter().next().unwrap()
}

/// a2b1c1 with a part of SKU `part_d` instead of the c part.
pub fn a2b1d1() -> KitDesign {
    let base = a2b1c1();
    KitDesign {
        name: "kit_design_a2b1d1".into(),
        parts: vec![PART_A.into(), PART_A.into(), PART_B.into(), PART_D.into()],
        ..base
    }
}

/// The action names of the shipped skill set: what an agent with it reports.
pub fn shipped_skills() -> Vec<String> {
    let set = ontology::skill::shipped().unwrap();
    set.robot_actions()
        .map(|a| a.action.name.clone())
        .chain(set.vision_actions().map(|a| a.action.name.clone()))
        .collect()
}

/// The orchestrator's peer (listening), the store URL, and the fleet's keys.
pub struct Fleet {
    pub keys: FleetKeys,
    pub session: Session,
    pub endpoint: String,
    pub client: Session,
    pub url: String,
    pub _dir: Option<tempfile::TempDir>,
}

impl Fleet {
    pub async fn sqlite(fleet: &str) -> Fleet {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("orders.sqlite").display());
        Fleet::on(fleet, url, Some(dir)).await
    }

    pub async fn on(fleet: &str, url: String, dir: Option<tempfile::TempDir>) -> Fleet {
        let (session, endpoint) = test_peers::bus::listener().await;
        let client = connector(&endpoint).await;
        Fleet {
            keys: FleetKeys::new(fleet).unwrap(),
            session,
            endpoint,
            client,
            url,
            _dir: dir,
        }
    }

    pub async fn start(&self, designs: Vec<KitDesign>) -> Orchestrator {
        self.start_with(designs, FailurePolicy::default()).await
    }

    /// An orchestrator that retries failed kits and quarantines cells as `failures` says.
    pub async fn start_with(
        &self,
        designs: Vec<KitDesign>,
        failures: FailurePolicy,
    ) -> Orchestrator {
        let store = Store::open(&self.url).await.unwrap();
        let config = OrchestratorConfig {
            redispatch: Duration::from_millis(200),
            failures,
            ..OrchestratorConfig::default()
        };
        Orchestrator::start(&self.session, &self.keys, store, designs, config)
            .await
            .unwrap()
    }

    pub async fn cell(&self, name: &str, stock: &[(&str, u32)]) -> TestCell {
        TestCell::start(&self.endpoint, &self.keys, name, stock).await
    }

    pub async fn submit(&self, design: &str, quantity: u32, priority: msg::Priority) -> String {
        orchestrator::client::submit(
            &self.client,
            &self.keys,
            order(design, quantity, priority),
            ASK,
        )
        .await
        .unwrap_or_else(|e| panic!("submitting {quantity} x {design}: {e}"))
    }

    pub async fn refused(&self, design: &str, quantity: u32) -> String {
        let got = orchestrator::client::submit(
            &self.client,
            &self.keys,
            order(design, quantity, msg::Priority::Normal),
            ASK,
        )
        .await;
        match got {
            Err(orchestrator::client::ClientError::Refused { reason }) => reason,
            other => panic!("expected {quantity} x {design} to be refused, got {other:?}"),
        }
    }

    /// Every kit of every order, from the orchestrator's listing.
    pub async fn kits(&self) -> Vec<msg::KitState> {
        let listing = orchestrator::client::list(&self.client, &self.keys, None, ASK)
            .await
            .unwrap();
        listing.orders.into_iter().flat_map(|o| o.kits).collect()
    }

    /// Every cell the orchestrator knows, with its circuit breaker.
    pub async fn health(&self) -> Vec<msg::CellHealth> {
        orchestrator::client::cells(&self.client, &self.keys, ASK)
            .await
            .unwrap()
            .cells
    }

    /// The breaker of one cell.
    pub async fn breaker(&self, cell: &str) -> msg::CellBreaker {
        self.health()
            .await
            .into_iter()
            .find(|c| c.cell == cell)
            .map_or(msg::CellBreaker::Unspecified, |c| c.breaker())
    }

    /// Whether the orchestrator lists `count` kits, every one built.
    pub async fn all_built(&self, count: usize) -> bool {
        let kits = self.kits().await;
        kits.len() == count && kits.iter().all(|k| k.phase == msg::KitPhase::Built as i32)
    }
}

pub fn order(design: &str, quantity: u32, priority: msg::Priority) -> msg::KitOrder {
    msg::KitOrder {
        kit_design: design.into(),
        quantity,
        priority: priority as i32,
        ..Default::default()
    }
}

pub type Seen = (String, u32, u64);

pub fn seen(a: &msg::KitAssignment) -> Seen {
    (a.order_id.clone(), a.kit_index, a.epoch)
}

/// A protocol peer on the cell side.
pub struct TestCell {
    pub name: String,
    pub keys: FleetKeys,
    pub session: Session,
    pub status: Arc<Mutex<msg::CellStatus>>,
    pub token: Option<LivelinessToken>,
    /// Every distinct assignment and revocation received, in order.
    pub log: Arc<Mutex<Vec<msg::KitAssignment>>>,
    pub revoked: Arc<Mutex<HashSet<Seen>>>,
    pub rx: Option<mpsc::UnboundedReceiver<msg::KitAssignment>>,
    pub finals: Arc<Mutex<Vec<msg::KitState>>>,
    pub tasks: Vec<JoinHandle<()>>,
}

impl Drop for TestCell {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

impl TestCell {
    pub async fn start(
        endpoint: &str,
        keys: &FleetKeys,
        name: &str,
        stock: &[(&str, u32)],
    ) -> TestCell {
        let session = connector(endpoint).await;
        let status = Arc::new(Mutex::new(msg::CellStatus {
            cell: name.into(),
            state: msg::CellState::Idle as i32,
            stock: stock.iter().map(|(s, n)| (s.to_string(), *n)).collect(),
            capabilities: Some(msg::Capabilities {
                end_effectors: vec!["part_gripper".into(), "tray_gripper".into()],
                skills: shipped_skills(),
                effectors: vec![
                    msg::EndEffectorCapability {
                        name: "part_gripper".into(),
                        skus: [PART_A, PART_B, PART_C, PART_D].map(String::from).to_vec(),
                    },
                    msg::EndEffectorCapability {
                        name: "tray_gripper".into(),
                        skus: vec![TRAY.into()],
                    },
                ],
                speed: 1.0,
                tool_change_secs: 5.0,
                ..Default::default()
            }),
            ..Default::default()
        }));
        let log = Arc::new(Mutex::new(Vec::new()));
        let revoked = Arc::new(Mutex::new(HashSet::new()));
        let finals = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::unbounded_channel();
        let mut tasks = Vec::new();

        let orders = session
            .declare_subscriber(keys.cell_orders(name).unwrap())
            .await
            .unwrap();
        let (log2, revoked2) = (Arc::clone(&log), Arc::clone(&revoked));
        tasks.push(tokio::spawn(async move {
            let mut distinct = HashSet::new();
            while let Ok(sample) = orders.recv_async().await {
                let a: msg::KitAssignment = msg::decode_payload(sample.payload()).unwrap();
                if !distinct.insert((seen(&a), a.revoked)) {
                    continue;
                }
                if a.revoked {
                    revoked2.lock().unwrap().insert(seen(&a));
                }
                log2.lock().unwrap().push(a.clone());
                let _ = tx.send(a);
            }
        }));

        let status_pub = session
            .declare_publisher(keys.cell_status(name).unwrap())
            .await
            .unwrap();
        let status2 = Arc::clone(&status);
        tasks.push(tokio::spawn(async move {
            loop {
                let s = status2.lock().unwrap().clone();
                let _ = status_pub.put(msg::encode(&s)).await;
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        }));

        // Recent final states again whenever an orchestrator appears.
        let orchestrators = session
            .liveliness()
            .declare_subscriber(keys.alive_orchestrator())
            .history(true)
            .await
            .unwrap();
        let (finals2, session2, kits_key) = (
            Arc::clone(&finals),
            session.clone(),
            keys.cell_kits(name).unwrap(),
        );
        tasks.push(tokio::spawn(async move {
            while let Ok(sample) = orchestrators.recv_async().await {
                if sample.kind() != SampleKind::Put {
                    continue;
                }
                let again: Vec<msg::KitState> = finals2.lock().unwrap().clone();
                for k in again {
                    let _ = session2.put(&kits_key, msg::encode(&k)).await;
                }
            }
        }));

        let token = session
            .liveliness()
            .declare_token(keys.alive_cell(name).unwrap())
            .await
            .unwrap();
        TestCell {
            name: name.into(),
            keys: keys.clone(),
            session,
            status,
            token: Some(token),
            log,
            revoked,
            rx: Some(rx),
            finals,
            tasks,
        }
    }

    /// The next assignment or revocation.
    pub async fn next(&mut self) -> msg::KitAssignment {
        let rx = self.rx.as_mut().expect("not in auto mode");
        within(&format!("an assignment on {}", self.name), rx.recv())
            .await
            .expect("the orders subscriber ended")
    }

    /// The next assignment that is not a revocation.
    pub async fn next_assignment(&mut self) -> msg::KitAssignment {
        loop {
            let a = self.next().await;
            if !a.revoked {
                return a;
            }
        }
    }

    /// Whatever has arrived, without waiting.
    pub fn drain(&mut self) -> Vec<msg::KitAssignment> {
        let mut out = Vec::new();
        if let Some(rx) = self.rx.as_mut() {
            while let Ok(a) = rx.try_recv() {
                out.push(a);
            }
        }
        out
    }

    pub fn received(&self) -> Vec<msg::KitAssignment> {
        self.log.lock().unwrap().clone()
    }

    pub async fn report(&self, a: &msg::KitAssignment, phase: msg::KitPhase, detail: &str) {
        publish(
            &self.session,
            &self.keys,
            &self.name,
            &self.finals,
            a,
            phase,
            detail,
        )
        .await;
    }

    /// Drop the liveliness token: to the orchestrator the cell is lost.
    pub async fn lose(&mut self) {
        if let Some(t) = self.token.take() {
            t.undeclare().await.unwrap();
        }
    }

    pub fn set_stock(&self, stock: &[(&str, u32)]) {
        self.status.lock().unwrap().stock =
            stock.iter().map(|(s, n)| (s.to_string(), *n)).collect();
    }

    /// Report a fault (`Some(reason)`) or clear it.
    pub fn set_fault(&self, reason: Option<&str>) {
        let mut status = self.status.lock().unwrap();
        match reason {
            Some(why) => {
                status.state = msg::CellState::Faulted as i32;
                status.last_verification = Some(msg::VerificationSummary {
                    action: "take-part".into(),
                    passed: false,
                    reason: why.into(),
                    ..Default::default()
                });
            }
            None => {
                status.state = msg::CellState::Idle as i32;
                status.last_verification = None;
            }
        }
    }

    /// Build every assignment from now on by itself: a BUILDING report per action, `step` apart,
    /// then BUILT; a revocation arriving mid-kit abandons it.
    pub fn auto(&mut self, step: Duration) {
        self.auto_ending(step, msg::KitPhase::Built, "");
    }

    /// As [`TestCell::auto`], but every kit ends FAILED with `reason`: a cell whose arm fails.
    pub fn auto_failing(&mut self, step: Duration, reason: &str) {
        self.auto_ending(step, msg::KitPhase::Failed, reason);
    }

    fn auto_ending(&mut self, step: Duration, ending: msg::KitPhase, detail: &str) {
        let detail = detail.to_string();
        let mut rx = self.rx.take().expect("already in auto mode");
        let (session, keys, name) = (self.session.clone(), self.keys.clone(), self.name.clone());
        let (finals, revoked) = (Arc::clone(&self.finals), Arc::clone(&self.revoked));
        self.tasks.push(tokio::spawn(async move {
            while let Some(a) = rx.recv().await {
                if a.revoked || revoked.lock().unwrap().contains(&seen(&a)) {
                    continue;
                }
                let mut abandoned = false;
                for action in ["take-kitTray", "place-kitTray", "take-part", "place-part"] {
                    if revoked.lock().unwrap().contains(&seen(&a)) {
                        abandoned = true;
                        break;
                    }
                    publish(
                        &session,
                        &keys,
                        &name,
                        &finals,
                        &a,
                        msg::KitPhase::Building,
                        action,
                    )
                    .await;
                    tokio::time::sleep(step).await;
                }
                if !abandoned && !revoked.lock().unwrap().contains(&seen(&a)) {
                    publish(&session, &keys, &name, &finals, &a, ending, &detail).await;
                }
            }
        }));
    }
}

pub async fn publish(
    session: &Session,
    keys: &FleetKeys,
    cell: &str,
    finals: &Mutex<Vec<msg::KitState>>,
    a: &msg::KitAssignment,
    phase: msg::KitPhase,
    detail: &str,
) {
    let mut state = msg::KitState {
        order_id: a.order_id.clone(),
        kit_index: a.kit_index,
        cell: cell.into(),
        assignment_id: a.assignment_id.clone(),
        epoch: a.epoch,
        phase: phase as i32,
        kit_design: a.kit_design.clone(),
        ..Default::default()
    };
    match phase {
        msg::KitPhase::Building => state.current_action = detail.into(),
        msg::KitPhase::Built => {
            state.verified = true;
            state.actions_verified = 35;
        }
        msg::KitPhase::Blocked => {
            state.reason = detail.into();
            state.missing = [(PART_A.to_string(), 1)].into();
        }
        _ => state.reason = detail.into(),
    }
    if matches!(
        phase,
        msg::KitPhase::Built | msg::KitPhase::Blocked | msg::KitPhase::Failed
    ) {
        finals.lock().unwrap().push(state.clone());
    }
    session
        .put(keys.cell_kits(cell).unwrap(), msg::encode(&state))
        .await
        .unwrap();
}

pub fn sql_now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

pub fn full_stock() -> Vec<(&'static str, u32)> {
    vec![
        (TRAY, 100),
        (PART_A, 200),
        (PART_B, 100),
        (PART_C, 100),
        (PART_D, 100),
    ]
}

pub fn stock_without_d() -> Vec<(&'static str, u32)> {
    vec![(TRAY, 100), (PART_A, 200), (PART_B, 100), (PART_C, 100)]
}

/// `(order id, kit index)` of an assignment.
pub fn kit_of(a: &msg::KitAssignment) -> (String, u32) {
    (a.order_id.clone(), a.kit_index)
}

impl Fleet {
    /// Whether the orchestrator lists every one of `cells` alive (their statuses arrived).
    pub async fn knows(&self, cells: &[&str]) -> bool {
        let Ok(listing) = orchestrator::client::cells(&self.client, &self.keys, ASK).await else {
            return false;
        };
        cells
            .iter()
            .all(|c| listing.cells.iter().any(|h| h.cell == *c && h.alive))
    }
}
