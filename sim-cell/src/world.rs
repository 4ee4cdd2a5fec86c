//! The simulated world: every object with its mount (what it rests on or is held by), its pose
//! relative to that mount, its parry3d body, and the kit slots of every kit tray.
//!
//! Poses are stored relative to the mount, so moving a tray moves the parts in it, and moving the
//! tool moves the effector and whatever it holds.

use nalgebra::{Isometry3, Point3};
use ontology::workstation::{KitDesign, ObjectClass, PartRefAndPose, Workstation};
use std::collections::{BTreeMap, BTreeSet};

use crate::shape::Body;
use crate::volume::WorkVolume;

/// What an object's pose is relative to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Mount {
    /// The workstation frame.
    Root,
    /// Another object.
    Object(String),
    /// The robot's tool flange: the effector currently on the tool changer.
    Tool,
}

/// One object of the simulated world.
#[derive(Debug, Clone)]
pub struct SimObject {
    /// Unique name (from the workstation file).
    pub name: String,
    /// Ontology class.
    pub class: ObjectClass,
    /// SKU name, if any.
    pub sku: Option<String>,
    /// Geometry, when the object (or its SKU) declares a shape with known geometry.
    pub body: Option<Body>,
    /// What the pose is relative to.
    pub mount: Mount,
    /// Pose relative to the mount.
    pub local: Isometry3<f64>,
    /// The quality sensor reports this part faulty (fault injection).
    pub faulty: bool,
}

impl SimObject {
    /// Whether a gripper may pick this object up.
    pub fn is_movable(&self) -> bool {
        matches!(
            self.class,
            ObjectClass::Part | ObjectClass::KitTray | ObjectClass::PartsTray | ObjectClass::Kit
        )
    }
}

/// One slot of a kit tray: a part of the tray's kit design.
#[derive(Debug, Clone, PartialEq)]
pub struct KitSlot {
    /// The kit tray.
    pub tray: String,
    /// The kit design it follows.
    pub design: String,
    /// The design's part: name, SKU and pose relative to the tray.
    pub part: PartRefAndPose,
}

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A location refers to an object the file does not define.
    #[error("object {object}: its location refers to unknown object {reference}")]
    UnknownReference {
        /// The object.
        object: String,
        /// The missing reference.
        reference: String,
    },
    /// Location references loop.
    #[error("object {0}: its locations form a cycle")]
    Cycle(String),
}

/// The simulated world.
#[derive(Debug, Clone)]
pub struct World {
    /// The workstation's name.
    pub name: String,
    /// Objects by name.
    pub objects: BTreeMap<String, SimObject>,
    /// Kit designs by name.
    pub designs: BTreeMap<String, KitDesign>,
    /// The robot's name, if the file has one.
    pub robot: Option<String>,
    /// The robot base pose in the world.
    pub robot_base: Isometry3<f64>,
    /// The tool (controlled point) pose in the world.
    pub tool: Isometry3<f64>,
    /// Where the tool may go.
    pub volume: WorkVolume,
    /// Which part fills which slot: (tray, slot name) to part.
    pub slot_fill: BTreeMap<(String, String), String>,
    /// The end effectors each SKU lists as able to handle it.
    pub sku_effectors: BTreeMap<String, Vec<String>>,
}

impl World {
    /// Build the world from a workstation; `volume` is the enforced work volume.
    pub fn from_workstation(ws: &Workstation, volume: WorkVolume) -> Result<World, WorldError> {
        let robot = ws
            .objects_of(&ObjectClass::Robot)
            .next()
            .map(|r| r.name.clone());
        let mut objects = BTreeMap::new();
        for o in ws.objects.values() {
            if o.class == ObjectClass::KittingWorkstation || o.name == ws.name {
                continue;
            }
            let (mount, local) = match &o.primary {
                None => (Mount::Root, o.world_pose),
                Some(loc) if loc.ref_object == ws.name => (Mount::Root, loc.pose),
                Some(loc) if !ws.objects.contains_key(&loc.ref_object) => {
                    return Err(WorldError::UnknownReference {
                        object: o.name.clone(),
                        reference: loc.ref_object.clone(),
                    });
                }
                // An effector located on the robot is the one on its tool changer.
                Some(loc) if Some(&loc.ref_object) == robot.as_ref() => (Mount::Tool, loc.pose),
                Some(loc) => (Mount::Object(loc.ref_object.clone()), loc.pose),
            };
            let body = ws.shape_of(&o.name).and_then(Body::from_shape);
            let object = SimObject {
                name: o.name.clone(),
                class: o.class.clone(),
                sku: o.sku.clone(),
                body,
                mount,
                local,
                faulty: false,
            };
            objects.insert(o.name.clone(), object);
        }
        let robot_base = robot
            .as_ref()
            .and_then(|r| ws.objects.get(r))
            .map_or(Isometry3::identity(), |r| r.world_pose);
        let mut world = World {
            name: ws.name.clone(),
            objects,
            designs: ws.kit_designs.clone(),
            robot,
            robot_base,
            tool: robot_base,
            volume,
            slot_fill: BTreeMap::new(),
            sku_effectors: ws
                .skus
                .values()
                .map(|s| (s.name.clone(), s.end_effectors.clone()))
                .collect(),
        };
        world.check_acyclic()?;
        world.fill_initial_slots();
        Ok(world)
    }

    fn check_acyclic(&self) -> Result<(), WorldError> {
        for name in self.objects.keys() {
            let mut seen = BTreeSet::new();
            let mut at = name.clone();
            while let Some(Mount::Object(next)) = self.objects.get(&at).map(|o| &o.mount) {
                if !seen.insert(at.clone()) {
                    return Err(WorldError::Cycle(name.clone()));
                }
                at = next.clone();
            }
        }
        Ok(())
    }

    /// The world pose of an object.
    pub fn pose(&self, name: &str) -> Option<Isometry3<f64>> {
        let o = self.objects.get(name)?;
        let base = match &o.mount {
            Mount::Root => Isometry3::identity(),
            Mount::Tool => self.tool,
            Mount::Object(parent) => self.pose(parent)?,
        };
        Some(base * o.local)
    }

    /// The world pose of a mount.
    fn mount_pose(&self, mount: &Mount) -> Option<Isometry3<f64>> {
        match mount {
            Mount::Root => Some(Isometry3::identity()),
            Mount::Tool => Some(self.tool),
            Mount::Object(parent) => self.pose(parent),
        }
    }

    /// Put an object at a world pose on a new mount.
    pub fn place(&mut self, name: &str, mount: Mount, world: Isometry3<f64>) {
        let Some(base) = self.mount_pose(&mount) else {
            return;
        };
        if let Some(o) = self.objects.get_mut(name) {
            o.mount = mount;
            o.local = base.inv_mul(&world);
        }
    }

    /// Change an object's mount, keeping its world pose.
    pub fn remount(&mut self, name: &str, mount: Mount) {
        if let Some(world) = self.pose(name) {
            self.place(name, mount, world);
        }
    }

    /// Objects mounted directly on `name`, in name order.
    pub fn children<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a SimObject> + 'a {
        self.objects
            .values()
            .filter(move |o| matches!(&o.mount, Mount::Object(p) if p == name))
    }

    /// An object and everything resting on it, however deep.
    pub fn subtree(&self, name: &str) -> BTreeSet<String> {
        let mut out = BTreeSet::from([name.to_string()]);
        let mut todo = vec![name.to_string()];
        while let Some(at) = todo.pop() {
            for c in self.children(&at) {
                if out.insert(c.name.clone()) {
                    todo.push(c.name.clone());
                }
            }
        }
        out
    }

    /// Remove an object and everything on it, clearing their slots.
    pub fn remove(&mut self, name: &str) {
        for n in self.subtree(name) {
            self.objects.remove(&n);
            self.slot_fill
                .retain(|(tray, _), part| part != &n && tray != &n);
        }
    }

    /// The effector on the tool changer, if any.
    pub fn attached_effector(&self) -> Option<&SimObject> {
        self.objects.values().find(|o| o.mount == Mount::Tool)
    }

    /// The object the attached effector holds, if any.
    pub fn held(&self) -> Option<&SimObject> {
        let eff = self.attached_effector()?;
        self.children(&eff.name).next()
    }

    /// The effectors a SKU lists (empty when it names none: any effector will do).
    pub fn effectors_for(&self, sku: &str) -> &[String] {
        self.sku_effectors.get(sku).map_or(&[][..], Vec::as_slice)
    }

    /// The kit design a kit tray follows: the first design (by name) built in the tray's SKU.
    pub fn design_of(&self, tray: &str) -> Option<&KitDesign> {
        let t = self.objects.get(tray)?;
        if t.class != ObjectClass::KitTray {
            return None;
        }
        let sku = t.sku.as_ref()?;
        self.designs.values().find(|d| &d.kit_tray_sku == sku)
    }

    /// Every slot of every kit tray, in tray then design order.
    pub fn slots(&self) -> Vec<KitSlot> {
        let trays = self
            .objects
            .values()
            .filter(|o| o.class == ObjectClass::KitTray);
        trays
            .filter_map(|t| Some((t, self.design_of(&t.name)?)))
            .flat_map(|(t, d)| {
                d.parts.iter().map(|p| KitSlot {
                    tray: t.name.clone(),
                    design: d.name.clone(),
                    part: p.clone(),
                })
            })
            .collect()
    }

    /// The world pose of a slot.
    pub fn slot_pose(&self, slot: &KitSlot) -> Option<Isometry3<f64>> {
        Some(self.pose(&slot.tray)? * slot.part.pose)
    }

    /// The slot a part fills, if any.
    pub fn slot_of(&self, part: &str) -> Option<(String, String)> {
        self.slot_fill
            .iter()
            .find(|(_, p)| p.as_str() == part)
            .map(|(k, _)| k.clone())
    }

    /// Parts already in a kit tray at a slot pose (goal files) fill that slot.
    fn fill_initial_slots(&mut self) {
        for slot in self.slots() {
            let Some(at) = self.slot_pose(&slot) else {
                continue;
            };
            let found = self.children(&slot.tray).find(|c| {
                c.sku.as_deref() == Some(&slot.part.sku)
                    && self.pose(&c.name).is_some_and(|p| {
                        (p.translation.vector - at.translation.vector).norm() < 0.005
                    })
            });
            if let Some(part) = found.map(|c| c.name.clone()) {
                self.slot_fill.insert((slot.tray, slot.part.name), part);
            }
        }
    }

    /// The position of every object with a body, for sizing the work volume.
    pub fn body_positions(&self) -> Vec<Point3<f64>> {
        self.objects
            .values()
            .filter(|o| o.body.is_some() || o.class == ObjectClass::EndEffectorHolder)
            .filter_map(|o| self.pose(&o.name))
            .map(|p| Point3::from(p.translation.vector))
            .collect()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    use ontology::workstation::{
        DeclaredUnits, LocationKind, PhysicalLocation, Shape, SolidObject, StockKeepingUnit,
    };
    use ontology::xml::SourceLoc;

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::translation(x, y, z)
    }

    fn down() -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    }

    fn object(name: &str, class: ObjectClass, parent: &str, pose: Isometry3<f64>) -> SolidObject {
        SolidObject {
            name: name.into(),
            class,
            primary: Some(PhysicalLocation {
                name: format!("{name}_pose"),
                xsi_type: "PoseOnlyLocationType".into(),
                kind: LocationKind::Pose,
                ref_object: parent.into(),
                pose,
                loc: SourceLoc::default(),
            }),
            secondary: vec![],
            world_pose: Isometry3::identity(),
            sku: None,
            shape: None,
            properties: BTreeMap::new(),
            loc: SourceLoc::default(),
        }
    }

    fn boxy(l: f64, w: f64, h: f64, has_top: bool) -> Shape {
        Shape::Boxy {
            length: l,
            width: w,
            height: h,
            has_top,
        }
    }

    fn sku(name: &str, shape: Shape, effector: &str) -> StockKeepingUnit {
        StockKeepingUnit {
            name: name.into(),
            description: String::new(),
            shape: Some(shape),
            weight: Some(0.18),
            end_effectors: vec![effector.into()],
            loc: SourceLoc::default(),
        }
    }

    /// A small hand-built cell shaped like NIST's Init1: robot overhead, a part gripper in a
    /// holder, a parts tray with two parts of SKU a and one of b, and a kit tray on a table.
    pub(crate) fn little_cell() -> Workstation {
        let ws = "ws";
        let mut objects = BTreeMap::new();
        let mut add = |o: SolidObject| {
            objects.insert(o.name.clone(), o);
        };
        add(SolidObject {
            primary: None,
            ..object(
                ws,
                ObjectClass::KittingWorkstation,
                ws,
                Isometry3::identity(),
            )
        });
        let robot_pose = Isometry3::from_parts(Translation3::new(0.25, 0.0, 2.0), down());
        add(object("robot_1", ObjectClass::Robot, ws, robot_pose));
        add(object(
            "tray_gripper",
            ObjectClass::EndEffector("VacuumEffectorSingleCup".into()),
            "robot_1",
            Isometry3::identity(),
        ));
        add(object(
            "station",
            ObjectClass::EndEffectorChangingStation,
            ws,
            at(3.0, 1.0, 0.0),
        ));
        let mut holder = object(
            "part_gripper_holder",
            ObjectClass::EndEffectorHolder,
            "station",
            at(0.25, 0.0, 0.5),
        );
        holder.shape = Some(boxy(0.08, 0.08, 0.001, true));
        add(holder);
        add(object(
            "tray_gripper_holder",
            ObjectClass::EndEffectorHolder,
            "station",
            at(-0.25, 0.0, 0.5),
        ));
        add(object(
            "part_gripper",
            ObjectClass::EndEffector("VacuumEffectorSingleCup".into()),
            "part_gripper_holder",
            Isometry3::from_parts(Translation3::identity(), down()),
        ));
        let mut table = object(
            "work_table_1",
            ObjectClass::WorkTable,
            ws,
            at(1.0, 1.0, 0.0),
        );
        table.shape = Some(boxy(1.6, 0.8, 0.5, true));
        add(table);
        let mut tray = object("part_a_tray", ObjectClass::PartsTray, ws, at(2.0, 0.0, 0.0));
        tray.sku = Some("sku_parts_tray".into());
        add(tray);
        for (name, s, y) in [
            ("part_a_1", "sku_a", 0.1),
            ("part_a_2", "sku_a", -0.1),
            ("part_b_1", "sku_b", 0.0),
        ] {
            let x = if s == "sku_b" { -0.15 } else { 0.15 };
            let mut p = object(name, ObjectClass::Part, "part_a_tray", at(x, y, 0.0001));
            p.sku = Some(s.into());
            add(p);
        }
        let mut kit = object(
            "kit_tray_1",
            ObjectClass::KitTray,
            "work_table_1",
            at(0.0, 0.0, 0.5),
        );
        kit.sku = Some("sku_kit_tray".into());
        add(kit);
        let skus = [
            sku("sku_a", boxy(0.1, 0.08, 0.15, true), "part_gripper"),
            sku("sku_b", boxy(0.12, 0.08, 0.15, true), "part_gripper"),
            sku("sku_kit_tray", boxy(0.5, 0.3, 0.15, false), "tray_gripper"),
            sku("sku_parts_tray", boxy(0.6, 0.3, 0.2, false), "tray_gripper"),
        ];
        let slot = |name: &str, s: &str, x: f64, y: f64| PartRefAndPose {
            name: name.into(),
            sku: s.into(),
            pose: at(x, y, 0.0),
        };
        let design = KitDesign {
            name: "kit_design_a2b1".into(),
            kit_tray_sku: "sku_kit_tray".into(),
            parts: vec![
                slot("slot_a_1", "sku_a", -0.14, 0.07),
                slot("slot_a_2", "sku_a", -0.14, -0.07),
                slot("slot_b_1", "sku_b", 0.14, -0.07),
            ],
            loc: SourceLoc::default(),
        };
        let mut w = Workstation {
            name: ws.into(),
            source: "hand-built".into(),
            units: DeclaredUnits::default(),
            objects,
            skus: skus.into_iter().map(|s| (s.name.clone(), s)).collect(),
            kit_designs: BTreeMap::from([(design.name.clone(), design)]),
            unmodelled: vec![],
        };
        resolve_world_poses(&mut w);
        w
    }

    fn resolve_world_poses(w: &mut Workstation) {
        fn resolve(w: &Workstation, name: &str) -> Isometry3<f64> {
            match w.objects.get(name).and_then(|o| o.primary.as_ref()) {
                Some(loc) if loc.ref_object != name => resolve(w, &loc.ref_object) * loc.pose,
                _ => Isometry3::identity(),
            }
        }
        let names: Vec<String> = w.objects.keys().cloned().collect();
        for n in names {
            let p = resolve(w, &n);
            if let Some(o) = w.objects.get_mut(&n) {
                o.world_pose = p;
            }
        }
    }

    pub(crate) fn little_world() -> World {
        let volume = WorkVolume {
            boxes: vec![crate::volume::Aabb3 {
                min: [-1.0, -1.0, 0.0],
                max: [4.0, 2.0, 2.0],
            }],
            widened: false,
        };
        World::from_workstation(&little_cell(), volume).expect("the little cell is consistent")
    }

    #[test]
    fn poses_chain_through_mounts() {
        let w = little_world();
        let p = w.pose("part_a_1").expect("part exists");
        assert!((p.translation.vector - Vector3::new(2.15, 0.1, 0.0001)).norm() < 1e-9);
        assert_eq!(
            w.attached_effector().map(|e| e.name.as_str()),
            Some("tray_gripper")
        );
    }

    #[test]
    fn moving_a_tray_moves_its_parts() {
        let mut w = little_world();
        let tray = w.pose("part_a_tray").expect("tray");
        w.place(
            "part_a_tray",
            Mount::Root,
            Isometry3::translation(0.0, 0.5, 0.0) * tray,
        );
        let p = w.pose("part_a_1").expect("part");
        assert!((p.translation.y - 0.6).abs() < 1e-9);
    }

    #[test]
    fn the_kit_tray_has_the_design_slots() {
        let w = little_world();
        let slots = w.slots();
        assert_eq!(slots.len(), 3);
        let p = w.slot_pose(&slots[0]).expect("slot pose");
        assert!((p.translation.vector - Vector3::new(0.86, 1.07, 0.5)).norm() < 1e-9);
    }
}
