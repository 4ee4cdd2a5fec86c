//! Rows from a workstation: every field of the model, so that reading them back is exact.

use nalgebra::Isometry3;

use super::value::{Row, SqlValue};
use crate::workstation::{LocationKind, ObjectClass, PhysicalLocation, Shape, Workstation};
use crate::xml::SourceLoc;

/// The class table of an object and the concrete class name it needs besides.
pub fn class_table(class: &ObjectClass) -> (&'static str, Option<String>) {
    match class {
        ObjectClass::EndEffector(t) => ("EndEffector", Some(t.clone())),
        ObjectClass::Other(t) => ("OtherSolidObject", Some(t.clone())),
        c => {
            let name = super::tables::CLASS_TABLES
                .iter()
                .find(|t| **t == c.type_name())
                .expect("every fixed class has its own table");
            (name, None)
        }
    }
}

/// The text stored for a location kind.
pub fn kind_text(k: LocationKind) -> &'static str {
    match k {
        LocationKind::Pose => "Pose",
        LocationKind::RelativeIn => "RelativeIn",
        LocationKind::RelativeOn => "RelativeOn",
        LocationKind::Relative => "Relative",
    }
}

struct RowBuilder(Row);

impl RowBuilder {
    fn new(table: &str) -> Self {
        RowBuilder(Row {
            table: table.to_string(),
            columns: Vec::new(),
        })
    }
    fn set(mut self, c: &str, v: impl Into<SqlValue>) -> Self {
        self.0.columns.push((c.to_string(), v.into()));
        self
    }
    fn pose(mut self, prefix: &str, p: &Isometry3<f64>) -> Self {
        let t = p.translation.vector;
        let q = p.rotation.quaternion().coords;
        let values = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
        for (c, v) in super::tables::POSE.iter().zip(values) {
            self.0
                .columns
                .push((format!("{prefix}{c}"), SqlValue::Real(v)));
        }
        self
    }
    fn source(self, loc: &SourceLoc) -> Self {
        self.set("src_line", i64::from(loc.pos.line))
            .set("src_col", i64::from(loc.pos.col))
    }
}

/// Every row of a workstation.
pub fn rows(ws: &Workstation) -> Vec<Row> {
    let mut out = vec![
        RowBuilder::new("Workstation")
            .set("_NAME", ws.name.as_str())
            .set("source", ws.source.as_str())
            .set("length_unit", ws.units.length.as_str())
            .set("angle_unit", ws.units.angle.as_str())
            .set("weight_unit", ws.units.weight.as_str())
            .0,
    ];
    for o in ws.objects.values() {
        let (table, concrete) = class_table(&o.class);
        out.push(
            RowBuilder::new(table)
                .set("_NAME", o.name.as_str())
                .set("concrete_class", concrete)
                .set("sku", o.sku.clone())
                .pose("world_", &o.world_pose)
                .source(&o.loc)
                .0,
        );
        let located = o
            .primary
            .iter()
            .map(|l| ("primary", l))
            .chain(o.secondary.iter().map(|l| ("secondary", l)));
        for (ord, (role, l)) in located.enumerate() {
            out.push(location_row(&o.name, role, ord, l));
        }
        if let Some(s) = &o.shape {
            out.push(shape_row(&o.name, "object", s));
        }
        for (k, v) in &o.properties {
            out.push(
                RowBuilder::new("ObjectProperty")
                    .set("object", o.name.as_str())
                    .set("key", k.as_str())
                    .set("value", v.as_str())
                    .0,
            );
        }
    }
    sku_and_design_rows(ws, &mut out);
    for (ord, u) in ws.unmodelled.iter().enumerate() {
        out.push(
            RowBuilder::new("UnmodelledElement")
                .set("ord", ord as i64)
                .set("path", u.path.as_str())
                .source(&u.loc)
                .0,
        );
    }
    out
}

fn location_row(object: &str, role: &str, ord: usize, l: &PhysicalLocation) -> Row {
    RowBuilder::new("PhysicalLocation")
        .set("object", object)
        .set("role", role)
        .set("ord", ord as i64)
        .set("_NAME", l.name.as_str())
        .set("xsi_type", l.xsi_type.as_str())
        .set("kind", kind_text(l.kind))
        .set("ref_object", l.ref_object.as_str())
        .pose("", &l.pose)
        .source(&l.loc)
        .0
}

fn shape_row(owner: &str, owner_kind: &str, s: &Shape) -> Row {
    let b = RowBuilder::new("Shape")
        .set("owner", owner)
        .set("owner_kind", owner_kind);
    let (ty, l, w, h, d, top, names): (_, _, _, _, _, _, [Option<&str>; 3]) = match s {
        Shape::Boxy {
            length,
            width,
            height,
            has_top,
        } => (
            "Boxy",
            Some(*length),
            Some(*width),
            Some(*height),
            None,
            Some(*has_top),
            [None; 3],
        ),
        Shape::Cylindrical {
            diameter,
            height,
            has_top,
        } => (
            "Cylindrical",
            None,
            None,
            Some(*height),
            Some(*diameter),
            Some(*has_top),
            [None; 3],
        ),
        Shape::External {
            model_name,
            model_type,
            model_file,
        } => (
            "External",
            None,
            None,
            None,
            None,
            None,
            [
                Some(model_name.as_str()),
                Some(model_type.as_str()),
                Some(model_file.as_str()),
            ],
        ),
    };
    b.set("shape_type", ty)
        .set("length", l)
        .set("width", w)
        .set("height", h)
        .set("diameter", d)
        .set("has_top", top)
        .set("model_name", names[0])
        .set("model_type", names[1])
        .set("model_file", names[2])
        .0
}

fn sku_and_design_rows(ws: &Workstation, out: &mut Vec<Row>) {
    for s in ws.skus.values() {
        out.push(
            RowBuilder::new("StockKeepingUnit")
                .set("_NAME", s.name.as_str())
                .set("description", s.description.as_str())
                .set("weight", s.weight)
                .source(&s.loc)
                .0,
        );
        if let Some(shape) = &s.shape {
            out.push(shape_row(&s.name, "sku", shape));
        }
        for (ord, e) in s.end_effectors.iter().enumerate() {
            out.push(
                RowBuilder::new("SkuEndEffector")
                    .set("sku", s.name.as_str())
                    .set("ord", ord as i64)
                    .set("end_effector", e.as_str())
                    .0,
            );
        }
    }
    for d in ws.kit_designs.values() {
        out.push(
            RowBuilder::new("KitDesign")
                .set("_NAME", d.name.as_str())
                .set("kit_tray_sku", d.kit_tray_sku.as_str())
                .source(&d.loc)
                .0,
        );
        for (ord, p) in d.parts.iter().enumerate() {
            out.push(
                RowBuilder::new("PartRefAndPose")
                    .set("design", d.name.as_str())
                    .set("ord", ord as i64)
                    .set("_NAME", p.name.as_str())
                    .set("sku", p.sku.as_str())
                    .pose("", &p.pose)
                    .0,
            );
        }
    }
}
