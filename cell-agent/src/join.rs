//! A cell agent assembled and joined to the fleet: its world model loaded with the cell's
//! workstation, its robot on CRCL, its vision on `cells/<cell>/vision`, its [`FleetLink`].
//! `kitfleet cell run` and `kitfleet demo` build every agent this way.

use std::sync::Arc;
use std::time::Duration;

use ontology::skill::SkillSet;
use ontology::workstation::Workstation;
use wire::{FleetKeys, KeyError};
use zenoh::Session;

use crate::buildkit::{BuildKitConfig, CellAgent, Workcell};
use crate::events::{Both, EventSink};
use crate::fleet::{FleetError, FleetLink};
use crate::robot::Robot;
use crate::vision::ZenohVision;
use crate::world_model::{WorldModel, WorldModelError};

/// How long a vision query may take.
const VISION_TIMEOUT: Duration = Duration::from_secs(5);

/// What one cell agent is made of.
pub struct CellSpec<'a> {
    /// The cell's name on the fleet.
    pub cell: &'a str,
    /// Its workstation: the state every kit starts from.
    pub init: Workstation,
    /// The skill set it starts with (kb-store's replaces it when it arrives).
    pub skills: SkillSet,
    /// The world model's database URL.
    pub world_model: &'a str,
    /// The CRCL server, `HOST:PORT`.
    pub crcl: &'a str,
    /// How long to keep trying to reach it.
    pub crcl_timeout: Duration,
    /// BuildKit's settings.
    pub config: BuildKitConfig,
    /// Where events go besides the fleet (a terminal, a recorder).
    pub local_events: Arc<dyn EventSink>,
    /// In a secured fleet, whose skill documents it applies (see [`FleetLink::start_verified`]).
    pub verifier: Option<trust::Verifier>,
}

/// Why an agent could not be assembled.
#[derive(Debug, thiserror::Error)]
pub enum JoinError {
    /// The cell name is not a valid key chunk.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// The world model could not be opened or loaded.
    #[error(transparent)]
    WorldModel(#[from] WorldModelError),
    /// The robot did not answer.
    #[error("connecting to CRCL at {addr}: {source}")]
    Crcl {
        /// The address tried.
        addr: String,
        /// Why it failed.
        source: crcl::CrclError,
    },
    /// Joining the fleet failed.
    #[error(transparent)]
    Fleet(#[from] FleetError),
}

/// Assemble the agent of `spec` and join it to the fleet on `session`; every event goes to
/// the fleet's `cells/<cell>/events` and to `spec.local_events`.
pub async fn join_fleet(
    session: &Session,
    keys: &FleetKeys,
    spec: CellSpec<'_>,
) -> Result<(CellAgent, FleetLink), JoinError> {
    let model = WorldModel::open(spec.world_model).await?;
    model.create_schema().await?;
    model.load(&spec.init).await?;
    let vision = ZenohVision::new(
        session.clone(),
        keys.cell_vision(spec.cell)?,
        VISION_TIMEOUT,
    );
    let robot = Robot::connect(spec.crcl, spec.crcl_timeout)
        .await
        .map_err(|source| JoinError::Crcl {
            addr: spec.crcl.to_string(),
            source,
        })?;
    let workcell = Workcell {
        robot,
        vision: Box::new(vision),
        model,
        init: spec.init,
    };
    let mut agent = CellAgent::new(
        spec.cell,
        Arc::new(spec.skills),
        workcell,
        Arc::clone(&spec.local_events),
        spec.config,
    );
    let link = FleetLink::start_verified(
        session,
        keys,
        spec.cell,
        agent.skill_handle(),
        spec.verifier,
    )
    .await?;
    // Before the first action: every event reaches the fleet.
    agent.set_event_sink(Arc::new(Both(link.event_sink(), spec.local_events)));
    Ok((agent, link))
}
