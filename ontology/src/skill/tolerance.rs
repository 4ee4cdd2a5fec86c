//! The sensing tolerance that measurable ISRs are decided within: the SystemConstants
//! `POSITION_TOLERANCE` (a length) and `ORIENTATION_TOLERANCE` (an angle), declared as data
//! so that a pushed constants document changes the band of every cell without a restart.
//!
//! How an engineer picks them from a camera's spec, for per-axis position noise `σp` and
//! rotation noise `σθ` (the angle about a random axis), and a false-alarm rate per check:
//!
//! - A relation compares the boundaries of two sensed bodies, each off by `σp` along any
//!   axis, so a signed separation is off by `√2·σp`. `POSITION_TOLERANCE = k·√2·σp`.
//! - A rotation error `θ` moves a boundary point at distance `ρ` from the body's centre by
//!   `θ·ρ`, of which the part along a contact normal has standard deviation `σθ·ρ/√3` (two
//!   of the three rotation components tilt a face). `ORIENTATION_TOLERANCE = k·σθ`.
//! - `k` comes from the false-alarm rate. A check reads a few independent coordinates (an ISR
//!   on three planes compares about four boundaries), and a Gaussian error leaves a band of
//!   `k·σ` with probability `2·(1 − Φ(k))`: for at most 1 false alarm in 1,000 checks over 4
//!   coordinates, `2·(1 − Φ(k)) ≤ 0.001 / 4`, so `k ≥ 3.66`; 3.3 suffices for one
//!   coordinate, 4 leaves room for a worse camera. The shipped constants take `k = 3.7` for
//!   σp = 2 mm and σθ = 5 mrad: `3.7·√2·2 mm = 10.5 mm` and `3.7·5 mrad = 18.5 mrad`.
//!
//! `DIRECTION_TOLERANCE` (a length) is the band of the cardinal directions (`z +`,
//! `Greater-Z`), which compare two centres, not two boundaries:
//!
//! - A turn about a body's centre does not move it, so a centre-to-centre offset along an
//!   axis is off by `√2·σp` alone. The band is the dead zone within which two centres count
//!   as level, and a direction holds when the offset exceeds it.
//! - A direction a skill asks of a correct world must survive: for the smallest true offset
//!   `d` a skill reads, `d − DIRECTION_TOLERANCE ≥ z·√2·σp`, with `z` for a one-sided error
//!   within a quarter of the budget above: `1 − Φ(z) ≤ 0.001 / 4`, `z ≥ 3.48`. NIST's
//!   smallest is an end effector standing on its holder's 1 mm plate, centres 12.0 mm apart:
//!   `DIRECTION_TOLERANCE ≤ 12 mm − 3.48·√2·2 mm = 2.2 mm`; the shipped value is 2 mm.
//! - It cannot be `k·√2·σp` like `POSITION_TOLERANCE`: at 10.5 mm that effector would read
//!   level in 29 % of sensings. The cost of the narrow band is that two centres truly level
//!   get a side from noise alone about half the time; no shipped ISR asks for level, and the
//!   RCC-8 terms beside each direction are what catch a misplaced body.
//!
//! A set with measurable ISRs must declare all three: without them there is no band to decide
//! contact in, and a silent default would be a guess about a camera nobody named.
//!
//! The final kit check (ARIAC's) asks whether each part lies within `SLOT_TOLERANCE` (a
//! length) of its design's slot, over the mean of `KIT_CHECK_SIGHTINGS` (an Integer) sightings:
//!
//! - The offset of a part from its slot is the difference of two sensed poses (the part's and
//!   the tray's, which places the slot), off by `√2·σp/√n` per axis for `n` sightings.
//! - A good kit must pass and a part 1 cm off must fail: with `s = √2·σp/√n`, the band `T`
//!   needs a 3-axis false alarm `P(|d| > T) ≤ 0.001` (the Maxwell tail: `T ≥ 4.0·s`) and a
//!   miss `Φ((T − 10 mm)/s) ≤ 0.001` (`T ≤ 10 mm − 3.1·s`). One sighting of a 2 mm camera
//!   (`s = 2.8 mm`) allows no band at all; eight (`s = 1.0 mm`) allow 4 to 6.9 mm. The shipped
//!   constants take 6 mm and 8 sightings.
//!
//! Both are optional: a set without them checks kits within the cell's configured band.

use super::basis::{Dimension, ValueType};
use super::error::{SkillError, SkillProblem};
use super::model::{IsrKind, SystemConstant};
use super::set::SkillSet;
use crate::xml::SourceLoc;

/// The SystemConstant holding the position band (a length).
pub const POSITION_TOLERANCE: &str = "POSITION_TOLERANCE";

/// The SystemConstant holding the orientation band (an angle).
pub const ORIENTATION_TOLERANCE: &str = "ORIENTATION_TOLERANCE";

/// The SystemConstant holding the cardinal directions' band on centre offsets (a length).
pub const DIRECTION_TOLERANCE: &str = "DIRECTION_TOLERANCE";

/// Every tolerance constant and the dimension its value has.
const CONSTANTS: [(&str, Dimension); 3] = [
    (POSITION_TOLERANCE, Dimension::Length),
    (ORIENTATION_TOLERANCE, Dimension::Angle),
    (DIRECTION_TOLERANCE, Dimension::Length),
];

/// The SystemConstant holding how far a finished kit's part may lie from its slot (a length).
pub const SLOT_TOLERANCE: &str = "SLOT_TOLERANCE";

/// The SystemConstant holding how many sightings the final kit check averages (an Integer).
pub const KIT_CHECK_SIGHTINGS: &str = "KIT_CHECK_SIGHTINGS";

/// How a finished kit is checked against its design, as a skill set declares it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KitCheck {
    /// How far a part may lie from its slot, metres.
    pub slot_tolerance: f64,
    /// How many sightings are averaged (at least 1).
    pub sightings: u32,
}

impl KitCheck {
    /// The set's kit check; `None` when it declares no `SLOT_TOLERANCE`.
    pub fn of(set: &SkillSet) -> Result<Option<KitCheck>, SkillError> {
        let Some(c) = set.constant(SLOT_TOLERANCE) else {
            return Ok(None);
        };
        let slot_tolerance = read(set, SLOT_TOLERANCE, Dimension::Length, &c.loc)?;
        let sightings = match set.constant(KIT_CHECK_SIGHTINGS) {
            None => 1,
            Some(s) => sightings(s).map_err(|why| {
                SkillError::new(
                    &s.loc,
                    SkillProblem::Tolerance(format!(
                        "SystemConstant `{KIT_CHECK_SIGHTINGS}` {why}"
                    )),
                )
            })?,
        };
        Ok(Some(KitCheck {
            slot_tolerance,
            sightings,
        }))
    }
}

/// A sighting count: an Integer from 1 to 100 (more only slows the check).
fn sightings(c: &SystemConstant) -> Result<u32, String> {
    if c.value_type != ValueType::Integer {
        return Err(format!("must be an Integer, not a {}", c.value_type));
    }
    let text = c.value.as_deref().ok_or("needs a value")?;
    match text.trim().parse::<u32>() {
        Ok(n) if (1..=100).contains(&n) => Ok(n),
        _ => Err(format!("has value `{text}`: a count from 1 to 100")),
    }
}

/// The sensing tolerance of a skill set, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingTolerance {
    /// Band on the separation of two sensed boundaries, metres (`k·√2·σp`).
    pub position: f64,
    /// Band on a sensed body's orientation, radians (`k·σθ`).
    pub orientation: f64,
    /// Band on the offset of two sensed centres along an axis, metres: the dead zone of the
    /// cardinal directions.
    pub direction: f64,
}

impl SensingTolerance {
    /// No band at all: exact comparison.
    pub const EXACT: SensingTolerance = SensingTolerance {
        position: 0.0,
        orientation: 0.0,
        direction: 0.0,
    };

    /// The band (metres) for relating two bodies whose boundaries lie at most `lever_a` and
    /// `lever_b` from their centres: the position band and each body's turn, added in
    /// quadrature as independent errors are.
    pub fn band(&self, lever_a: f64, lever_b: f64) -> f64 {
        let turned = self.orientation * lever_a.hypot(lever_b) / 3f64.sqrt();
        self.position.hypot(turned)
    }

    /// The set's tolerance, or why it has none usable.
    pub fn of(set: &SkillSet) -> Result<SensingTolerance, SkillError> {
        let needed_at = first_measurable(set).unwrap_or_default();
        Ok(SensingTolerance {
            position: read(set, POSITION_TOLERANCE, Dimension::Length, &needed_at)?,
            orientation: read(set, ORIENTATION_TOLERANCE, Dimension::Angle, &needed_at)?,
            direction: read(set, DIRECTION_TOLERANCE, Dimension::Length, &needed_at)?,
        })
    }
}

/// The problems of a set's tolerance constants: each declared one must be valid, and a set
/// with measurable ISRs must declare all of them.
pub(super) fn problems(set: &SkillSet) -> Vec<SkillError> {
    let needed_at = first_measurable(set);
    let mut out: Vec<SkillError> = CONSTANTS
        .into_iter()
        .filter(|(name, _)| needed_at.is_some() || set.constant(name).is_some())
        .filter_map(|(name, dim)| {
            read(set, name, dim, &needed_at.clone().unwrap_or_default()).err()
        })
        .collect();
    out.extend(KitCheck::of(set).err());
    out
}

/// Where the first measurable ISR is declared: what needs a band.
fn first_measurable(set: &SkillSet) -> Option<SourceLoc> {
    set.relations()
        .find(|r| matches!(r.kind, IsrKind::Measurable(_)))
        .map(|r| r.loc.clone())
}

/// A tolerance constant's value in SI units; `needed_at` locates the error if it is missing.
fn read(
    set: &SkillSet,
    name: &str,
    dim: Dimension,
    needed_at: &SourceLoc,
) -> Result<f64, SkillError> {
    let Some(c) = set.constant(name) else {
        return Err(SkillError::new(
            needed_at,
            SkillProblem::Tolerance(format!(
                "measurable ISRs are decided within the sensing tolerance, but no document \
                 declares SystemConstant `{name}` (a Real {dim:?} with a unit)"
            )),
        ));
    };
    value(c, dim).map_err(|why| {
        SkillError::new(
            &c.loc,
            SkillProblem::Tolerance(format!("SystemConstant `{name}` {why}")),
        )
    })
}

/// The constant's value in SI units, or what is wrong with it.
fn value(c: &SystemConstant, dim: Dimension) -> Result<f64, String> {
    if c.value_type != ValueType::Real {
        return Err(format!("must be a Real, not a {}", c.value_type));
    }
    let text = c.value.as_deref().ok_or("needs a value")?;
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("has value `{text}`, which is not a number"))?;
    if !v.is_finite() || v < 0.0 {
        return Err(format!("must be finite and non-negative, not {v}"));
    }
    match c.unit {
        Some(u) if u.dimension() == dim => Ok(u.to_si(v)),
        Some(u) => Err(format!("must be a {dim:?}, but its unit is `{u}`")),
        None => Err(format!("needs a unit of {dim:?} (`unit=\"...\"`)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_band_adds_the_turn_in_quadrature() {
        let t = SensingTolerance {
            position: 0.003,
            orientation: 0.004 * 3f64.sqrt(),
            direction: 0.002,
        };
        // Levers of 0.6 and 0.8 m: a hypotenuse of 1 m, turned by 4 mm.
        assert!((t.band(0.6, 0.8) - 0.005).abs() < 1e-12);
        assert_eq!(SensingTolerance::EXACT.band(1.0, 1.0), 0.0);
    }
}
