//! The RCC-8 relations, the planes and axes they are measured on, and the cardinal directions.

use std::fmt;

/// The RCC-8 relations, planes and axes are the ontology's own, so that what a skill names is
/// what is measured.
pub use ontology::skill::basis::{Axis, Plane, Rcc8};

/// SOAP's cardinal direction relations of `a` relative to `b`: `Greater-Z(a, b)` says `a`'s
/// centre lies more than the tolerance above `b`'s (skill documents write it `z +`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CardinalDirection {
    /// `Greater-X`: `a` is on the +x side of `b`.
    GreaterX,
    /// `Smaller-X`: `a` is on the -x side of `b`.
    SmallerX,
    /// `Greater-Y`: `a` is on the +y side of `b`.
    GreaterY,
    /// `Smaller-Y`: `a` is on the -y side of `b`.
    SmallerY,
    /// `Greater-Z`: `a` is above `b`.
    GreaterZ,
    /// `Smaller-Z`: `a` is below `b`.
    SmallerZ,
}

impl CardinalDirection {
    /// The direction `a` lies in from `b` along `axis`: the greater side if `greater`.
    pub fn along(axis: Axis, greater: bool) -> CardinalDirection {
        match (axis, greater) {
            (Axis::X, true) => CardinalDirection::GreaterX,
            (Axis::X, false) => CardinalDirection::SmallerX,
            (Axis::Y, true) => CardinalDirection::GreaterY,
            (Axis::Y, false) => CardinalDirection::SmallerY,
            (Axis::Z, true) => CardinalDirection::GreaterZ,
            (Axis::Z, false) => CardinalDirection::SmallerZ,
        }
    }

    /// The SOAP class name, e.g. `Greater-Z`.
    pub fn name(self) -> &'static str {
        match self {
            CardinalDirection::GreaterX => "Greater-X",
            CardinalDirection::SmallerX => "Smaller-X",
            CardinalDirection::GreaterY => "Greater-Y",
            CardinalDirection::SmallerY => "Smaller-Y",
            CardinalDirection::GreaterZ => "Greater-Z",
            CardinalDirection::SmallerZ => "Smaller-Z",
        }
    }
}

impl fmt::Display for CardinalDirection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Classifies two closed intervals `[a0, a1]` and `[b0, b1]` with contact tolerance `tol`.
///
/// This is the one-dimensional case of `region::classify`, with the same rules: a gap or an
/// overlap of at most `tol` is EC, and boundaries within `tol` of each other count as touching.
pub fn classify_intervals(a: [f64; 2], b: [f64; 2], tol: f64) -> Rcc8 {
    let m = Measures::of_intervals(a, b);
    classify_measures(m.separation, m.a_in_b, m.b_in_a, tol)
}

/// What RCC-8 is decided from: the signed separation of two regions and how deep each lies
/// inside the other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Measures {
    /// The gap, or minus the penetration depth.
    pub separation: f64,
    /// Least distance of `a`'s boundary inside `b`'s (negative if `a` sticks out).
    pub a_in_b: f64,
    /// Least distance of `b`'s boundary inside `a`'s.
    pub b_in_a: f64,
}

impl Measures {
    /// The measures of two intervals.
    pub(crate) fn of_intervals(a: [f64; 2], b: [f64; 2]) -> Measures {
        Measures {
            separation: (b[0] - a[1]).max(a[0] - b[1]),
            a_in_b: (a[0] - b[0]).min(b[1] - a[1]),
            b_in_a: (b[0] - a[0]).min(a[1] - b[1]),
        }
    }

    /// The exact measures of two axis-aligned rectangles, from those of their sides.
    pub(crate) fn of_rectangles(u: Measures, v: Measures) -> Measures {
        let separation = if u.separation > 0.0 || v.separation > 0.0 {
            u.separation.max(0.0).hypot(v.separation.max(0.0))
        } else {
            u.separation.max(v.separation)
        };
        Measures {
            separation,
            a_in_b: u.a_in_b.min(v.a_in_b),
            b_in_a: u.b_in_a.min(v.b_in_a),
        }
    }

    /// The RCC-8 relation these measures give at tolerance `tol`.
    pub(crate) fn classify(self, tol: f64) -> Rcc8 {
        classify_measures(self.separation, self.a_in_b, self.b_in_a, tol)
    }
}

/// The shared decision rule, from the signed separation of the regions (negative when they
/// overlap: minus the penetration depth) and the depth of each inside the other, within the
/// band `band` (metres, `SensingTolerance::band`: the sensing accuracy, so that noise within
/// it never flips a relation across a boundary).
///
/// With separation `d`, depths `a_in_b` and `b_in_a` (the least distance of one region's
/// boundary inside the other's, negative where it sticks out) and band `ε`:
///
/// 1. `d > ε`: DC. A gap of at most `ε` is no gap.
/// 2. `a_in_b ≥ −ε` and `b_in_a ≥ −ε`: EQ (each inside the other within the band).
/// 3. `a_in_b ≥ −ε`: `a` is a part; TPP if `a_in_b ≤ ε` (a boundary within the band of
///    `b`'s is tangential: the tangential reading wins on the boundary), else NTPP. Likewise
///    TPPi / NTPPi for `b_in_a`.
/// 4. Otherwise EC if `|d| ≤ ε`, else PO.
///
/// A part reading (2, 3) is taken within the band only if it fits the measures at least as
/// well as contact does: when `|d| ≤ ε` the region sticking out least (`max(0, −depth)`)
/// must stick out no more than `|d|`. A 1 mm plate inside a box, flush with its side, is
/// then a part (it sticks out 0, is sunk 1 mm), and the same plate lying on a table top is
/// EC (it sticks out 1 mm, touches at 0): for a region thinner than the band both readings
/// are within it, and the nearer one is taken.
///
/// Every test is inclusive at `±ε`: a measure exactly on the band's edge is inside it.
pub(crate) fn classify_measures(separation: f64, a_in_b: f64, b_in_a: f64, band: f64) -> Rcc8 {
    if separation > band {
        return Rcc8::Dc;
    }
    let touching = separation >= -band;
    // A depth admits a part reading if within the band, and, where contact is also within
    // it, if it is no worse a fit than contact.
    let part = |depth: f64| depth >= -band && (!touching || (-depth).max(0.0) <= separation.abs());
    match (part(a_in_b), part(b_in_a)) {
        (true, true) => Rcc8::Eq,
        (true, false) if a_in_b <= band => Rcc8::Tpp,
        (true, false) => Rcc8::Ntpp,
        (false, true) if b_in_a <= band => Rcc8::Tppi,
        (false, true) => Rcc8::Ntppi,
        (false, false) if touching => Rcc8::Ec,
        (false, false) => Rcc8::Po,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-3;

    #[test]
    fn intervals_cover_all_eight_relations() {
        assert_eq!(classify_intervals([0.0, 1.0], [2.0, 3.0], TOL), Rcc8::Dc);
        assert_eq!(classify_intervals([0.0, 1.0], [1.0, 3.0], TOL), Rcc8::Ec);
        assert_eq!(classify_intervals([0.0, 1.5], [1.0, 3.0], TOL), Rcc8::Po);
        assert_eq!(classify_intervals([1.0, 3.0], [1.0, 3.0], TOL), Rcc8::Eq);
        assert_eq!(classify_intervals([1.0, 2.0], [1.0, 3.0], TOL), Rcc8::Tpp);
        assert_eq!(classify_intervals([1.5, 2.0], [1.0, 3.0], TOL), Rcc8::Ntpp);
        assert_eq!(classify_intervals([1.0, 3.0], [1.0, 2.0], TOL), Rcc8::Tppi);
        assert_eq!(classify_intervals([1.0, 3.0], [1.5, 2.0], TOL), Rcc8::Ntppi);
    }

    #[test]
    fn interval_tolerance_edges() {
        // A gap just inside the tolerance touches; just outside does not.
        assert_eq!(classify_intervals([0.0, 1.0], [1.0009, 2.0], TOL), Rcc8::Ec);
        assert_eq!(classify_intervals([0.0, 1.0], [1.0011, 2.0], TOL), Rcc8::Dc);
        // So does an overlap.
        assert_eq!(classify_intervals([0.0, 1.0], [0.9991, 2.0], TOL), Rcc8::Ec);
        assert_eq!(classify_intervals([0.0, 1.0], [0.9989, 2.0], TOL), Rcc8::Po);
        // Ends within the tolerance are equal.
        assert_eq!(
            classify_intervals([0.0, 1.0], [0.0005, 0.9995], TOL),
            Rcc8::Eq
        );
    }

    /// A band and a step that are exact in binary, so that "exactly at the edge" is exact.
    const E: f64 = 0.25;
    const D: f64 = 1.0 / 1024.0;
    /// Far outside the other region: no part reading.
    const OUT: f64 = -1.0;
    /// Overlapping deeply: no contact reading.
    const DEEP: f64 = -1.0;

    #[test]
    fn a_gap_up_to_the_band_is_contact() {
        assert_eq!(classify_measures(E + D, OUT, OUT, E), Rcc8::Dc);
        assert_eq!(classify_measures(E, OUT, OUT, E), Rcc8::Ec);
        assert_eq!(classify_measures(E - D, OUT, OUT, E), Rcc8::Ec);
    }

    #[test]
    fn an_overlap_up_to_the_band_is_contact() {
        assert_eq!(classify_measures(-E + D, OUT, OUT, E), Rcc8::Ec);
        assert_eq!(classify_measures(-E, OUT, OUT, E), Rcc8::Ec);
        assert_eq!(classify_measures(-E - D, OUT, OUT, E), Rcc8::Po);
    }

    #[test]
    fn a_boundary_within_the_band_inside_is_tangential() {
        assert_eq!(classify_measures(DEEP, E - D, OUT, E), Rcc8::Tpp);
        assert_eq!(classify_measures(DEEP, E, OUT, E), Rcc8::Tpp);
        assert_eq!(classify_measures(DEEP, E + D, OUT, E), Rcc8::Ntpp);
        assert_eq!(classify_measures(DEEP, OUT, E - D, E), Rcc8::Tppi);
        assert_eq!(classify_measures(DEEP, OUT, E, E), Rcc8::Tppi);
        assert_eq!(classify_measures(DEEP, OUT, E + D, E), Rcc8::Ntppi);
    }

    #[test]
    fn sticking_out_up_to_the_band_is_still_a_tangential_part() {
        assert_eq!(classify_measures(DEEP, -E + D, OUT, E), Rcc8::Tpp);
        assert_eq!(classify_measures(DEEP, -E, OUT, E), Rcc8::Tpp);
        assert_eq!(classify_measures(DEEP, -E - D, OUT, E), Rcc8::Po);
        assert_eq!(classify_measures(DEEP, OUT, -E + D, E), Rcc8::Tppi);
        assert_eq!(classify_measures(DEEP, OUT, -E, E), Rcc8::Tppi);
        assert_eq!(classify_measures(DEEP, OUT, -E - D, E), Rcc8::Po);
    }

    #[test]
    fn boundaries_within_the_band_on_both_sides_are_equal() {
        for (a, b) in [(E, -E), (-E, E), (-E + D, E - D), (0.0, 0.0)] {
            assert_eq!(classify_measures(DEEP, a, b, E), Rcc8::Eq, "{a} {b}");
        }
        assert_eq!(classify_measures(DEEP, -E - D, -E, E), Rcc8::Tppi);
        assert_eq!(classify_measures(DEEP, -E, -E - D, E), Rcc8::Tpp);
    }

    #[test]
    fn a_region_thinner_than_the_band_takes_the_nearer_reading() {
        // Sunk 1/8 into the other, flush with its side: a part.
        assert_eq!(classify_measures(-E / 2.0, 0.0, OUT, E), Rcc8::Tpp);
        // Touching it, sticking out by its whole 1/8: contact.
        assert_eq!(classify_measures(0.0, -E / 2.0, OUT, E), Rcc8::Ec);
        // A tie goes to the part.
        assert_eq!(classify_measures(-E / 2.0, -E / 2.0, OUT, E), Rcc8::Tpp);
    }

    #[test]
    fn a_zero_band_is_exact_comparison() {
        assert_eq!(classify_measures(D, OUT, OUT, 0.0), Rcc8::Dc);
        assert_eq!(classify_measures(0.0, OUT, OUT, 0.0), Rcc8::Ec);
        assert_eq!(classify_measures(-D, OUT, OUT, 0.0), Rcc8::Po);
        assert_eq!(classify_measures(DEEP, 0.0, OUT, 0.0), Rcc8::Tpp);
        assert_eq!(classify_measures(DEEP, D, OUT, 0.0), Rcc8::Ntpp);
    }

    #[test]
    fn inverse_swaps_the_proper_parts() {
        assert_eq!(Rcc8::Tpp.inverse(), Rcc8::Tppi);
        assert_eq!(Rcc8::Ntppi.inverse(), Rcc8::Ntpp);
        assert_eq!(Rcc8::Ec.inverse(), Rcc8::Ec);
    }
}
