//! Measurable ISRs as skill documents write them (`ontology::skill::SpatialExpr`): their
//! truth on a measured `Relation`, and the region a target can lie in for them to hold, which
//! the spatial index turns into its broad-phase query.

use ontology::skill::SpatialExpr;
use ontology::skill::basis;

use super::band::Bands;
use super::rcc8::{CardinalDirection, Rcc8};
use super::relation::Relation;

impl CardinalDirection {
    /// The direction a skill document writes as an axis and a sign (`z +` is `Greater-Z`).
    pub fn from_skill(axis: basis::Axis, sign: basis::Sign) -> CardinalDirection {
        CardinalDirection::along(axis, sign == basis::Sign::Plus)
    }
}

/// Whether a skill's spatial expression holds of the reference and target whose relation
/// (`relate(reference, target, bands)`) is `r`.
pub fn holds(expr: &SpatialExpr, r: &Relation) -> bool {
    match expr {
        SpatialExpr::Rcc8 {
            relation, plane, ..
        } => r.plane(*plane) == *relation,
        SpatialExpr::Direction { axis, sign, .. } => {
            r.is(CardinalDirection::from_skill(*axis, *sign))
        }
        SpatialExpr::And(all) => all.iter().all(|e| holds(e, r)),
        SpatialExpr::Or(any) => any.iter().any(|e| holds(e, r)),
        SpatialExpr::Not(e) => !holds(e, r),
    }
}

/// Per world axis, the interval a target's extent must meet for an expression to be able to
/// hold; infinite ends are unbounded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach(pub [[f64; 2]; 3]);

impl Reach {
    /// Anywhere at all.
    pub const EVERYWHERE: Reach = Reach([[f64::NEG_INFINITY, f64::INFINITY]; 3]);

    /// Whether some axis is bounded, so that a broad phase can prune.
    pub fn is_bounded(&self) -> bool {
        self.0
            .iter()
            .any(|[lo, hi]| lo.is_finite() || hi.is_finite())
    }

    /// Both reaches at once.
    fn intersect(self, other: Reach) -> Reach {
        Reach(std::array::from_fn(|i| {
            [
                self.0[i][0].max(other.0[i][0]),
                self.0[i][1].min(other.0[i][1]),
            ]
        }))
    }

    /// Either reach (the box around both).
    fn hull(self, other: Reach) -> Reach {
        Reach(std::array::from_fn(|i| {
            [
                self.0[i][0].min(other.0[i][0]),
                self.0[i][1].max(other.0[i][1]),
            ]
        }))
    }
}

/// Where a target can be for `expr` to hold of it and a reference with world extents
/// `reference`.
///
/// Any relation but DC on a plane puts the target within the boundary band of the reference
/// along both of the plane's axes; a direction bounds the target's centre, hence its near end,
/// to one side of the reference's centre, beyond the direction band. Negations are pushed inwards (`Not DC` bounds, `Not EC`
/// does not), `And` intersects and `Or` takes the hull. So soap.owl's literal
/// `EC xy ∨ EC xz ∨ EC yz` reaches everywhere, and only the guarded form can be pruned.
pub fn reach(expr: &SpatialExpr, reference: &[[f64; 2]; 3], bands: impl Into<Bands>) -> Reach {
    reach_signed(expr, true, reference, bands.into())
}

/// `reach` of `expr` if `positive`, else of its negation.
fn reach_signed(expr: &SpatialExpr, positive: bool, e: &[[f64; 2]; 3], bands: Bands) -> Reach {
    match expr {
        SpatialExpr::Rcc8 {
            relation, plane, ..
        } => {
            // The relation holds (positive) or one of the other seven does (negated); only
            // when DC is excluded are the shadows bound to meet.
            let excludes_dc = (*relation == Rcc8::Dc) != positive;
            if !excludes_dc {
                return Reach::EVERYWHERE;
            }
            let mut r = Reach::EVERYWHERE;
            for i in plane.axes() {
                r.0[i] = [e[i][0] - bands.boundary, e[i][1] + bands.boundary];
            }
            r
        }
        SpatialExpr::Direction { axis, sign, .. } if positive => {
            let i = axis.index();
            let centre = (e[i][0] + e[i][1]) / 2.0;
            let mut r = Reach::EVERYWHERE;
            // The reference on the + side: the target's centre, so its lower end, is below.
            r.0[i] = match sign {
                basis::Sign::Plus => [f64::NEG_INFINITY, centre - bands.direction],
                basis::Sign::Minus => [centre + bands.direction, f64::INFINITY],
            };
            r
        }
        SpatialExpr::Direction { .. } => Reach::EVERYWHERE,
        SpatialExpr::And(all) => combine(all, positive, e, bands, positive),
        SpatialExpr::Or(any) => combine(any, positive, e, bands, !positive),
        SpatialExpr::Not(inner) => reach_signed(inner, !positive, e, bands),
    }
}

/// The reaches of `parts` (each negated unless `positive`), intersected if `meet`, else
/// hulled.
fn combine(
    parts: &[SpatialExpr],
    positive: bool,
    e: &[[f64; 2]; 3],
    bands: Bands,
    meet: bool,
) -> Reach {
    let mut reaches = parts.iter().map(|p| reach_signed(p, positive, e, bands));
    let Some(first) = reaches.next() else {
        // An empty And holds everywhere; an empty Or nowhere, but a hull of nothing is
        // safest read as everywhere too.
        return Reach::EVERYWHERE;
    };
    reaches.fold(
        first,
        |acc, r| if meet { acc.intersect(r) } else { acc.hull(r) },
    )
}
