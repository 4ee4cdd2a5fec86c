//! The robot's work volume: the boxes its controlled point may reach.
//!
//! The ontology model does not carry `Robot/WorkVolume`, so it is read here from the same file
//! with the ontology crate's XML tree. The NIST files state it in the workstation frame (the
//! GearBox files make that plain: a robot at x = 200 mm with a volume up to x = 8000 mm). The
//! 2014 files (Init1 and friends) give a 2 m box around the origin that leaves every tray, table
//! and holder of the cell outside; [`VolumePolicy::CoverCell`] widens such a volume to the
//! cell's objects so that the cell can be worked at all, and says so in a warning.

use nalgebra::Point3;
use ontology::xml::{self, Element};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How far past the cell's objects a widened volume reaches, sideways and up.
pub const COVER_MARGIN: f64 = 0.5;

/// One axis-aligned box, in the workstation frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb3 {
    /// Lowest corner.
    pub min: [f64; 3],
    /// Highest corner.
    pub max: [f64; 3],
}

impl Aabb3 {
    /// Whether a point lies inside (boundary included).
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] - 1e-9 && p[i] <= self.max[i] + 1e-9)
    }

    /// The smallest box holding this one and a point.
    pub fn including(mut self, p: &Point3<f64>) -> Aabb3 {
        for i in 0..3 {
            self.min[i] = self.min[i].min(p[i]);
            self.max[i] = self.max[i].max(p[i]);
        }
        self
    }
}

/// The reachable region: a union of boxes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkVolume {
    /// The boxes; a point is reachable when it is in any of them.
    pub boxes: Vec<Aabb3>,
    /// Whether the file's volume was widened to cover the cell.
    pub widened: bool,
}

impl WorkVolume {
    /// The smallest box holding every box of the volume.
    pub fn bounds(&self) -> Option<Aabb3> {
        let mut boxes = self.boxes.iter();
        let first = *boxes.next()?;
        Some(boxes.fold(first, |acc, b| {
            acc.including(&Point3::from(b.min))
                .including(&Point3::from(b.max))
        }))
    }

    /// Whether the controlled point may go to `p`.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        self.boxes.iter().any(|b| b.contains(p))
    }
}

/// What to do when the file's work volume misses objects of the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum VolumePolicy {
    /// Use the file's boxes exactly.
    Exact,
    /// Widen the file's volume to every object position of the cell, plus [`COVER_MARGIN`].
    #[default]
    CoverCell,
}

/// Why the work volume could not be read.
#[derive(Debug, thiserror::Error)]
pub enum VolumeError {
    /// The file is not well-formed XML.
    #[error("reading the work volume: {0}")]
    Xml(#[from] xml::XmlError),
    /// A coordinate is missing or not a number.
    #[error("{file}:{pos}: WorkVolume {name}: {what}")]
    Bad {
        /// The file.
        file: String,
        /// Where the WorkVolume starts.
        pos: xml::Pos,
        /// The volume's name.
        name: String,
        /// What was wrong.
        what: String,
    },
}

/// The robot's WorkVolume boxes in a workstation file, in metres (empty if it declares none).
pub fn read_work_volume(path: &Path) -> Result<Vec<Aabb3>, VolumeError> {
    let doc = xml::parse_file(path)?;
    let scale = length_scale(doc.root.child_text("LengthUnit").unwrap_or("meter"));
    let mut boxes = Vec::new();
    for robot in descendants(&doc.root).filter(|e| e.name == "Robot") {
        for vol in robot.children_named("WorkVolume") {
            let bad = |what: String| VolumeError::Bad {
                file: doc.file.clone(),
                pos: vol.pos,
                name: vol.child_text("Name").unwrap_or("?").to_string(),
                what,
            };
            let corner = |tag: &str| -> Result<[f64; 3], VolumeError> {
                let p = vol.child(tag).ok_or_else(|| bad(format!("no {tag}")))?;
                let mut out = [0.0; 3];
                for (i, axis) in ["X", "Y", "Z"].iter().enumerate() {
                    let text = p
                        .child_text(axis)
                        .ok_or_else(|| bad(format!("{tag} has no {axis}")))?;
                    out[i] = text
                        .parse::<f64>()
                        .map_err(|e| bad(format!("{tag}/{axis} `{text}`: {e}")))?
                        * scale;
                }
                Ok(out)
            };
            boxes.push(Aabb3 {
                min: corner("MinimumPoint")?,
                max: corner("MaximumPoint")?,
            });
        }
    }
    Ok(boxes)
}

/// Build the volume the sim enforces from the file's boxes and the cell's object positions.
pub fn enforced_volume(
    file_boxes: Vec<Aabb3>,
    object_positions: &[Point3<f64>],
    policy: VolumePolicy,
) -> WorkVolume {
    let exact = WorkVolume {
        boxes: file_boxes,
        widened: false,
    };
    let missed = object_positions.iter().any(|p| !exact.contains(p));
    if policy == VolumePolicy::Exact || (!missed && !exact.boxes.is_empty()) {
        return exact;
    }
    let mut cover = exact.boxes.iter().fold(None::<Aabb3>, |acc, b| {
        let lo = Point3::from(b.min);
        let hi = Point3::from(b.max);
        Some(match acc {
            None => Aabb3 {
                min: b.min,
                max: b.max,
            },
            Some(a) => a.including(&lo).including(&hi),
        })
    });
    for p in object_positions {
        cover = Some(match cover {
            None => Aabb3 {
                min: p.coords.into(),
                max: p.coords.into(),
            },
            Some(a) => a.including(p),
        });
    }
    let Some(mut b) = cover else {
        return exact;
    };
    for i in 0..2 {
        b.min[i] -= COVER_MARGIN;
        b.max[i] += COVER_MARGIN;
    }
    b.max[2] += COVER_MARGIN;
    tracing::warn!(
        "the file's work volume leaves objects of the cell out of reach; widened to {:?}..{:?}",
        b.min,
        b.max
    );
    WorkVolume {
        boxes: vec![b],
        widened: true,
    }
}

/// Metres per unit of a NIST `LengthUnit`.
fn length_scale(unit: &str) -> f64 {
    match unit {
        "millimeter" => 0.001,
        "centimeter" => 0.01,
        "inch" => 0.0254,
        "foot" => 0.3048,
        _ => 1.0,
    }
}

fn descendants(e: &Element) -> Box<dyn Iterator<Item = &Element> + '_> {
    Box::new(
        e.children
            .iter()
            .flat_map(|c| std::iter::once(c).chain(descendants(c))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_volume_that_covers_the_cell_is_kept() {
        let b = Aabb3 {
            min: [0.0; 3],
            max: [10.0; 3],
        };
        let v = enforced_volume(
            vec![b],
            &[Point3::new(1.0, 1.0, 1.0)],
            VolumePolicy::CoverCell,
        );
        assert!(!v.widened && v.boxes == vec![b]);
    }

    #[test]
    fn a_volume_that_misses_the_cell_is_widened_with_a_margin() {
        let b = Aabb3 {
            min: [-1.0, -1.0, 0.0],
            max: [1.0, 1.0, 2.0],
        };
        let v = enforced_volume(
            vec![b],
            &[Point3::new(8.5, 1.0, 0.5)],
            VolumePolicy::CoverCell,
        );
        assert!(v.widened);
        assert!(v.contains(&Point3::new(8.9, 1.4, 0.5)));
        assert!(!v.contains(&Point3::new(9.1, 1.0, 0.5)));
        assert!(!v.contains(&Point3::new(0.0, 0.0, -0.1)));
    }

    #[test]
    fn exact_keeps_the_file_volume() {
        let b = Aabb3 {
            min: [-1.0, -1.0, 0.0],
            max: [1.0, 1.0, 2.0],
        };
        let v = enforced_volume(vec![b], &[Point3::new(8.5, 1.0, 0.5)], VolumePolicy::Exact);
        assert!(!v.contains(&Point3::new(8.5, 1.0, 0.5)));
    }
}
