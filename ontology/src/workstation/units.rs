//! Unit conversion: the model is in metres and radians whatever the file declared.

use super::error::WorkstationError;
use crate::xml::SourceLoc;

/// Metres per declared length unit (the units of `kittingWorkstation.xsd`'s LengthUnitType).
pub fn metres_per(unit: &str, loc: &SourceLoc) -> Result<f64, WorkstationError> {
    match unit {
        "" | "meter" | "metre" => Ok(1.0),
        "millimeter" | "millimetre" => Ok(0.001),
        "inch" => Ok(0.0254),
        other => Err(WorkstationError::UnknownUnit {
            loc: loc.clone(),
            kind: "length",
            unit: other.to_string(),
        }),
    }
}

/// Radians per declared angle unit.
pub fn radians_per(unit: &str, loc: &SourceLoc) -> Result<f64, WorkstationError> {
    match unit {
        "" | "radian" => Ok(1.0),
        "degree" => Ok(std::f64::consts::PI / 180.0),
        other => Err(WorkstationError::UnknownUnit {
            loc: loc.clone(),
            kind: "angle",
            unit: other.to_string(),
        }),
    }
}

/// The scale factors a file's units imply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Metres per file length unit.
    pub length: f64,
    /// Radians per file angle unit (poses use axis vectors, so only scalar angles need it).
    pub angle: f64,
}
