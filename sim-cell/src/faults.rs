//! Fault injection from a JSON file, deterministic given its seed.
//!
//! Every field is optional; an empty object `{}` injects nothing. Times are simulated seconds on
//! the sim clock (see [`crate::clock`]); counts are 1-based.
//!
//! ```json
//! {
//!   "seed": 7,
//!   "vision_noise": { "position_sigma": 0.001, "angle_sigma": 0.002 },
//!   "faulty_parts": { "names": ["part_a_1"], "probability": 0.0 },
//!   "flipped_parts": { "names": ["part_b_1"] },
//!   "drop": { "at_move": 2, "probability": 0.0 },
//!   "offsets": [ { "object": "part_a_tray", "translation": [0.05, -0.02, 0.0], "yaw": 0.1 } ],
//!   "remove_parts": [ { "sku": "stock_keeping_unit_part_a", "count": 1 } ],
//!   "arm_failure": { "at_command": 12 },
//!   "vision_blackouts": [ { "from": 0.0, "until": 5.0 } ]
//! }
//! ```
//!
//! - `faulty_parts`: the quality check reports these parts faulty; `probability` adds each other
//!   part independently under the seed.
//! - `flipped_parts`: these parts start upside down (a half turn about their x axis).
//! - `drop`: the gripper lets go of its part half way through a move that carries one: the
//!   `at_move`-th move that carries anything (parts, trays), and/or each with `probability`,
//!   when what it carries is a part (ARIAC drops parts, not trays). The move still completes.
//! - `offsets`: objects start moved from their ontology pose (translation in the workstation
//!   frame, then `yaw` radians about their own z axis); what rests on them moves along.
//! - `remove_parts`: `count` parts of the SKU, chosen under the seed, are gone at start.
//! - `arm_failure`: at the `at_command`-th CRCL command of the run (InitCanon included), or at the
//!   first command or motion step at or after `at_time`, the command ends in CRCL_Error and the
//!   arm then answers nothing more.
//! - `vision_blackouts`: vision queries in `[from, until)` fail.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use ontology::workstation::ObjectClass;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::effector;
use crate::world::{Mount, World};

/// The whole fault plan.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultPlan {
    /// Seed of every random choice (and of vision noise).
    pub seed: u64,
    /// Gaussian noise on vision poses.
    pub vision_noise: VisionNoise,
    /// Parts the quality check reports faulty.
    pub faulty_parts: PartChoice,
    /// Parts that start upside down.
    pub flipped_parts: PartChoice,
    /// The gripper dropping its part during a move.
    pub drop: DropFault,
    /// Objects moved away from their ontology poses.
    pub offsets: Vec<Offset>,
    /// Parts missing at start.
    pub remove_parts: Vec<Removal>,
    /// The arm failing.
    pub arm_failure: ArmFailure,
    /// Periods when vision answers nothing.
    pub vision_blackouts: Vec<Blackout>,
}

/// Standard deviations of vision noise.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisionNoise {
    /// Per-axis position noise, metres.
    pub position_sigma: f64,
    /// Rotation noise, radians (about a random axis).
    pub angle_sigma: f64,
}

/// A choice of parts: by name, plus every other part with a probability.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PartChoice {
    /// Parts chosen by name.
    pub names: Vec<String>,
    /// Chance of each other part being chosen.
    pub probability: f64,
}

/// When the gripper drops its part.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DropFault {
    /// The n-th move that carries a part (1-based) drops it.
    pub at_move: Option<u32>,
    /// Chance of each carrying move dropping its part.
    pub probability: f64,
}

/// An object moved from its ontology pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Offset {
    /// The object.
    pub object: String,
    /// Translation in the workstation frame, metres.
    #[serde(default)]
    pub translation: [f64; 3],
    /// Turn about the object's own z axis, radians.
    #[serde(default)]
    pub yaw: f64,
}

/// Parts of a SKU missing at start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Removal {
    /// The SKU.
    pub sku: String,
    /// How many to remove.
    pub count: usize,
}

/// When the arm fails.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmFailure {
    /// The n-th command of the run (1-based, InitCanon included).
    pub at_command: Option<u64>,
    /// A sim time, seconds.
    pub at_time: Option<f64>,
}

/// A period without vision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blackout {
    /// Start, sim seconds (inclusive).
    pub from: f64,
    /// End, sim seconds (exclusive).
    pub until: f64,
}

/// Why a fault plan could not be used.
#[derive(Debug, thiserror::Error)]
pub enum FaultError {
    /// The file could not be read.
    #[error("fault file {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a valid fault plan.
    #[error("fault file {path}: {source}")]
    Parse {
        /// The file.
        path: String,
        /// The JSON error, with line and column.
        source: serde_json::Error,
    },
    /// The plan names an object the world does not have.
    #[error("fault plan: {what} names unknown object {name}")]
    UnknownObject {
        /// Which fault.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// The plan names a part that its own `remove_parts` took away.
    #[error(
        "fault plan: {what} names {name}, which the plan's own remove_parts took away (it \
         removes parts of a SKU chosen under the seed): name another part, or remove fewer"
    )]
    RemovedObject {
        /// Which fault.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// The plan removes more parts than the cell has.
    #[error("fault plan: remove {count} parts of {sku}, but the cell has {have}")]
    TooFew {
        /// The SKU.
        sku: String,
        /// Asked for.
        count: usize,
        /// Present.
        have: usize,
    },
}

impl FaultPlan {
    /// Read a plan from a JSON file.
    pub fn load(path: &Path) -> Result<FaultPlan, FaultError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| FaultError::Read {
            path: shown.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| FaultError::Parse {
            path: shown,
            source,
        })
    }

    /// Whether vision is blacked out at sim time `t`.
    pub fn blacked_out(&self, t: f64) -> bool {
        self.vision_blackouts
            .iter()
            .any(|b| t >= b.from && t < b.until)
    }

    /// Apply the start-of-run faults to a fresh world; returns the generator for later choices.
    pub fn apply_at_start(&self, world: &mut World) -> Result<StdRng, FaultError> {
        let mut rng = StdRng::seed_from_u64(self.seed);
        let removed = self.remove(world, &mut rng)?;
        for o in &self.offsets {
            let pose = world
                .pose(&o.object)
                .ok_or_else(|| missing("offsets", &o.object, &removed))?;
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), o.yaw);
            let moved = Translation3::from(Vector3::from(o.translation))
                * pose
                * Isometry3::from_parts(Translation3::identity(), turn);
            let mount = world.objects[&o.object].mount.clone();
            world.place(&o.object, mount, moved);
        }
        for name in self
            .faulty_parts
            .choose(world, &mut rng, "faulty_parts", &removed)?
        {
            if let Some(o) = world.objects.get_mut(&name) {
                o.faulty = true;
            }
        }
        for name in self
            .flipped_parts
            .choose(world, &mut rng, "flipped_parts", &removed)?
        {
            flip_part(world, &name);
        }
        Ok(rng)
    }

    /// Take `remove_parts` away; returns the names removed.
    fn remove(&self, world: &mut World, rng: &mut StdRng) -> Result<Vec<String>, FaultError> {
        let mut removed = Vec::new();
        for r in &self.remove_parts {
            let mut of_sku: Vec<String> = parts(world)
                .into_iter()
                .filter(|p| world.objects[p].sku.as_deref() == Some(&r.sku))
                .collect();
            if of_sku.len() < r.count {
                return Err(FaultError::TooFew {
                    sku: r.sku.clone(),
                    count: r.count,
                    have: of_sku.len(),
                });
            }
            of_sku.shuffle(rng);
            for p in of_sku.into_iter().take(r.count) {
                world.remove(&p);
                removed.push(p);
            }
        }
        Ok(removed)
    }

    /// Whether the `n`-th carrying move (1-based) drops its part.
    pub fn drops_at(&self, n: u32, rng: &mut StdRng) -> bool {
        // Draw every time so that the sequence of choices does not depend on `at_move`.
        let by_chance = rng.random::<f64>() < self.drop.probability;
        self.drop.at_move == Some(n) || by_chance
    }
}

impl PartChoice {
    fn choose(
        &self,
        world: &World,
        rng: &mut StdRng,
        what: &'static str,
        removed: &[String],
    ) -> Result<Vec<String>, FaultError> {
        for n in &self.names {
            if !world.objects.contains_key(n) {
                return Err(missing(what, n, removed));
            }
        }
        let mut out = self.names.clone();
        for p in parts(world) {
            // Draw for every part, named or not, so that choices are stable as names change.
            let hit = rng.random::<f64>() < self.probability;
            if hit && !out.contains(&p) {
                out.push(p);
            }
        }
        Ok(out)
    }
}

/// The error for a name the world lacks: taken away by the plan itself, or never there.
fn missing(what: &'static str, name: &str, removed: &[String]) -> FaultError {
    let name = name.to_string();
    if removed.contains(&name) {
        FaultError::RemovedObject { what, name }
    } else {
        FaultError::UnknownObject { what, name }
    }
}

/// Every part in the world, in name order.
fn parts(world: &World) -> Vec<String> {
    world
        .objects
        .values()
        .filter(|o| o.class == ObjectClass::Part)
        .map(|o| o.name.clone())
        .collect()
}

fn flip_part(world: &mut World, name: &str) {
    let Some(o) = world.objects.get(name) else {
        return;
    };
    let h = o.body.as_ref().map_or(0.0, |b| {
        let a = b.aabb(&Isometry3::identity());
        f64::from(a.maxs.z - a.mins.z)
    });
    let mount: Mount = o.mount.clone();
    if let Some(pose) = world.pose(name) {
        world.place(name, mount, pose * effector::flip(h));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::little_world;

    #[test]
    fn the_documented_example_parses() {
        let doc = include_str!("faults.rs");
        let start = doc.find("//! ```json").expect("example") + "//! ```json".len();
        let end = start + doc[start..].find("//! ```").expect("end");
        let json: String = doc[start..end]
            .lines()
            .map(|l| l.trim_start_matches("//!"))
            .collect::<Vec<_>>()
            .join("\n");
        let plan: FaultPlan = serde_json::from_str(&json).expect("the example is a valid plan");
        assert_eq!(plan.drop.at_move, Some(2));
    }

    #[test]
    fn unknown_fields_are_rejected() {
        assert!(serde_json::from_str::<FaultPlan>(r#"{"dorp": {}}"#).is_err());
    }

    #[test]
    fn the_same_seed_makes_the_same_choices() {
        let plan = FaultPlan {
            seed: 3,
            faulty_parts: PartChoice {
                names: vec![],
                probability: 0.5,
            },
            remove_parts: vec![Removal {
                sku: "sku_a".into(),
                count: 1,
            }],
            ..FaultPlan::default()
        };
        let run = || {
            let mut w = little_world();
            plan.apply_at_start(&mut w).expect("applies");
            let faulty: Vec<String> = w
                .objects
                .values()
                .filter(|o| o.faulty)
                .map(|o| o.name.clone())
                .collect();
            let of_a = w
                .objects
                .values()
                .filter(|o| o.sku.as_deref() == Some("sku_a"));
            (of_a.map(|o| o.name.clone()).collect::<Vec<_>>(), faulty)
        };
        assert_eq!(run(), run());
        assert_eq!(run().0.len(), 1, "one of the two sku_a parts is gone");
    }

    #[test]
    fn an_offset_tray_carries_its_parts_and_a_flipped_part_is_upside_down() {
        let plan = FaultPlan {
            offsets: vec![Offset {
                object: "part_a_tray".into(),
                translation: [0.1, 0.0, 0.0],
                yaw: 0.0,
            }],
            flipped_parts: PartChoice {
                names: vec!["part_b_1".into()],
                probability: 0.0,
            },
            ..FaultPlan::default()
        };
        let mut w = little_world();
        let before = w.pose("part_a_1").expect("pose");
        plan.apply_at_start(&mut w).expect("applies");
        let after = w.pose("part_a_1").expect("pose");
        assert!((after.translation.x - before.translation.x - 0.1).abs() < 1e-9);
        assert!(effector::is_flipped(&w, "part_b_1"));
        assert!(!effector::is_flipped(&w, "part_a_1"));
    }

    #[test]
    fn removing_more_than_there_are_is_an_error() {
        let plan = FaultPlan {
            remove_parts: vec![Removal {
                sku: "sku_b".into(),
                count: 2,
            }],
            ..FaultPlan::default()
        };
        assert!(matches!(
            plan.apply_at_start(&mut little_world()),
            Err(FaultError::TooFew { .. })
        ));
    }

    #[test]
    fn a_part_the_plan_itself_removed_is_named_as_removed_not_unknown() {
        // sku_b has one part, part_b_1: removing one leaves none to flip.
        let plan = FaultPlan {
            remove_parts: vec![Removal {
                sku: "sku_b".into(),
                count: 1,
            }],
            flipped_parts: PartChoice {
                names: vec!["part_b_1".into()],
                probability: 0.0,
            },
            ..FaultPlan::default()
        };
        let err = plan.apply_at_start(&mut little_world()).unwrap_err();
        assert!(matches!(err, FaultError::RemovedObject { .. }), "{err}");
        let text = err.to_string();
        assert!(
            text.contains("part_b_1") && text.contains("remove_parts took away"),
            "{text}"
        );
        let unknown = FaultPlan {
            flipped_parts: PartChoice {
                names: vec!["part_z_9".into()],
                probability: 0.0,
            },
            ..FaultPlan::default()
        };
        assert!(matches!(
            unknown.apply_at_start(&mut little_world()),
            Err(FaultError::UnknownObject { .. })
        ));
    }
}
