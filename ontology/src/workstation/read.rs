//! Field readers shared by both file formats: numbers, poses and shapes, with positioned errors.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::error::WorkstationError;
use super::model::Shape;
use super::units::Scale;
use crate::xml::{Document, Element, SourceLoc};

/// Reads fields of one document, converting lengths with the document's scale.
pub struct FieldReader<'a> {
    /// The document read.
    pub doc: &'a Document,
    /// Its units.
    pub scale: Scale,
}

impl FieldReader<'_> {
    /// The location of an element.
    pub fn loc(&self, el: &Element) -> SourceLoc {
        self.doc.loc(el.pos)
    }

    /// The text of a required child, trimmed and non-empty.
    pub fn text<'e>(&self, el: &'e Element, child: &str) -> Result<&'e str, WorkstationError> {
        match el.child_text(child).map(str::trim) {
            Some(t) if !t.is_empty() => Ok(t),
            _ => Err(WorkstationError::Missing {
                loc: self.loc(el),
                element: el.name.clone(),
                child: child.to_string(),
            }),
        }
    }

    /// A required `Name`.
    pub fn name(&self, el: &Element) -> Result<String, WorkstationError> {
        self.text(el, "Name").map(str::to_string)
    }

    /// A required number.
    pub fn number(&self, el: &Element, child: &str) -> Result<f64, WorkstationError> {
        let t = self.text(el, child)?;
        t.parse::<f64>().map_err(|_| WorkstationError::BadValue {
            loc: self.loc(el.child(child).unwrap_or(el)),
            element: child.to_string(),
            problem: format!("`{t}` is not a number"),
        })
    }

    /// A required length, converted to metres.
    pub fn length(&self, el: &Element, child: &str) -> Result<f64, WorkstationError> {
        Ok(self.number(el, child)? * self.scale.length)
    }

    /// An optional boolean (`true`/`false`/`1`/`0`); absent means false.
    pub fn flag(&self, el: &Element, child: &str) -> Result<bool, WorkstationError> {
        match el.child_text(child).map(str::trim) {
            None | Some("false") | Some("0") => Ok(false),
            Some("true") | Some("1") => Ok(true),
            Some(other) => Err(WorkstationError::BadValue {
                loc: self.loc(el.child(child).unwrap_or(el)),
                element: child.to_string(),
                problem: format!("`{other}` is not a boolean"),
            }),
        }
    }

    /// The pose an element states with `Point`, `XAxis` and `ZAxis`, directly (2014) or inside
    /// a `Pose` wrapper (2017 APRS).
    pub fn pose(&self, el: &Element) -> Result<Isometry3<f64>, WorkstationError> {
        let holder = el.child("Pose").unwrap_or(el);
        let point = self.child(holder, "Point")?;
        let p = Point3::new(
            self.length(point, "X")?,
            self.length(point, "Y")?,
            self.length(point, "Z")?,
        );
        let x = self.axis(self.child(holder, "XAxis")?)?;
        let z = self.axis(self.child(holder, "ZAxis")?)?;
        let rotation = rotation_from_axes(x, z).ok_or_else(|| WorkstationError::BadValue {
            loc: self.loc(holder),
            element: holder.name.clone(),
            problem: "XAxis and ZAxis are zero or parallel".into(),
        })?;
        Ok(Isometry3::from_parts(
            Translation3::from(p.coords),
            rotation,
        ))
    }

    fn axis(&self, el: &Element) -> Result<Vector3<f64>, WorkstationError> {
        Ok(Vector3::new(
            self.number(el, "I")?,
            self.number(el, "J")?,
            self.number(el, "K")?,
        ))
    }

    /// A required child element.
    pub fn child<'e>(&self, el: &'e Element, child: &str) -> Result<&'e Element, WorkstationError> {
        el.child(child).ok_or_else(|| WorkstationError::Missing {
            loc: self.loc(el),
            element: el.name.clone(),
            child: child.to_string(),
        })
    }

    /// An `InternalShape` (Boxy or Cylindrical by `xsi:type`) or an `ExternalShape`.
    pub fn shape(&self, el: &Element) -> Result<Shape, WorkstationError> {
        if el.name == "ExternalShape" {
            return Ok(Shape::External {
                model_name: el.child_text("ModelName").unwrap_or("").to_string(),
                model_type: el
                    .child_text("ModelFormatName")
                    .or_else(|| el.child_text("ModelTypeName"))
                    .unwrap_or("")
                    .to_string(),
                model_file: self.text(el, "ModelFileName")?.to_string(),
            });
        }
        match el.xsi_type() {
            Some("BoxyShapeType") => Ok(Shape::Boxy {
                length: self.length(el, "Length")?,
                width: self.length(el, "Width")?,
                height: self.length(el, "Height")?,
                has_top: self.flag(el, "HasTop")?,
            }),
            Some("CylindricalShapeType") => Ok(Shape::Cylindrical {
                diameter: self.length(el, "Diameter")?,
                height: self.length(el, "Height")?,
                has_top: self.flag(el, "HasTop")?,
            }),
            other => Err(WorkstationError::BadValue {
                loc: self.loc(el),
                element: el.name.clone(),
                problem: format!("has unknown shape type {other:?}"),
            }),
        }
    }
}

/// The rotation whose x and z axes are the given directions (z kept, x made orthogonal to it).
pub fn rotation_from_axes(x: Vector3<f64>, z: Vector3<f64>) -> Option<UnitQuaternion<f64>> {
    let z = z.try_normalize(1e-12)?;
    let x = (x - z * x.dot(&z)).try_normalize(1e-12)?;
    let y = z.cross(&x);
    let m = Matrix3::from_columns(&[x, y, z]);
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(m),
    ))
}
