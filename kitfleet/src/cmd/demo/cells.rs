//! One simulated cell of the demo: sim-cell (CRCL on a loopback port, vision and supply
//! queryables) and its agent serving the fleet, each on its own Zenoh session so that killing
//! the agent looks to the fleet exactly like a crashed process.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use cell_agent::buildkit::BuildKitConfig;
use cell_agent::events::NoSink;
use cell_agent::join::{CellSpec, join_fleet};
use cell_agent::service::{CellService, ServiceConfig, ServiceSummary};
use ontology::workstation::Workstation;
use sim_cell::net::supply::SupplyQueryable;
use sim_cell::net::vision::VisionQueryable;
use sim_cell::{FaultPlan, SimCell, SimConfig, TimeScale};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use trust::Identity;
use wire::FleetKeys;

/// How one demo cell is set up.
pub struct CellPlan {
    /// Its name on the fleet.
    pub name: String,
    /// The stock room behind it (`None`: never runs out).
    pub supply: Option<BTreeMap<String, u32>>,
    /// Its speed factor.
    pub speed: f64,
    /// Faults injected into its sim.
    pub faults: FaultPlan,
}

/// A running demo cell.
pub struct DemoCell {
    /// Its name.
    pub name: String,
    _sim_session: zenoh::Session,
    agent_session: zenoh::Session,
    _vision: VisionQueryable,
    _supply: SupplyQueryable,
    crcl: JoinHandle<()>,
    service: Option<JoinHandle<ServiceSummary>>,
    stop: watch::Sender<bool>,
}

/// What every cell of the demo shares.
pub struct Shared<'a> {
    /// The fleet's keys.
    pub keys: &'a FleetKeys,
    /// The Zenoh config of a client of the demo's router, as an identity.
    pub peer: &'a dyn Fn(Identity) -> anyhow::Result<zenoh::Config>,
    /// Whose documents a cell applies (`None` when the demo runs `--insecure`).
    pub verifier: Option<trust::Verifier>,
    /// The cell's initial workstation file and its parsed form.
    pub init_file: &'a Path,
    /// The same, parsed.
    pub init: &'a Workstation,
    /// Kit design → goal workstation.
    pub goals: &'a BTreeMap<String, Workstation>,
    /// Where the world models go.
    pub data: &'a Path,
    /// How fast simulated time runs.
    pub time_scale: TimeScale,
}

impl DemoCell {
    /// Start the sim and its agent; the agent serves kit assignments at once.
    pub async fn start(plan: CellPlan, shared: &Shared<'_>) -> anyhow::Result<DemoCell> {
        let config = SimConfig {
            time_scale: shared.time_scale,
            faults: plan.faults,
            supply: plan.supply,
            ..SimConfig::default()
        };
        let sim = SimCell::load(shared.init_file, config)
            .with_context(|| format!("{}: loading the sim", plan.name))?;
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
            .await
            .context("binding a CRCL port")?;
        let crcl_addr = listener.local_addr().context("the CRCL port")?;
        let crcl = tokio::spawn({
            let sim = sim.clone();
            async move {
                let never = sim_cell::net::crcl::serve(listener, sim).await;
                match never {}
            }
        });
        let sim_session =
            wire::session::open((shared.peer)(Identity::Sim(plan.name.clone()))?).await?;
        let vision_key = shared.keys.cell_vision(&plan.name)?;
        let vision =
            sim_cell::net::vision::serve_vision(&sim_session, &vision_key, sim.vision()).await?;
        let supply_key = shared.keys.cell_supply(&plan.name)?;
        let supply =
            sim_cell::net::supply::serve_supply(&sim_session, &supply_key, sim.clone()).await?;

        let agent_session =
            wire::session::open((shared.peer)(Identity::Cell(plan.name.clone()))?).await?;
        let url = format!(
            "sqlite://{}",
            shared.data.join(format!("{}.sqlite", plan.name)).display()
        );
        let skills = ontology::skill::shipped().map_err(|e| {
            anyhow::anyhow!(
                "the shipped skills: {}",
                e.iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        })?;
        let spec = CellSpec {
            cell: &plan.name,
            init: shared.init.clone(),
            skills,
            world_model: &url,
            crcl: &crcl_addr.to_string(),
            crcl_timeout: Duration::from_secs(30),
            config: BuildKitConfig::default(),
            local_events: Arc::new(NoSink),
            verifier: shared.verifier.clone(),
        };
        let (agent, link) = join_fleet(&agent_session, shared.keys, spec)
            .await
            .with_context(|| format!("starting {}'s agent", plan.name))?;
        let xml = std::fs::read_to_string(shared.init_file)
            .with_context(|| format!("reading {}", shared.init_file.display()))?;
        let config = ServiceConfig {
            speed: plan.speed,
            workstation_xml: Some(xml),
            ..ServiceConfig::default()
        };
        let service = CellService::start(
            agent,
            link,
            agent_session.clone(),
            shared.keys,
            shared.goals.clone(),
            config,
        )
        .await?;
        let (stop, stopped) = watch::channel(false);
        let service = tokio::spawn(service.run(stopped));
        Ok(DemoCell {
            name: plan.name,
            _sim_session: sim_session,
            agent_session,
            _vision: vision,
            _supply: supply,
            crcl,
            service: Some(service),
            stop,
        })
    }

    /// Kill the agent as a crash would: no kit finished, no goodbye, its session gone.
    pub async fn kill(&mut self) {
        if let Some(service) = self.service.take() {
            service.abort();
            let _ = service.await;
        }
        if let Err(e) = self.agent_session.close().await {
            tracing::warn!("closing {}'s session: {e}", self.name);
        }
    }

    /// Stop the agent after its kit in progress.
    pub async fn stop(mut self) {
        let _ = self.stop.send(true);
        if let Some(service) = self.service.take() {
            let _ = service.await;
        }
        self.crcl.abort();
    }
}
