//! Loading a workstation document (2014 `kittingWorkstation.xsd` or 2017 APRS
//! `DemoKittingWorkstation.xsd`) into the typed model.

use nalgebra::Isometry3;
use std::collections::BTreeMap;
use std::path::Path;

use super::aprs2017;
use super::error::WorkstationError;
use super::model::*;
use super::read::FieldReader;
use super::resolve;
use super::units::{self, Scale};
use crate::xml::{self, Document, Element, SourceLoc};

/// Which schema a workstation document follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `kittingWorkstation.xsd` (2014): Point/XAxis/ZAxis directly in each location.
    Kitting2014,
    /// APRS `DemoKittingWorkstation.xsd` (2017): a `Pose` wrapper, slots, parts-tray designs.
    Aprs2017,
}

/// Load a workstation file; the path labels every error.
pub fn load_file(path: &Path) -> Result<Workstation, WorkstationError> {
    load_document(&xml::parse_file(path)?)
}

/// Load a workstation from text; `label` names the source in errors.
pub fn load_str(label: &str, text: &str) -> Result<Workstation, WorkstationError> {
    load_document(&xml::parse(label, text)?)
}

/// Load a parsed document: a `KittingWorkstation` root, or a `SOAP` document's workstation.
pub fn load_document(doc: &Document) -> Result<Workstation, WorkstationError> {
    let root = workstation_element(doc)?;
    let scale = read_scale(doc, root)?;
    let mut walk = Walk {
        r: FieldReader { doc, scale },
        format: detect_format(root),
        ws: empty_workstation(doc, root)?,
        seen: BTreeMap::new(),
        slots: Vec::new(),
    };
    walk.root(root)?;
    let Walk { mut ws, slots, .. } = walk;
    aprs2017::place_slots(&mut ws, slots)?;
    resolve::check_references(&ws)?;
    resolve::world_poses(&mut ws)?;
    Ok(ws)
}

/// The format a workstation element follows: APRS files wrap poses in `Pose` and have slots.
pub fn detect_format(root: &Element) -> Format {
    fn aprs(el: &Element) -> bool {
        matches!(el.name.as_str(), "Pose" | "PartsTrayDesign" | "Slot")
            || el.children.iter().any(aprs)
    }
    if aprs(root) {
        Format::Aprs2017
    } else {
        Format::Kitting2014
    }
}

fn workstation_element(doc: &Document) -> Result<&Element, WorkstationError> {
    let root = &doc.root;
    match root.name.as_str() {
        "KittingWorkstation" => Ok(root),
        "SOAP" => root
            .child("KittingWorkstation")
            .ok_or_else(|| WorkstationError::Missing {
                loc: doc.loc(root.pos),
                element: "SOAP".into(),
                child: "KittingWorkstation".into(),
            }),
        other => Err(WorkstationError::NotAWorkstation {
            loc: doc.loc(root.pos),
            root: other.to_string(),
        }),
    }
}

fn read_scale(doc: &Document, root: &Element) -> Result<Scale, WorkstationError> {
    let unit = |name: &str| {
        let el = root.child(name);
        let loc = doc.loc(el.map_or(root.pos, |e| e.pos));
        (el.map_or("", |e| e.text.trim()).to_string(), loc)
    };
    let (length, length_loc) = unit("LengthUnit");
    let (angle, angle_loc) = unit("AngleUnit");
    Ok(Scale {
        length: units::metres_per(&length, &length_loc)?,
        angle: units::radians_per(&angle, &angle_loc)?,
    })
}

fn empty_workstation(doc: &Document, root: &Element) -> Result<Workstation, WorkstationError> {
    let unit = |n: &str| root.child_text(n).unwrap_or("").trim().to_string();
    let r = FieldReader {
        doc,
        scale: Scale {
            length: 1.0,
            angle: 1.0,
        },
    };
    Ok(Workstation {
        name: r.name(root)?,
        source: doc.file.clone(),
        units: DeclaredUnits {
            length: unit("LengthUnit"),
            angle: unit("AngleUnit"),
            weight: unit("WeightUnit"),
        },
        objects: BTreeMap::new(),
        skus: BTreeMap::new(),
        kit_designs: BTreeMap::new(),
        unmodelled: Vec::new(),
    })
}

/// A slot of a 2017 vessel, placed once all designs are known.
pub struct PendingSlot {
    /// The slot's name.
    pub name: String,
    /// The vessel it belongs to.
    pub vessel: String,
    /// `PartRefAndPoseName`.
    pub part_ref: String,
    /// Where it was written.
    pub loc: SourceLoc,
}

struct Walk<'a> {
    r: FieldReader<'a>,
    format: Format,
    ws: Workstation,
    seen: BTreeMap<String, SourceLoc>,
    slots: Vec<PendingSlot>,
}

const UNIT_ELEMENTS: &[&str] = &["LengthUnit", "AngleUnit", "WeightUnit"];

impl Walk<'_> {
    fn root(&mut self, root: &Element) -> Result<(), WorkstationError> {
        let mut ws_object = self.object_shell(root, ObjectClass::KittingWorkstation)?;
        let path = obj_path(&ws_object);
        for c in &root.children {
            match c.name.as_str() {
                n if UNIT_ELEMENTS.contains(&n) => {}
                "Sku" => self.sku(c, &path)?,
                "KitDesign" | "PartsTrayDesign" => self.kit_design(c, &path)?,
                _ => self.member(&mut ws_object, c, &path)?,
            }
        }
        self.insert(ws_object)
    }

    /// One child of an object: a field, a contained object, or something kept as unmodelled.
    /// `path` is the object's own path, e.g. `KittingWorkstation[ws]/Robot[robot_1]`.
    fn member(
        &mut self,
        obj: &mut SolidObject,
        c: &Element,
        path: &str,
    ) -> Result<(), WorkstationError> {
        match c.name.as_str() {
            "Name" | "PrimaryLocation" => {}
            "SecondaryLocation" => obj.secondary.push(self.location(c)?),
            "InternalShape" | "ExternalShape" if obj.shape.is_none() => {
                obj.shape = Some(self.shape(c, path)?)
            }
            "SkuName" if obj.sku.is_none() => obj.sku = Some(c.text.trim().to_string()),
            _ if is_solid(c) => self.object(c, &obj.name, path)?,
            _ if c.children.is_empty() && !obj.properties.contains_key(&c.name) => {
                obj.properties
                    .insert(c.name.clone(), c.text.trim().to_string());
            }
            _ => self.unmodelled(c, path),
        }
        Ok(())
    }

    fn object(&mut self, el: &Element, parent: &str, path: &str) -> Result<(), WorkstationError> {
        let mut obj = self.object_shell(el, class_of(el))?;
        if obj.primary.is_none() && el.name == "Slot" && self.format == Format::Aprs2017 {
            self.slots.push(PendingSlot {
                name: obj.name.clone(),
                vessel: parent.to_string(),
                part_ref: self.r.text(el, "PartRefAndPoseName")?.to_string(),
                loc: obj.loc.clone(),
            });
        }
        let here = format!("{path}/{}", obj_path(&obj));
        for c in &el.children {
            self.member(&mut obj, c, &here)?;
        }
        self.insert(obj)
    }

    fn object_shell(
        &self,
        el: &Element,
        class: ObjectClass,
    ) -> Result<SolidObject, WorkstationError> {
        let primary = el
            .child("PrimaryLocation")
            .map(|p| self.location(p))
            .transpose()?;
        Ok(SolidObject {
            name: self.r.name(el)?,
            class,
            primary,
            secondary: Vec::new(),
            world_pose: Isometry3::identity(),
            sku: None,
            shape: None,
            properties: BTreeMap::new(),
            loc: self.r.loc(el),
        })
    }

    fn location(&self, el: &Element) -> Result<PhysicalLocation, WorkstationError> {
        let xsi_type = el.xsi_type().unwrap_or("").to_string();
        let kind = location_kind(&xsi_type);
        let has_pose = el.child("Point").is_some() || el.child("Pose").is_some();
        Ok(PhysicalLocation {
            name: self.r.name(el)?,
            kind,
            ref_object: self.r.text(el, "RefObjectName")?.to_string(),
            pose: if has_pose {
                self.r.pose(el)?
            } else {
                Isometry3::identity()
            },
            xsi_type,
            loc: self.r.loc(el),
        })
    }

    fn sku(&mut self, el: &Element, path: &str) -> Result<(), WorkstationError> {
        let mut sku = StockKeepingUnit {
            name: self.r.name(el)?,
            description: el
                .child_text("Description")
                .unwrap_or("")
                .trim()
                .to_string(),
            shape: None,
            weight: None,
            end_effectors: Vec::new(),
            loc: self.r.loc(el),
        };
        let here = format!("{path}/Sku");
        for c in &el.children {
            match c.name.as_str() {
                "Name" | "Description" => {}
                "InternalShape" | "ExternalShape" if sku.shape.is_none() => {
                    sku.shape = Some(self.shape(c, &here)?)
                }
                "Weight" => sku.weight = Some(self.r.number(el, "Weight")?),
                "EndEffectorName" => sku.end_effectors.push(c.text.trim().to_string()),
                _ => self.unmodelled(c, &here),
            }
        }
        self.claim(&sku.name, &sku.loc)?;
        self.ws.skus.insert(sku.name.clone(), sku);
        Ok(())
    }

    fn kit_design(&mut self, el: &Element, path: &str) -> Result<(), WorkstationError> {
        let tray_field = if el.child("VesselSkuName").is_some() {
            "VesselSkuName"
        } else {
            "KitTraySkuName"
        };
        let mut design = KitDesign {
            name: self.r.name(el)?,
            kit_tray_sku: self.r.text(el, tray_field)?.to_string(),
            parts: Vec::new(),
            loc: self.r.loc(el),
        };
        let here = format!("{path}/{}", el.name);
        for c in &el.children {
            match c.name.as_str() {
                "Name" | "KitTraySkuName" | "VesselSkuName" => {}
                "PartRefAndPose" => design.parts.push(PartRefAndPose {
                    name: self.r.name(c)?,
                    sku: self.r.text(c, "SkuName")?.to_string(),
                    pose: self.r.pose(c)?,
                }),
                _ => self.unmodelled(c, &here),
            }
        }
        self.claim(&design.name, &design.loc)?;
        self.ws.kit_designs.insert(design.name.clone(), design);
        Ok(())
    }

    /// A shape; what the model has no field for (e.g. a `GraspPose`) is kept as unmodelled.
    fn shape(&mut self, el: &Element, path: &str) -> Result<Shape, WorkstationError> {
        const SHAPE_FIELDS: &[&str] = &[
            "Name",
            "Description",
            "Length",
            "Width",
            "Height",
            "HasTop",
            "Diameter",
            "ModelName",
            "ModelFormatName",
            "ModelTypeName",
            "ModelFileName",
        ];
        let shape = self.r.shape(el)?;
        let here = format!("{path}/{}", el.name);
        for c in el
            .children
            .iter()
            .filter(|c| !SHAPE_FIELDS.contains(&c.name.as_str()))
        {
            self.unmodelled(c, &here);
        }
        Ok(shape)
    }

    fn insert(&mut self, obj: SolidObject) -> Result<(), WorkstationError> {
        self.claim(&obj.name, &obj.loc)?;
        self.ws.objects.insert(obj.name.clone(), obj);
        Ok(())
    }

    /// Names are unique across objects, SKUs and designs (they are OWL individuals).
    fn claim(&mut self, name: &str, loc: &SourceLoc) -> Result<(), WorkstationError> {
        if let Some(first) = self.seen.get(name) {
            return Err(WorkstationError::Duplicate {
                loc: loc.clone(),
                first: first.clone(),
                name: name.to_string(),
            });
        }
        self.seen.insert(name.to_string(), loc.clone());
        Ok(())
    }

    fn unmodelled(&mut self, el: &Element, path: &str) {
        self.ws.unmodelled.push(UnmodelledElement {
            path: format!("{path}/{}", el.name),
            loc: self.r.loc(el),
        });
    }
}

fn obj_path(obj: &SolidObject) -> String {
    format!("{}[{}]", obj.class.type_name(), obj.name)
}

/// The element names under which the schemas put SolidObjects.
const SOLID_ELEMENTS: &[&str] = &[
    "Object",
    "ChangingStation",
    "Base",
    "EndEffectorHolder",
    "EndEffector",
    "Robot",
    "Part",
    "KitTray",
    "Kit",
    "LargeContainer",
    "Slot",
];

/// A SolidObject element: one of the schemas' SolidObject elements, or anything with a
/// PrimaryLocation. One without a location is still an object (its chain is then an error).
fn is_solid(el: &Element) -> bool {
    el.child("Name").is_some()
        && (el.child("PrimaryLocation").is_some() || SOLID_ELEMENTS.contains(&el.name.as_str()))
}

/// The class of an object element: its `xsi:type` (minus `Type`) or its element name.
pub fn class_of(el: &Element) -> ObjectClass {
    let ty = el.xsi_type().map(|t| t.strip_suffix("Type").unwrap_or(t));
    if el.name == "EndEffector" {
        return ObjectClass::EndEffector(ty.unwrap_or("EndEffector").to_string());
    }
    class_named(ty.unwrap_or(&el.name))
}

/// The class with this ontology name.
pub fn class_named(name: &str) -> ObjectClass {
    match name {
        "KittingWorkstation" => ObjectClass::KittingWorkstation,
        "WorkTable" => ObjectClass::WorkTable,
        "Robot" => ObjectClass::Robot,
        "ChangingStation" | "EndEffectorChangingStation" => ObjectClass::EndEffectorChangingStation,
        "EndEffectorHolder" => ObjectClass::EndEffectorHolder,
        "Part" => ObjectClass::Part,
        "PartsTray" => ObjectClass::PartsTray,
        "PartsBin" => ObjectClass::PartsBin,
        "KitTray" => ObjectClass::KitTray,
        "Kit" => ObjectClass::Kit,
        "Slot" => ObjectClass::Slot,
        "LargeBoxWithKits" => ObjectClass::LargeBoxWithKits,
        "LargeBoxWithEmptyKitTrays" => ObjectClass::LargeBoxWithEmptyKitTrays,
        "LargeContainer" => ObjectClass::LargeContainer,
        "Base" => ObjectClass::Base,
        other => ObjectClass::Other(other.to_string()),
    }
}

/// What a location's `xsi:type` states.
pub fn location_kind(xsi_type: &str) -> LocationKind {
    match xsi_type {
        "RelativeLocationInType" => LocationKind::RelativeIn,
        "RelativeLocationOnType" => LocationKind::RelativeOn,
        t if t.starts_with("Relative") => LocationKind::Relative,
        _ => LocationKind::Pose,
    }
}
