//! The typed model of a kitting workstation, as every later crate sees it.
//!
//! Lengths are metres and angles radians, whatever units the source file used; the loader
//! converts once so that nothing downstream has to.

use nalgebra::{Isometry3, Vector3};
use std::collections::BTreeMap;

use crate::xml::SourceLoc;

/// A whole workstation: every solid object, SKU and kit design in one instance file.
#[derive(Debug, Clone, PartialEq)]
pub struct Workstation {
    /// The workstation's own name (the root of every location chain).
    pub name: String,
    /// The file it was loaded from.
    pub source: String,
    /// The file's declared units, as written.
    pub units: DeclaredUnits,
    /// Every SolidObject by name, the workstation itself included.
    pub objects: BTreeMap<String, SolidObject>,
    /// Stock keeping units by name.
    pub skus: BTreeMap<String, StockKeepingUnit>,
    /// Kit designs by name.
    pub kit_designs: BTreeMap<String, KitDesign>,
    /// Elements the loader does not model, kept so that nothing is silently lost.
    pub unmodelled: Vec<UnmodelledElement>,
}

/// The unit names a file declared.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DeclaredUnits {
    /// e.g. `meter`, `millimeter`, `inch`.
    pub length: String,
    /// e.g. `degree`, `radian`.
    pub angle: String,
    /// e.g. `kilogram`.
    pub weight: String,
}

/// The ontology class of a solid object.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ObjectClass {
    /// The root: `KittingWorkstation`.
    KittingWorkstation,
    /// `WorkTable`.
    WorkTable,
    /// `Robot`.
    Robot,
    /// `EndEffectorChangingStation`.
    EndEffectorChangingStation,
    /// `EndEffectorHolder`.
    EndEffectorHolder,
    /// An end effector; the string is its concrete type, e.g. `VacuumEffectorSingleCup`.
    EndEffector(String),
    /// `Part`.
    Part,
    /// `PartsTray`.
    PartsTray,
    /// `PartsBin`.
    PartsBin,
    /// `KitTray`.
    KitTray,
    /// `Kit`.
    Kit,
    /// `Slot` (2017 APRS files).
    Slot,
    /// `LargeBoxWithKits`.
    LargeBoxWithKits,
    /// `LargeBoxWithEmptyKitTrays`.
    LargeBoxWithEmptyKitTrays,
    /// `LargeContainer`.
    LargeContainer,
    /// The base of a changing station or another structural part.
    Base,
    /// Any other SolidObject subclass, by name.
    Other(String),
}

impl ObjectClass {
    /// The PDDL/ontology type name of this class (e.g. `EndEffector` for every effector kind).
    pub fn type_name(&self) -> &str {
        match self {
            ObjectClass::KittingWorkstation => "KittingWorkstation",
            ObjectClass::WorkTable => "WorkTable",
            ObjectClass::Robot => "Robot",
            ObjectClass::EndEffectorChangingStation => "EndEffectorChangingStation",
            ObjectClass::EndEffectorHolder => "EndEffectorHolder",
            ObjectClass::EndEffector(_) => "EndEffector",
            ObjectClass::Part => "Part",
            ObjectClass::PartsTray => "PartsTray",
            ObjectClass::PartsBin => "PartsBin",
            ObjectClass::KitTray => "KitTray",
            ObjectClass::Kit => "Kit",
            ObjectClass::Slot => "Slot",
            ObjectClass::LargeBoxWithKits => "LargeBoxWithKits",
            ObjectClass::LargeBoxWithEmptyKitTrays => "LargeBoxWithEmptyKitTrays",
            ObjectClass::LargeContainer => "LargeContainer",
            ObjectClass::Base => "Base",
            ObjectClass::Other(s) => s,
        }
    }
}

/// How a PhysicalLocation relates an object to its reference object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocationKind {
    /// `PoseLocation`, `PoseOnlyLocation`, `PoseLocationIn`, `PoseLocationOn`: a full pose.
    Pose,
    /// `RelativeLocationIn`: inside the reference object, no pose given.
    RelativeIn,
    /// `RelativeLocationOn`: on the reference object, no pose given.
    RelativeOn,
    /// Any other relative location.
    Relative,
}

/// One PhysicalLocation of an object.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalLocation {
    /// The location element's own name.
    pub name: String,
    /// The `xsi:type` as written, e.g. `PoseLocationInType`.
    pub xsi_type: String,
    /// What kind of relation it states.
    pub kind: LocationKind,
    /// The object it is relative to (`RefObjectName`).
    pub ref_object: String,
    /// Pose relative to `ref_object` (identity for relative locations).
    pub pose: Isometry3<f64>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A physical object of the workstation.
#[derive(Debug, Clone, PartialEq)]
pub struct SolidObject {
    /// Unique name.
    pub name: String,
    /// Ontology class.
    pub class: ObjectClass,
    /// The primary location (absent only for the workstation root).
    pub primary: Option<PhysicalLocation>,
    /// Secondary locations, as written.
    pub secondary: Vec<PhysicalLocation>,
    /// The pose in the workstation frame, resolved through the primary-location chain.
    pub world_pose: Isometry3<f64>,
    /// The SKU name, for parts, kit trays and parts trays.
    pub sku: Option<String>,
    /// The object's own shape, if it declares one (else see its SKU's).
    pub shape: Option<Shape>,
    /// Scalar fields not modelled above (`SerialNumber`, `Weight`, `DesignName`, ...).
    pub properties: BTreeMap<String, String>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A geometric shape, in metres.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `BoxyShape`: length along x, width along y, height along z; origin at the bottom centre.
    Boxy {
        /// Along x.
        length: f64,
        /// Along y.
        width: f64,
        /// Along z.
        height: f64,
        /// Whether the box is closed at the top.
        has_top: bool,
    },
    /// `CylindricalShape`: axis along z; origin at the bottom centre.
    Cylindrical {
        /// Diameter.
        diameter: f64,
        /// Height along z.
        height: f64,
        /// Whether the cylinder is closed at the top.
        has_top: bool,
    },
    /// `ExternalShape`: a model file; no geometry is loaded from it.
    External {
        /// `ModelName`.
        model_name: String,
        /// `ModelTypeName`, e.g. `STL`.
        model_type: String,
        /// `ModelFileName`.
        model_file: String,
    },
}

impl Shape {
    /// Half extents of the shape's bounding box, if it has known geometry.
    pub fn half_extents(&self) -> Option<Vector3<f64>> {
        match self {
            Shape::Boxy {
                length,
                width,
                height,
                ..
            } => Some(Vector3::new(length / 2.0, width / 2.0, height / 2.0)),
            Shape::Cylindrical {
                diameter, height, ..
            } => Some(Vector3::new(diameter / 2.0, diameter / 2.0, height / 2.0)),
            Shape::External { .. } => None,
        }
    }
}

/// A stock keeping unit: the static facts shared by every part of a kind.
#[derive(Debug, Clone, PartialEq)]
pub struct StockKeepingUnit {
    /// Name.
    pub name: String,
    /// Description, as written.
    pub description: String,
    /// Shape of every item of this SKU.
    pub shape: Option<Shape>,
    /// Weight in the file's weight unit.
    pub weight: Option<f64>,
    /// End effectors able to handle this SKU.
    pub end_effectors: Vec<String>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// A kit design: the tray SKU and the parts that go in it.
#[derive(Debug, Clone, PartialEq)]
pub struct KitDesign {
    /// Name.
    pub name: String,
    /// SKU of the kit tray the kit is built in.
    pub kit_tray_sku: String,
    /// Each part, with its pose relative to the kit tray.
    pub parts: Vec<PartRefAndPose>,
    /// Where it was written.
    pub loc: SourceLoc,
}

/// One part of a kit design.
#[derive(Debug, Clone, PartialEq)]
pub struct PartRefAndPose {
    /// Name.
    pub name: String,
    /// SKU of the part.
    pub sku: String,
    /// Pose relative to the kit tray.
    pub pose: Isometry3<f64>,
}

/// An element the loader does not model, kept with its place in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct UnmodelledElement {
    /// Path of element names from the root, e.g. `KittingWorkstation/Foo`.
    pub path: String,
    /// Where it was written.
    pub loc: SourceLoc,
}

impl Workstation {
    /// Objects of one class, in name order.
    pub fn objects_of<'a>(
        &'a self,
        class: &'a ObjectClass,
    ) -> impl Iterator<Item = &'a SolidObject> + 'a {
        self.objects.values().filter(move |o| &o.class == class)
    }

    /// The shape of an object: its own, else its SKU's.
    pub fn shape_of(&self, object: &str) -> Option<&Shape> {
        let o = self.objects.get(object)?;
        o.shape.as_ref().or_else(|| {
            o.sku
                .as_ref()
                .and_then(|s| self.skus.get(s)?.shape.as_ref())
        })
    }

    /// End effectors able to handle a SKU.
    pub fn effectors_for_sku(&self, sku: &str) -> &[String] {
        self.skus
            .get(sku)
            .map_or(&[][..], |s| s.end_effectors.as_slice())
    }
}
