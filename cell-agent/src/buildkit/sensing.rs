//! Sensing the whole cell (the robot from CRCL, every object from vision), with the waits a
//! blacked-out camera gets.

use super::*;

/// Why the cell could not be sensed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SenseError {
    /// Vision stayed blacked out through every wait.
    #[error("vision blacked out for {waited:.1} s, past the cell's bound: {why}")]
    Blackout {
        /// Seconds waited in all.
        waited: f64,
        /// The camera's own word.
        why: String,
    },
    /// The robot's controller could not be reached (even after connecting again).
    #[error("controller unreachable: {0}")]
    Controller(String),
    /// Vision or the world model failed otherwise.
    #[error("{0}")]
    Other(String),
}

impl From<SenseError> for String {
    fn from(e: SenseError) -> String {
        e.to_string()
    }
}

impl SenseError {
    /// How a kit ends on it: a camera that stays dark or a controller that cannot be
    /// reached is a cell fault (its kits go elsewhere, no attempt spent: executing a command
    /// on an unreachable controller already faults the cell); anything else fails the kit.
    pub(super) fn outcome(self, stage: Stage) -> KitFailure {
        match self {
            SenseError::Blackout { .. } | SenseError::Controller(_) => KitFailure::Faulted {
                state_description: self.to_string(),
            },
            SenseError::Other(reason) => KitFailure::Failed {
                stage,
                predicate: String::new(),
                reason,
            },
        }
    }
}

impl CellAgent {
    /// Sense the whole cell: the robot from CRCL, every object from vision.
    pub(super) async fn sense(&mut self, state: &mut WorldState) -> Result<(), SenseError> {
        let robot = self
            .robot
            .report()
            .await
            .map_err(|e| SenseError::Controller(e.to_string()))?;
        let reply = self.locate_everything().await?;
        let at = reply.timestamp_ms as f64 / 1000.0;
        let sightings: BTreeMap<String, Sighting> = reply
            .objects
            .iter()
            .map(|o| {
                let pose = isometry_of(&o.pose.unwrap_or_default());
                (
                    o.name.clone(),
                    Sighting {
                        class: o.class_name.clone(),
                        sku: o.sku.clone(),
                        pose,
                    },
                )
            })
            .collect();
        // Late binding: what moved is written into the world model with its sensing time.
        let root = state.workstation.name.clone();
        for (name, s) in &sightings {
            let moved = state
                .poses
                .get(name)
                .is_none_or(|p| (p.translation.vector - s.pose.translation.vector).norm() > 1e-4);
            if moved {
                self.model
                    .late_bind(name, &root, &s.pose, at)
                    .await
                    .map_err(|e| SenseError::Other(e.to_string()))?;
            }
        }
        state.observe(&Observation {
            sightings,
            robot: Some(robot),
            at,
        });
        Ok(())
    }

    /// Every object from vision, waiting out a blackout with doubling CRCL Dwells up to
    /// `blackout_bound`; each wait is reported as a recovery.
    pub(super) async fn locate_everything(&mut self) -> Result<msg::VisionReply, SenseError> {
        let c = &self.config;
        let mut waits = recovery::blackout_waits(
            c.blackout_first_wait,
            c.blackout_longest_wait,
            c.blackout_bound,
        )
        .into_iter();
        let mut waited = 0.0;
        let mut attempt = 0u32;
        loop {
            attempt += 1;
            let reply = self.vision.query(locate_all()).await.and_then(checked);
            let why = match reply {
                Ok(r) => return Ok(r),
                Err(VisionError::Blackout(why)) => why,
                Err(e) => return Err(SenseError::Other(e.to_string())),
            };
            let Some(wait) = waits.next() else {
                self.report_blackout(attempt, waited, false, &why);
                return Err(SenseError::Blackout { waited, why });
            };
            self.report_blackout(attempt, waited + wait, true, &why);
            self.dwell(wait).await?;
            waited += wait;
        }
    }

    /// Wait `seconds` on the controller's clock (a CRCL Dwell), which is also the sim's. A
    /// controller that takes nothing before InitCanon (a kit's start) is initialised first;
    /// that changes no fact (robot-is-initialized is the world model's record of init-robot).
    pub(super) async fn dwell(&mut self, seconds: f64) -> Result<(), SenseError> {
        let dwell = || crcl::CrclCommand::Dwell {
            dwell_time: seconds,
        };
        if self.robot.run(dwell()).await.1.is_ok() {
            return Ok(());
        }
        let _ = self.robot.run(crcl::CrclCommand::InitCanon).await;
        let (_, r) = self.robot.run(dwell()).await;
        r.map_err(|e| SenseError::Other(format!("waiting out a blackout: {}", e.description)))
    }

    /// A recovery event for a vision blackout: waiting `waited` s in all, or giving up.
    pub(super) fn report_blackout(&self, attempt: u32, waited: f64, waiting: bool, why: &str) {
        let Some((order_id, kit_index)) = self.kit.clone() else {
            return;
        };
        let detail = if waiting {
            format!("vision blacked out ({why}): waiting, {waited:.1} s so far")
        } else {
            format!("vision still blacked out after {waited:.1} s ({why}): giving up")
        };
        let step = PlanStep {
            action: "vision".into(),
            args: vec![],
        };
        let skills = self.skills();
        let mut ev = self.event_of(&order_id, kit_index, 0, &step, EventPhase::Failed, &skills);
        ev.failure_reason = detail.clone();
        ev.recovery = Some(RecoveryInfo {
            attempted: true,
            strategy_kind: RecoveryStrategy::Wait as i32,
            attempt,
            succeeded: waiting,
            detail,
            cause: Cause::VisionBlackout as i32,
            part: String::new(),
        });
        self.sink.emit(ev);
    }
}
