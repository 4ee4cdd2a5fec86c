//! The simulated cell: the world, the arm, the faults and the clock behind one handle, executing
//! transport-neutral commands. The CRCL server ([`crate::net::crcl`]) translates CRCL into
//! [`Action`]s; tests and the vision queryable use the same handle.

use nalgebra::Isometry3;
use ontology::workstation::{ObjectClass, Workstation};
use rand::SeedableRng;
use rand::rngs::StdRng;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use crate::arm::{self, Limits, Motion, PoseError, PoseSpec};
use crate::clock::{SimClock, TimeScale};
use crate::effector::{self, EffectorError, EffectorState};
use crate::faults::{FaultError, FaultPlan};
use crate::snapshot::WorldSnapshot;
use crate::supply::Stock;
use crate::vision::{self, LocateQuery, Sighting, VisionError};
use crate::volume::{self, Aabb3, VolumeError, VolumePolicy};
use crate::world::{World, WorldError};

/// The world as the workstation lays it out, with the tool at the attached effector.
fn laid_out(ws: &Workstation, volume: volume::WorkVolume) -> Result<World, SimError> {
    let mut world = World::from_workstation(ws, volume)?;
    world.tool = world
        .attached_effector()
        .and_then(|e| world.pose(&e.name))
        .unwrap_or(world.robot_base);
    // The tool pose drives the attached effector, so re-zero the effector onto it.
    if let Some(e) = world.attached_effector().map(|e| e.name.clone()) {
        let at = world.tool;
        world.place(&e, crate::world::Mount::Tool, at);
    }
    Ok(world)
}

/// Wall time between pose updates while a move runs in real or scaled time.
const TICK: Duration = Duration::from_millis(20);

/// How the sim is set up.
#[derive(Debug, Clone, Default)]
pub struct SimConfig {
    /// How fast simulated time runs.
    pub time_scale: TimeScale,
    /// Faults to inject (the default injects none).
    pub faults: FaultPlan,
    /// What to do with a work volume that misses the cell.
    pub volume_policy: VolumePolicy,
    /// The stock room behind the cell: SKU -> parts (and trays) left to restock it with after
    /// each shipped kit; a SKU it does not name has none. `None` never runs out.
    pub supply: Option<BTreeMap<String, u32>>,
}

/// A speed or acceleration setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// SI units (m/s, m/s², rad/s, rad/s²).
    Absolute(f64),
    /// A fraction of the arm's maximum.
    Relative(f64),
}

/// A command to the cell, in SI units and the workstation frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Start a session.
    InitCanon,
    /// End the session.
    EndCanon,
    /// Move the tool point to a pose.
    MoveTo(PoseSpec),
    /// Move the tool point through waypoints (the last is the end).
    MoveThroughTo(Vec<PoseSpec>),
    /// Attach the effector in the holder at the tool point.
    CloseToolChanger,
    /// Leave the attached effector in the holder at the tool point.
    OpenToolChanger,
    /// Grip or release.
    SetEndEffector(f64),
    /// Translation speed.
    SetTransSpeed(Rate),
    /// Translation acceleration.
    SetTransAccel(Rate),
    /// Rotation speed.
    SetRotSpeed(Rate),
    /// Rotation acceleration.
    SetRotAccel(Rate),
    /// Wait, seconds.
    Dwell(f64),
    /// Stop: a no-op once the server has preempted the running command.
    StopMotion,
    /// A command that is accepted and changes nothing in the sim (named for the log).
    Accept(String),
    /// A command the sim does not implement.
    Unsupported(String),
}

/// Why a command ended in CRCL_Error. The message is the StateDescription.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// Anything but InitCanon before InitCanon.
    #[error("{0} rejected: send InitCanon first")]
    NotInitialized(String),
    /// A bad or unreachable pose.
    #[error("{0}")]
    Pose(#[from] PoseError),
    /// An effector command failed.
    #[error("{0}")]
    Effector(#[from] EffectorError),
    /// The arm has failed (fault injection).
    #[error("arm fault: {0}")]
    ArmFailed(String),
    /// A command this sim does not implement.
    #[error("{0} is not supported by the simulated cell")]
    Unsupported(String),
    /// A setting out of range.
    #[error("{0}")]
    BadSetting(String),
}

/// Why a cell could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The workstation is inconsistent.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The fault plan does not fit the world.
    #[error(transparent)]
    Faults(#[from] FaultError),
    /// The work volume could not be read.
    #[error(transparent)]
    Volume(#[from] VolumeError),
    /// The arm has failed: nothing more is done until the cell is restarted.
    #[error("the arm has failed: {0}")]
    Failed(String),
    /// The workstation file could not be loaded.
    #[error("loading workstation {path}: {message}")]
    Load {
        /// The file.
        path: String,
        /// The loader's error.
        message: String,
    },
}

/// What the arm reports in a status.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmStatus {
    /// The controlled point.
    pub tool: PoseSpec,
    /// Gantry joint positions (see [`crate::arm`]): metres for 1-3, radians for 4-6.
    pub joints: [f64; 6],
    /// The attached effector's name and whether it is a vacuum effector.
    pub effector: Option<(String, bool)>,
    /// The last SetEndEffector setting.
    pub setting: f64,
    /// The held object.
    pub holding: Option<String>,
    /// Current speed and acceleration settings, SI.
    pub limits: Limits,
    /// Whether InitCanon has been received (and no EndCanon since).
    pub initialized: bool,
    /// The bounding box of the work volume (the Cartesian limits).
    pub reach: Option<Aabb3>,
}

struct State {
    world: World,
    effector: EffectorState,
    limits: Limits,
    initialized: bool,
    failed: Option<String>,
    commands: u64,
    carrying_moves: u32,
    fault_rng: StdRng,
    vision_rng: StdRng,
    supply: Option<BTreeMap<String, u32>>,
    kits_shipped: u64,
}

struct Inner {
    state: Mutex<State>,
    clock: SimClock,
    faults: FaultPlan,
    /// The workstation as its file lays it out, which each restock returns the cell to.
    layout: Workstation,
    volume: volume::WorkVolume,
}

/// A handle on the simulated cell; clones share the same cell.
#[derive(Clone)]
pub struct SimCell {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for SimCell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimCell").finish_non_exhaustive()
    }
}

impl SimCell {
    /// A cell from a loaded workstation and the work volume boxes of its file.
    pub fn new(
        ws: &Workstation,
        file_volume: Vec<Aabb3>,
        config: SimConfig,
    ) -> Result<SimCell, SimError> {
        let probe = World::from_workstation(
            ws,
            volume::WorkVolume {
                boxes: vec![],
                widened: false,
            },
        )?;
        let volume =
            volume::enforced_volume(file_volume, &probe.body_positions(), config.volume_policy);
        let mut world = laid_out(ws, volume.clone())?;
        let fault_rng = config.faults.apply_at_start(&mut world)?;
        let state = State {
            world,
            effector: EffectorState::default(),
            limits: Limits::DEFAULT,
            initialized: false,
            failed: None,
            commands: 0,
            carrying_moves: 0,
            fault_rng,
            vision_rng: StdRng::seed_from_u64(config.faults.seed ^ 0x5649_5349_4f4e),
            supply: config.supply,
            kits_shipped: 0,
        };
        Ok(SimCell {
            inner: Arc::new(Inner {
                state: Mutex::new(state),
                clock: SimClock::new(config.time_scale),
                faults: config.faults,
                layout: ws.clone(),
                volume,
            }),
        })
    }

    /// Ship the finished kit out of the cell and restock it from the supply: the cell returns
    /// to its file's layout (arm home, tools in the rack), with only as many parts and trays of
    /// each SKU as the supply still has. This is the material flow (conveyor, stock room,
    /// operator) that a real cell has between kits; injected start faults are not re-applied.
    pub fn ship_and_restock(&self) -> Result<Stock, SimError> {
        let mut world = laid_out(&self.inner.layout, self.inner.volume.clone())?;
        let mut s = self.state();
        if let Some(why) = &s.failed {
            return Err(SimError::Failed(why.clone()));
        }
        if let Some(supply) = s.supply.as_mut() {
            crate::supply::draw(&mut world, supply);
        }
        s.world = world;
        s.effector = EffectorState::default();
        s.carrying_moves = 0;
        s.kits_shipped += 1;
        Ok(crate::supply::count(
            &s.world,
            s.supply.as_ref(),
            s.kits_shipped,
        ))
    }

    /// What the cell can still use, SKU by SKU: unused parts and bare trays in the cell plus
    /// the supply.
    pub fn stock(&self) -> Stock {
        let s = self.state();
        crate::supply::count(&s.world, s.supply.as_ref(), s.kits_shipped)
    }

    /// A cell from a NIST workstation file.
    pub fn load(path: &Path, config: SimConfig) -> Result<SimCell, SimError> {
        let ws = ontology::workstation::load_file(path).map_err(|e| SimError::Load {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let boxes = volume::read_work_volume(path)?;
        SimCell::new(&ws, boxes, config)
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock leaves a consistent world: every update is one assignment.
        self.inner.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The sim clock.
    pub fn clock(&self) -> &SimClock {
        &self.inner.clock
    }

    /// A picture of the world now.
    pub fn snapshot(&self) -> WorldSnapshot {
        let s = self.state();
        WorldSnapshot::capture(&s.world, self.inner.clock.now(), s.failed.is_some())
    }

    /// Whether the arm has failed (it then answers nothing more).
    pub fn failed(&self) -> Option<String> {
        self.state().failed.clone()
    }

    /// What a status message reports.
    pub fn status(&self) -> ArmStatus {
        let s = self.state();
        let w = &s.world;
        let effector = w.attached_effector().map(|e| {
            let vacuum = matches!(&e.class, ObjectClass::EndEffector(k) if k.starts_with("Vacuum"));
            (e.name.clone(), vacuum)
        });
        ArmStatus {
            tool: PoseSpec::from_isometry(&w.tool),
            joints: arm::joint_positions(&w.robot_base, &w.tool),
            effector,
            setting: s.effector.setting,
            holding: w.held().map(|h| h.name.clone()),
            limits: s.limits,
            initialized: s.initialized,
            reach: w.volume.bounds(),
        }
    }

    /// The vision system of this cell.
    pub fn vision(&self) -> Vision {
        Vision { cell: self.clone() }
    }

    /// Run one command to completion. Dropping the future (preemption) leaves the arm where the
    /// last motion step put it.
    pub async fn execute(&self, action: Action) -> Result<(), CommandError> {
        self.admit(&action)?;
        match action {
            Action::MoveTo(p) => self.move_through(&[p]).await,
            Action::MoveThroughTo(ps) => self.move_through(&ps).await,
            Action::Dwell(secs) => {
                // The CRCL server refuses these first; a direct caller gets the same answer.
                if !secs.is_finite() {
                    return Err(CommandError::BadSetting(format!(
                        "Dwell time {secs} is not a finite number of seconds"
                    )));
                }
                let secs = secs.max(0.0);
                tokio::time::sleep(self.inner.clock.wall(secs)).await;
                self.inner.clock.advance(secs);
                Ok(())
            }
            other => self.instant_action(other),
        }
    }

    /// Count the command, apply the arm-failure fault and the InitCanon rule.
    fn admit(&self, action: &Action) -> Result<(), CommandError> {
        let mut s = self.state();
        if let Some(why) = &s.failed {
            return Err(CommandError::ArmFailed(why.clone()));
        }
        s.commands += 1;
        let n = s.commands;
        let f = &self.inner.faults.arm_failure;
        let now = self.inner.clock.now();
        let why = if f.at_command == Some(n) {
            Some(format!("injected failure at command {n}"))
        } else {
            f.at_time
                .filter(|t| now >= *t)
                .map(|t| format!("injected failure at sim time {t} s"))
        };
        if let Some(why) = why {
            s.failed = Some(why.clone());
            return Err(CommandError::ArmFailed(why));
        }
        match action {
            Action::InitCanon => {
                s.initialized = true;
                s.limits = Limits::DEFAULT;
                Ok(())
            }
            _ if !s.initialized => Err(CommandError::NotInitialized(action_name(action))),
            _ => Ok(()),
        }
    }

    fn instant_action(&self, action: Action) -> Result<(), CommandError> {
        let mut s = self.state();
        let s = &mut *s;
        match action {
            Action::InitCanon | Action::StopMotion | Action::Accept(_) => Ok(()),
            Action::EndCanon => {
                s.initialized = false;
                Ok(())
            }
            Action::CloseToolChanger => effector::close_tool_changer(&mut s.world)
                .map(|_| ())
                .map_err(Into::into),
            Action::OpenToolChanger => effector::open_tool_changer(&mut s.world)
                .map(|_| ())
                .map_err(Into::into),
            Action::SetEndEffector(v) => {
                if !(0.0..=1.0).contains(&v) {
                    return Err(CommandError::BadSetting(format!(
                        "SetEndEffector setting {v} is outside 0..1"
                    )));
                }
                let ev = effector::set_end_effector(&mut s.world, &mut s.effector, v)?;
                tracing::debug!(?ev, "SetEndEffector {v}");
                Ok(())
            }
            Action::SetTransSpeed(r) => {
                set_rate(&mut s.limits.trans_speed, r, Limits::MAX.trans_speed)
            }
            Action::SetTransAccel(r) => {
                set_rate(&mut s.limits.trans_accel, r, Limits::MAX.trans_accel)
            }
            Action::SetRotSpeed(r) => set_rate(&mut s.limits.rot_speed, r, Limits::MAX.rot_speed),
            Action::SetRotAccel(r) => set_rate(&mut s.limits.rot_accel, r, Limits::MAX.rot_accel),
            Action::Unsupported(name) => Err(CommandError::Unsupported(name)),
            Action::MoveTo(_) | Action::MoveThroughTo(_) | Action::Dwell(_) => Ok(()),
        }
    }

    async fn move_through(&self, targets: &[PoseSpec]) -> Result<(), CommandError> {
        let poses: Vec<Isometry3<f64>> = targets
            .iter()
            .map(PoseSpec::to_isometry)
            .collect::<Result<_, _>>()?;
        let (motion, drop_at) = {
            let mut s = self.state();
            let motion = Motion::plan(s.world.tool, &poses, &s.limits, &s.world.volume)?;
            // ARIAC's dropped-part challenge: a part slips from the gripper (a tray or
            // an effector does not). Every carrying move counts, so that `at_move` numbers
            // the moves of a kit whatever they carry.
            let held = s.world.held().map(|o| o.class == ObjectClass::Part);
            let drop_at = if let Some(part) = held {
                s.carrying_moves += 1;
                let n = s.carrying_moves;
                let rng = &mut s.fault_rng;
                let drops = self.inner.faults.drops_at(n, rng);
                (drops && part).then_some(motion.duration() / 2.0)
            } else {
                None
            };
            (motion, drop_at)
        };
        let start = self.inner.clock.now();
        let total = motion.duration();
        let fail_at = self
            .inner
            .faults
            .arm_failure
            .at_time
            .filter(|t| *t < start + total);
        let mut dropped = drop_at.is_none();
        loop {
            if self.inner.clock.scale() != TimeScale::Instant {
                tokio::time::sleep(TICK.min(self.inner.clock.wall(total))).await;
            }
            let t = match self.inner.clock.scale() {
                TimeScale::Instant => next_event(
                    drop_at.filter(|_| !dropped),
                    fail_at.map(|f| f - start),
                    total,
                ),
                TimeScale::Factor(_) => self.inner.clock.now() - start,
            }
            .min(total);
            let mut s = self.state();
            s.world.tool = motion.pose_at(t);
            if !dropped && drop_at.is_some_and(|d| t >= d) {
                dropped = true;
                let landing = effector::release(&mut s.world);
                tracing::info!(?landing, "fault: the gripper dropped its part");
            }
            if let Some(f) = fail_at.filter(|f| start + t >= *f) {
                let why = format!("injected failure at sim time {f} s");
                s.failed = Some(why.clone());
                self.inner.clock.advance(t);
                return Err(CommandError::ArmFailed(why));
            }
            if t >= total {
                self.inner.clock.advance(total);
                return Ok(());
            }
            if self.inner.clock.scale() == TimeScale::Instant {
                // Still in instant mode: the loop only stops at events, and time is virtual.
                continue;
            }
        }
    }
}

/// The next simulated time an instant-mode move must stop at.
fn next_event(drop_at: Option<f64>, fail_at: Option<f64>, total: f64) -> f64 {
    [drop_at, fail_at]
        .into_iter()
        .flatten()
        .filter(|t| *t >= 0.0)
        .fold(total, f64::min)
}

fn set_rate(slot: &mut f64, r: Rate, max: f64) -> Result<(), CommandError> {
    let v = match r {
        Rate::Absolute(v) => v,
        Rate::Relative(f) => f * max,
    };
    if !v.is_finite() || v <= 0.0 {
        return Err(CommandError::BadSetting(format!(
            "rate {v} must be positive"
        )));
    }
    *slot = v.min(max);
    Ok(())
}

fn action_name(a: &Action) -> String {
    match a {
        Action::Accept(n) | Action::Unsupported(n) => n.clone(),
        other => format!("{other:?}")
            .split(['(', ' '])
            .next()
            .unwrap_or("command")
            .to_string(),
    }
}

/// The cell's vision system (see [`crate::vision`]).
#[derive(Clone, Debug)]
pub struct Vision {
    cell: SimCell,
}

impl Vision {
    fn open(&self) -> Result<(MutexGuard<'_, State>, f64), VisionError> {
        let now = self.cell.inner.clock.now();
        if self.cell.inner.faults.blacked_out(now) {
            return Err(VisionError::Blackout { at: now });
        }
        Ok((self.cell.state(), now))
    }

    /// Locate objects by name, SKU or class, optionally in a region.
    pub fn locate(&self, q: &LocateQuery) -> Result<Vec<Sighting>, VisionError> {
        let (mut s, now) = self.open()?;
        let s = &mut *s;
        Ok(vision::locate(
            &s.world,
            q,
            &self.cell.inner.faults.vision_noise,
            &mut s.vision_rng,
            now,
        ))
    }

    /// Objects in contact with an object.
    pub fn contacts(&self, name: &str) -> Result<Vec<String>, VisionError> {
        let (s, _) = self.open()?;
        vision::contacts(&s.world, name)
    }

    /// Quality check: whether a part is faulty.
    pub fn is_faulty(&self, part: &str) -> Result<bool, VisionError> {
        let (s, _) = self.open()?;
        vision::is_faulty(&s.world, part)
    }

    /// Orientation check: whether a part is upside down.
    pub fn is_flipped(&self, part: &str) -> Result<bool, VisionError> {
        let (s, _) = self.open()?;
        vision::is_flipped(&s.world, part)
    }

    /// The true z axis of a part, for orientation checks against an expected axis.
    pub fn z_axis(&self, part: &str) -> Result<nalgebra::Vector3<f64>, VisionError> {
        let (s, _) = self.open()?;
        vision::z_axis(&s.world, part)
    }

    /// The sim time now, seconds (what answers are stamped with).
    pub fn now(&self) -> f64 {
        self.cell.inner.clock.now()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::{ArmFailure, Blackout, DropFault};
    use crate::world::tests::little_cell;

    fn cell(faults: FaultPlan) -> SimCell {
        let b = Aabb3 {
            min: [-1.0, -1.0, 0.0],
            max: [4.0, 2.0, 2.0],
        };
        let config = SimConfig {
            time_scale: TimeScale::Instant,
            faults,
            volume_policy: VolumePolicy::Exact,
            supply: None,
        };
        SimCell::new(&little_cell(), vec![b], config).expect("cell")
    }

    fn pose_at(x: f64, y: f64, z: f64) -> PoseSpec {
        PoseSpec {
            point: [x, y, z],
            x_axis: [1.0, 0.0, 0.0],
            z_axis: [0.0, 0.0, -1.0],
        }
    }

    fn run(c: &SimCell, a: Action) -> Result<(), CommandError> {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .expect("runtime");
        rt.block_on(c.execute(a))
    }

    #[test]
    fn commands_before_init_are_rejected_and_moves_take_sim_time() {
        let c = cell(FaultPlan::default());
        assert!(matches!(
            run(&c, Action::MoveTo(pose_at(1.0, 1.0, 1.0))),
            Err(CommandError::NotInitialized(_))
        ));
        run(&c, Action::InitCanon).expect("init");
        run(&c, Action::MoveTo(pose_at(1.0, 1.0, 1.0))).expect("move");
        assert!(c.clock().now() > 1.0);
        let st = c.status();
        assert!((st.tool.point[0] - 1.0).abs() < 1e-9);
        assert!(matches!(
            run(&c, Action::MoveTo(pose_at(9.0, 1.0, 1.0))),
            Err(CommandError::Pose(_))
        ));
        run(&c, Action::EndCanon).expect("end");
        assert!(matches!(
            run(&c, Action::Dwell(1.0)),
            Err(CommandError::NotInitialized(_))
        ));
    }

    #[test]
    fn a_dwell_of_no_finite_length_is_a_bad_setting() {
        let c = cell(FaultPlan::default());
        run(&c, Action::InitCanon).expect("init");
        for secs in [f64::INFINITY, f64::NAN] {
            assert!(matches!(
                run(&c, Action::Dwell(secs)),
                Err(CommandError::BadSetting(_))
            ));
        }
        assert_eq!(c.clock().now(), 0.0);
    }

    #[test]
    fn the_drop_fault_drops_parts_not_trays() {
        let c = cell(FaultPlan {
            drop: DropFault {
                at_move: Some(1),
                probability: 0.0,
            },
            ..FaultPlan::default()
        });
        run(&c, Action::InitCanon).expect("init");
        let top = {
            let s = c.state();
            let p = s.world.pose("kit_tray_1").expect("pose");
            p.translation.vector + nalgebra::Vector3::new(0.0, 0.0, 0.15)
        };
        run(&c, Action::MoveTo(pose_at(top.x, top.y, top.z))).expect("over the kit tray");
        run(&c, Action::SetEndEffector(1.0)).expect("grip");
        assert_eq!(c.status().holding.as_deref(), Some("kit_tray_1"));
        // The first carrying move is told to drop, but it carries a tray: ARIAC drops parts
        // (the agent's tests drop a part on its way to the kit).
        run(&c, Action::MoveTo(pose_at(3.0, -0.5, 1.2))).expect("the move completes");
        assert_eq!(c.status().holding.as_deref(), Some("kit_tray_1"));
    }

    #[test]
    fn the_arm_fails_at_its_command_and_stays_failed() {
        let c = cell(FaultPlan {
            arm_failure: ArmFailure {
                at_command: Some(3),
                at_time: None,
            },
            ..FaultPlan::default()
        });
        run(&c, Action::InitCanon).expect("1");
        run(&c, Action::Dwell(0.5)).expect("2");
        assert!(matches!(
            run(&c, Action::Dwell(0.5)),
            Err(CommandError::ArmFailed(_))
        ));
        assert!(c.failed().is_some());
        assert!(matches!(
            run(&c, Action::InitCanon),
            Err(CommandError::ArmFailed(_))
        ));
    }

    #[test]
    fn the_arm_fails_mid_move_at_its_time() {
        let c = cell(FaultPlan {
            arm_failure: ArmFailure {
                at_command: None,
                at_time: Some(1.0),
            },
            ..FaultPlan::default()
        });
        run(&c, Action::InitCanon).expect("init");
        assert!(matches!(
            run(&c, Action::MoveTo(pose_at(3.0, 1.5, 1.0))),
            Err(CommandError::ArmFailed(_))
        ));
        assert!((c.clock().now() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn vision_is_dark_during_a_blackout() {
        let c = cell(FaultPlan {
            vision_blackouts: vec![Blackout {
                from: 0.0,
                until: 2.0,
            }],
            ..FaultPlan::default()
        });
        let q = LocateQuery {
            name: Some("part_a_1".into()),
            ..LocateQuery::default()
        };
        assert!(matches!(
            c.vision().locate(&q),
            Err(VisionError::Blackout { .. })
        ));
        run(&c, Action::InitCanon).expect("init");
        run(&c, Action::Dwell(2.0)).expect("dwell");
        assert_eq!(c.vision().locate(&q).expect("sees").len(), 1);
    }
}
