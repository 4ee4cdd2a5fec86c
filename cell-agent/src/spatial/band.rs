//! The bands a relation between two sensed bodies is decided within: one on boundaries, for
//! RCC-8, and one on centres, for the cardinal directions, since noise moves them differently.

/// The bands relating two bodies, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bands {
    /// Band on separations and depths of boundaries (`rcc8::classify_measures`): a turn moves
    /// a boundary at its lever, so it grows with the bodies (`SensingTolerance::band`).
    pub boundary: f64,
    /// Dead zone on the offset of two centres along an axis, within which they are level: a
    /// turn leaves a centre where it is (`SensingTolerance::direction`).
    pub direction: f64,
}

impl Bands {
    /// One band for both, as geometry alone (benches, exact tests) wants.
    pub const fn uniform(band: f64) -> Bands {
        Bands {
            boundary: band,
            direction: band,
        }
    }
}

impl From<f64> for Bands {
    /// A single band is `Bands::uniform`.
    fn from(band: f64) -> Bands {
        Bands::uniform(band)
    }
}
