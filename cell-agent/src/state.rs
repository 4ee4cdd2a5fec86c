//! The agent's execution state between BuildKit steps: where every object was last sensed,
//! the robot as CRCL last reported it, the SystemConstants, the fluents and the facts the
//! execution world model records (bookkeeping predicates of the skill documents).

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::Isometry3;
use ontology::pddl::ast::Problem;
use ontology::workstation::{ObjectClass, Workstation};

/// A ground atom: a predicate or function name and its object arguments.
pub type Ground = (String, Vec<String>);

/// One object vision reported.
#[derive(Debug, Clone, PartialEq)]
pub struct Sighting {
    /// Ontology class name.
    pub class: String,
    /// SKU name, empty if none.
    pub sku: String,
    /// Sensed pose (the object's origin: its bottom centre).
    pub pose: Isometry3<f64>,
}

/// The robot as its controller reports it (CRCL PoseStatus and GripperStatus).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotReport {
    /// The controlled point (the tip of the attached effector, else the flange).
    pub tool: Isometry3<f64>,
    /// The attached effector's name.
    pub effector: Option<String>,
    /// Whether the attached effector is a vacuum effector (its grasp setting is "powered").
    pub vacuum: bool,
    /// Whether the gripper reports holding an object.
    pub holding: bool,
}

/// What one round of sensing saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Every object vision located, by name.
    pub sightings: BTreeMap<String, Sighting>,
    /// The robot, if the controller answered.
    pub robot: Option<RobotReport>,
    /// Sensing time, seconds on the cell's clock.
    pub at: f64,
}

/// A SystemConstant's current value.
#[derive(Debug, Clone, PartialEq)]
pub enum ConstantValue {
    /// Not set yet.
    Unset,
    /// A pose, with the object it was located for and when.
    Pose {
        /// The pose (an object's origin, or a slot's).
        pose: Isometry3<f64>,
        /// The object the vision action located it for; cleared when it is consumed.
        located_for: Option<String>,
        /// The object the pose is of, when it is one (a slot pose is of none).
        of_object: Option<String>,
        /// When it was sensed.
        sensed_at: f64,
    },
    /// The outcome of a vision check (quality, orientation), with the object it was made of:
    /// a Bound predicate holds only for that object, and only if the check passed, so that a
    /// check made of one part never vouches for another.
    Check {
        /// Whether the check passed.
        passed: bool,
        /// The object checked.
        of_object: String,
        /// When it was sensed.
        sensed_at: f64,
    },
    /// A number (Integer or Real).
    Number(f64),
    /// True or false.
    Boolean(bool),
    /// Text.
    Text(String),
}

/// The whole execution state of one cell.
#[derive(Debug, Clone)]
pub struct WorldState {
    /// The workstation as loaded (shapes, SKUs, kit designs, properties).
    pub workstation: Workstation,
    /// Every object of the planning problem with its type.
    pub objects: BTreeMap<String, String>,
    /// For objects without a shape of their own (a Kit, a changing station), the objects
    /// whose bodies they occupy: their container, else every shaped part located in them.
    pub occupies: BTreeMap<String, Vec<String>>,
    /// Latest pose of every object, from vision or the world model.
    pub poses: BTreeMap<String, Isometry3<f64>>,
    /// The objects the latest observation located.
    pub detected: BTreeSet<String>,
    /// SKUs of detected objects, as vision reported them.
    pub seen_skus: BTreeMap<String, String>,
    /// The robot as last reported.
    pub robot: Option<RobotReport>,
    /// SystemConstants by name.
    pub constants: BTreeMap<String, ConstantValue>,
    /// Numeric fluents not held in a SystemConstant.
    pub fluents: BTreeMap<Ground, f64>,
    /// Facts of bookkeeping predicates, recorded by the execution world model.
    pub facts: BTreeSet<Ground>,
    /// Objects recovery has set aside (faulty or flipped parts); planning ignores them.
    pub rejected: BTreeSet<String>,
    /// The time of the latest observation.
    pub observed_at: f64,
    /// Parts of each SKU the goal puts in the objects its goal names (a kit's contents, as
    /// the goal workstation locates them), whatever form the PDDL goal takes.
    pub needed: BTreeMap<String, usize>,
}

impl WorldState {
    /// The state at the start of a kit: poses from the workstation, facts and fluents from
    /// the problem's initial state, objects from the problem (the goal's new kit included);
    /// `bookkeeping` says which predicates the world model records.
    pub fn new(
        workstation: Workstation,
        goal: Option<&Workstation>,
        problem: &Problem,
        bookkeeping: &dyn Fn(&str) -> bool,
    ) -> WorldState {
        let poses = workstation
            .objects
            .iter()
            .map(|(n, o)| (n.clone(), o.world_pose))
            .collect();
        let facts = problem
            .init
            .iter()
            .filter(|a| bookkeeping(&a.name))
            .map(|a| (a.name.clone(), a.args.clone()))
            .collect();
        let fluents = problem
            .numeric_init
            .iter()
            .map(|(a, v)| ((a.name.clone(), a.args.clone()), *v))
            .collect();
        WorldState {
            needed: goal.map_or_else(BTreeMap::new, |g| needed_parts(g, problem)),
            occupies: occupied_bodies(&workstation, goal),
            objects: problem.objects.iter().cloned().collect(),
            workstation,
            poses,
            detected: BTreeSet::new(),
            seen_skus: BTreeMap::new(),
            robot: None,
            constants: BTreeMap::new(),
            fluents,
            facts,
            rejected: BTreeSet::new(),
            observed_at: 0.0,
        }
    }

    /// Take in what sensing saw: sighted poses replace the old ones.
    pub fn observe(&mut self, obs: &Observation) {
        for (name, s) in &obs.sightings {
            self.poses.insert(name.clone(), s.pose);
            if !s.sku.is_empty() {
                self.seen_skus.insert(name.clone(), s.sku.clone());
            }
        }
        self.detected = obs.sightings.keys().cloned().collect();
        if obs.robot.is_some() {
            self.robot = obs.robot.clone();
        }
        self.observed_at = obs.at;
    }

    /// Objects of a type (or a subtype, as `is_a` decides), in name order, not set aside.
    pub fn objects_of<'a>(
        &'a self,
        ty: &'a str,
        is_a: &'a dyn Fn(&str, &str) -> bool,
    ) -> impl Iterator<Item = &'a str> + 'a {
        self.objects
            .iter()
            .filter(move |(n, t)| is_a(t, ty) && !self.rejected.contains(*n))
            .map(|(n, _)| n.as_str())
    }

    /// The ontology class of an object, when the workstation knows it.
    pub fn class_of(&self, object: &str) -> Option<&ObjectClass> {
        self.workstation.objects.get(object).map(|o| &o.class)
    }

    /// A fluent's value: its SystemConstant's if the skill says so, else the problem's.
    pub fn fluent(&self, atom: &Ground, constant: Option<&str>) -> Option<f64> {
        match constant {
            Some(c) => match self.constants.get(c)? {
                ConstantValue::Number(v) => Some(*v),
                ConstantValue::Boolean(b) | ConstantValue::Check { passed: b, .. } => {
                    Some(f64::from(u8::from(*b)))
                }
                _ => None,
            },
            None => self.fluents.get(atom).copied(),
        }
    }

    /// Set a fluent, in its SystemConstant if it has one.
    pub fn set_fluent(&mut self, atom: Ground, constant: Option<&str>, value: f64) {
        match constant {
            Some(c) => {
                self.constants
                    .insert(c.to_string(), ConstantValue::Number(value));
            }
            None => {
                self.fluents.insert(atom, value);
            }
        }
    }
}

/// The SKU counts of the parts the goal workstation locates in an object its PDDL goal
/// names (or in one located in such an object).
fn needed_parts(goal: &Workstation, problem: &Problem) -> BTreeMap<String, usize> {
    let named: BTreeSet<String> = crate::plan::goal_objects(problem);
    let within = |name: &str| {
        let mut at = goal.objects.get(name).and_then(|o| o.primary.as_ref());
        for _ in 0..goal.objects.len() {
            let Some(l) = at else { return false };
            if named.contains(&l.ref_object) {
                return true;
            }
            at = goal
                .objects
                .get(&l.ref_object)
                .and_then(|o| o.primary.as_ref());
        }
        false
    };
    let mut out = BTreeMap::new();
    for o in goal.objects.values() {
        if o.class != ObjectClass::Part || !within(&o.name) {
            continue;
        }
        if let Some(sku) = &o.sku {
            *out.entry(sku.clone()).or_insert(0) += 1;
        }
    }
    out
}

/// Composite objects have no shape of their own. One built on a container occupies it: a
/// LargeBoxWith* is a LargeContainer with things in it, a Kit is a KitTray with parts in it
/// (the goal locates the tray in the kit). Any other (a changing station) occupies the box
/// around the shaped objects located in it.
fn occupied_bodies(
    init: &Workstation,
    goal: Option<&Workstation>,
) -> BTreeMap<String, Vec<String>> {
    const CONTAINERS: [ObjectClass; 2] = [ObjectClass::LargeContainer, ObjectClass::KitTray];
    let mut out = BTreeMap::new();
    for ws in [Some(init), goal].into_iter().flatten() {
        for o in ws.objects.values() {
            if ws.shape_of(&o.name).is_some() || out.contains_key(&o.name) {
                continue;
            }
            let parts: Vec<_> = ws
                .objects
                .values()
                .filter(|c| c.primary.as_ref().is_some_and(|l| l.ref_object == o.name))
                .filter(|c| ws.shape_of(&c.name).is_some())
                .collect();
            let container = CONTAINERS
                .iter()
                .find_map(|k| parts.iter().find(|c| &c.class == k));
            let names: Vec<String> = match container {
                Some(c) => vec![c.name.clone()],
                None => parts.iter().map(|c| c.name.clone()).collect(),
            };
            if !names.is_empty() && o.class != ObjectClass::KittingWorkstation {
                out.insert(o.name.clone(), names);
            }
        }
    }
    out
}
