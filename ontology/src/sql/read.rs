//! A workstation from rows: the inverse of [`super::rows`].

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::collections::BTreeMap;

use super::tables::CLASS_TABLES;
use super::value::{Row, SqlValue};
use crate::workstation::*;
use crate::xml::{Pos, SourceLoc};

/// Rows that do not make a workstation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SqlError {
    /// There is no (or more than one) `Workstation` row.
    #[error("expected one Workstation row, found {0}")]
    Workstations(usize),
    /// A row lacks a column, or the column holds the wrong kind of value.
    #[error("table {table}: column {column} is missing or not {expected}")]
    Column {
        /// The table.
        table: String,
        /// The column.
        column: String,
        /// What it should hold.
        expected: &'static str,
    },
    /// A row refers to an object, SKU or design no row defines.
    #[error("table {table}: `{name}` names no {expected}")]
    Dangling {
        /// The table.
        table: String,
        /// The name.
        name: String,
        /// What it should name.
        expected: &'static str,
    },
    /// A row of a table this schema does not have.
    #[error("unknown table {0}")]
    UnknownTable(String),
    /// A value outside its column's domain (e.g. an unknown location kind).
    #[error("table {table}: `{value}` is not a valid {column}")]
    Value {
        /// The table.
        table: String,
        /// The column.
        column: String,
        /// The value.
        value: String,
    },
}

fn missing(r: &Row, c: &str, expected: &'static str) -> SqlError {
    SqlError::Column {
        table: r.table.clone(),
        column: c.to_string(),
        expected,
    }
}

fn text(r: &Row, c: &str) -> Result<String, SqlError> {
    match r.get(c) {
        Some(SqlValue::Text(t)) => Ok(t.clone()),
        _ => Err(missing(r, c, "text")),
    }
}

fn opt_text(r: &Row, c: &str) -> Result<Option<String>, SqlError> {
    match r.get(c) {
        None | Some(SqlValue::Null) => Ok(None),
        _ => text(r, c).map(Some),
    }
}

fn real(r: &Row, c: &str) -> Result<f64, SqlError> {
    match r.get(c) {
        Some(SqlValue::Real(v)) => Ok(*v),
        Some(SqlValue::Integer(i)) => Ok(*i as f64),
        _ => Err(missing(r, c, "a number")),
    }
}

fn opt_real(r: &Row, c: &str) -> Result<Option<f64>, SqlError> {
    match r.get(c) {
        None | Some(SqlValue::Null) => Ok(None),
        _ => real(r, c).map(Some),
    }
}

fn int(r: &Row, c: &str) -> Result<i64, SqlError> {
    match r.get(c) {
        Some(SqlValue::Integer(i)) => Ok(*i),
        _ => Err(missing(r, c, "an integer")),
    }
}

fn pose(r: &Row, prefix: &str) -> Result<Isometry3<f64>, SqlError> {
    let v = |c: &str| real(r, &format!("{prefix}{c}"));
    let q = Quaternion::new(v("qw")?, v("qi")?, v("qj")?, v("qk")?);
    // Stored from a unit quaternion: renormalising would change the last bits.
    Ok(Isometry3::from_parts(
        Translation3::new(v("x")?, v("y")?, v("z")?),
        UnitQuaternion::new_unchecked(q),
    ))
}

fn loc(r: &Row, file: &str) -> Result<SourceLoc, SqlError> {
    let n = |c: &str| int(r, c).map(|v| u32::try_from(v).unwrap_or(0));
    Ok(SourceLoc {
        file: file.to_string(),
        pos: Pos {
            line: n("src_line")?,
            col: n("src_col")?,
        },
    })
}

/// The workstation the rows describe.
pub fn workstation_from_rows(rows: &[Row]) -> Result<Workstation, SqlError> {
    let by_table = |t: &'static str| rows.iter().filter(move |r| r.table == t);
    for r in rows {
        let known = CLASS_TABLES.contains(&r.table.as_str())
            || super::tables::tables().iter().any(|t| t.name == r.table);
        if !known {
            return Err(SqlError::UnknownTable(r.table.clone()));
        }
    }
    let heads: Vec<&Row> = by_table("Workstation").collect();
    let [head] = heads.as_slice() else {
        return Err(SqlError::Workstations(heads.len()));
    };
    let file = text(head, "source")?;
    let mut ws = Workstation {
        name: text(head, "_NAME")?,
        source: file.clone(),
        units: DeclaredUnits {
            length: text(head, "length_unit")?,
            angle: text(head, "angle_unit")?,
            weight: text(head, "weight_unit")?,
        },
        objects: BTreeMap::new(),
        skus: BTreeMap::new(),
        kit_designs: BTreeMap::new(),
        unmodelled: Vec::new(),
    };
    for table in CLASS_TABLES {
        for r in by_table(table) {
            let o = object(r, table, &file)?;
            ws.objects.insert(o.name.clone(), o);
        }
    }
    attach_locations(&mut ws, by_table("PhysicalLocation"), &file)?;
    attach_properties(&mut ws, by_table("ObjectProperty"))?;
    read_skus_and_designs(&mut ws, rows, &file)?;
    attach_shapes(&mut ws, by_table("Shape"))?;
    let mut unmodelled: Vec<(i64, UnmodelledElement)> = Vec::new();
    for r in by_table("UnmodelledElement") {
        unmodelled.push((
            int(r, "ord")?,
            UnmodelledElement {
                path: text(r, "path")?,
                loc: loc(r, &file)?,
            },
        ));
    }
    unmodelled.sort_by_key(|(o, _)| *o);
    ws.unmodelled = unmodelled.into_iter().map(|(_, u)| u).collect();
    Ok(ws)
}

fn object(r: &Row, table: &str, file: &str) -> Result<SolidObject, SqlError> {
    let concrete = opt_text(r, "concrete_class")?;
    let class = match (table, concrete) {
        ("EndEffector", Some(t)) => ObjectClass::EndEffector(t),
        ("OtherSolidObject", Some(t)) => ObjectClass::Other(t),
        ("EndEffector" | "OtherSolidObject", None) => {
            return Err(missing(r, "concrete_class", "text"));
        }
        (t, _) => class_named(t),
    };
    Ok(SolidObject {
        name: text(r, "_NAME")?,
        class,
        primary: None,
        secondary: Vec::new(),
        world_pose: pose(r, "world_")?,
        sku: opt_text(r, "sku")?,
        shape: None,
        properties: BTreeMap::new(),
        loc: loc(r, file)?,
    })
}

fn object_mut<'a>(
    ws: &'a mut Workstation,
    r: &Row,
    col: &str,
) -> Result<&'a mut SolidObject, SqlError> {
    let name = text(r, col)?;
    ws.objects.get_mut(&name).ok_or(SqlError::Dangling {
        table: r.table.clone(),
        name,
        expected: "object",
    })
}

fn attach_locations<'a>(
    ws: &mut Workstation,
    rows: impl Iterator<Item = &'a Row>,
    file: &str,
) -> Result<(), SqlError> {
    let mut sorted: Vec<&Row> = rows.collect();
    sorted.sort_by_key(|r| int(r, "ord").unwrap_or(0));
    for r in sorted {
        let kind_name = text(r, "kind")?;
        let kind = match kind_name.as_str() {
            "Pose" => LocationKind::Pose,
            "RelativeIn" => LocationKind::RelativeIn,
            "RelativeOn" => LocationKind::RelativeOn,
            "Relative" => LocationKind::Relative,
            _ => {
                return Err(SqlError::Value {
                    table: r.table.clone(),
                    column: "kind".into(),
                    value: kind_name,
                });
            }
        };
        let l = PhysicalLocation {
            name: text(r, "_NAME")?,
            xsi_type: text(r, "xsi_type")?,
            kind,
            ref_object: text(r, "ref_object")?,
            pose: pose(r, "")?,
            loc: loc(r, file)?,
        };
        let role = text(r, "role")?;
        let o = object_mut(ws, r, "object")?;
        match role.as_str() {
            "primary" => o.primary = Some(l),
            "secondary" => o.secondary.push(l),
            _ => {
                return Err(SqlError::Value {
                    table: r.table.clone(),
                    column: "role".into(),
                    value: role,
                });
            }
        }
    }
    Ok(())
}

fn attach_properties<'a>(
    ws: &mut Workstation,
    rows: impl Iterator<Item = &'a Row>,
) -> Result<(), SqlError> {
    for r in rows {
        let (k, v) = (text(r, "key")?, text(r, "value")?);
        object_mut(ws, r, "object")?.properties.insert(k, v);
    }
    Ok(())
}

fn shape(r: &Row) -> Result<Shape, SqlError> {
    let need = |c: &str| real(r, c);
    let top = || opt_real(r, "has_top").map(|t| t == Some(1.0));
    let ty = text(r, "shape_type")?;
    Ok(match ty.as_str() {
        "Boxy" => Shape::Boxy {
            length: need("length")?,
            width: need("width")?,
            height: need("height")?,
            has_top: top()?,
        },
        "Cylindrical" => Shape::Cylindrical {
            diameter: need("diameter")?,
            height: need("height")?,
            has_top: top()?,
        },
        "External" => Shape::External {
            model_name: text(r, "model_name")?,
            model_type: text(r, "model_type")?,
            model_file: text(r, "model_file")?,
        },
        _ => {
            return Err(SqlError::Value {
                table: r.table.clone(),
                column: "shape_type".into(),
                value: ty,
            });
        }
    })
}

fn attach_shapes<'a>(
    ws: &mut Workstation,
    rows: impl Iterator<Item = &'a Row>,
) -> Result<(), SqlError> {
    for r in rows {
        let s = shape(r)?;
        let owner = text(r, "owner")?;
        let dangling = |expected| SqlError::Dangling {
            table: r.table.clone(),
            name: owner.clone(),
            expected,
        };
        match text(r, "owner_kind")?.as_str() {
            "sku" => {
                ws.skus
                    .get_mut(&owner)
                    .ok_or_else(|| dangling("SKU"))?
                    .shape = Some(s)
            }
            _ => {
                ws.objects
                    .get_mut(&owner)
                    .ok_or_else(|| dangling("object"))?
                    .shape = Some(s)
            }
        }
    }
    Ok(())
}

fn read_skus_and_designs(ws: &mut Workstation, rows: &[Row], file: &str) -> Result<(), SqlError> {
    for r in rows.iter().filter(|r| r.table == "StockKeepingUnit") {
        let name = text(r, "_NAME")?;
        ws.skus.insert(
            name.clone(),
            StockKeepingUnit {
                name,
                description: text(r, "description")?,
                shape: None,
                weight: opt_real(r, "weight")?,
                end_effectors: Vec::new(),
                loc: loc(r, file)?,
            },
        );
    }
    let ordered = |table: &str| -> Result<Vec<(i64, &Row)>, SqlError> {
        let mut v = Vec::new();
        for r in rows.iter().filter(|r| r.table == table) {
            v.push((int(r, "ord")?, r));
        }
        v.sort_by_key(|(o, _)| *o);
        Ok(v)
    };
    for (_, r) in ordered("SkuEndEffector")? {
        let sku = text(r, "sku")?;
        let e = text(r, "end_effector")?;
        let s = ws.skus.get_mut(&sku).ok_or(SqlError::Dangling {
            table: r.table.clone(),
            name: sku,
            expected: "SKU",
        })?;
        s.end_effectors.push(e);
    }
    for r in rows.iter().filter(|r| r.table == "KitDesign") {
        let name = text(r, "_NAME")?;
        let design = KitDesign {
            name: name.clone(),
            kit_tray_sku: text(r, "kit_tray_sku")?,
            parts: Vec::new(),
            loc: loc(r, file)?,
        };
        ws.kit_designs.insert(name, design);
    }
    for (_, r) in ordered("PartRefAndPose")? {
        let d = text(r, "design")?;
        let part = PartRefAndPose {
            name: text(r, "_NAME")?,
            sku: text(r, "sku")?,
            pose: pose(r, "")?,
        };
        let design = ws.kit_designs.get_mut(&d).ok_or(SqlError::Dangling {
            table: r.table.clone(),
            name: d,
            expected: "kit design",
        })?;
        design.parts.push(part);
    }
    Ok(())
}
