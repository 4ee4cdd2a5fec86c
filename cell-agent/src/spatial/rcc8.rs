//! The RCC-8 relations, the planes and axes they are measured on, and the cardinal directions.

use std::fmt;

/// The RCC-8 relations are the ontology's own, so that what a skill names is what is measured.
pub use ontology::skill::basis::Rcc8;

/// A world coordinate plane onto which both regions are projected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Plane {
    /// The horizontal plane (seen from above): footprints.
    Xy,
    /// The vertical plane seen along y.
    Xz,
    /// The vertical plane seen along x.
    Yz,
}

impl Plane {
    /// All three planes, in the order `Relation::per_plane` holds them.
    pub const ALL: [Plane; 3] = [Plane::Xy, Plane::Xz, Plane::Yz];

    /// The world axes (0 = x, 1 = y, 2 = z) spanning this plane.
    pub fn axes(self) -> [usize; 2] {
        match self {
            Plane::Xy => [0, 1],
            Plane::Xz => [0, 2],
            Plane::Yz => [1, 2],
        }
    }

    /// The name used in the paper, e.g. `x-y`.
    pub fn name(self) -> &'static str {
        match self {
            Plane::Xy => "x-y",
            Plane::Xz => "x-z",
            Plane::Yz => "y-z",
        }
    }
}

impl fmt::Display for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A world axis onto which both regions are projected as intervals.
///
/// SOAP's `X-EC`, `Y-TPP`, ... name RCC-8 between the extents of the two objects along that
/// axis; its ISRs (`On_Top_Of`, `Contained_In`, ...) are written over these.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// World x.
    X,
    /// World y.
    Y,
    /// World z (up).
    Z,
}

impl Axis {
    /// All three axes, in the order `Relation::per_axis` holds them.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The coordinate index (0 = x, 1 = y, 2 = z).
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The SOAP prefix letter, e.g. `X`.
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "X",
            Axis::Y => "Y",
            Axis::Z => "Z",
        }
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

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
/// overlap: minus the penetration depth) and the depth of each inside the other.
pub(crate) fn classify_measures(separation: f64, a_in_b: f64, b_in_a: f64, tol: f64) -> Rcc8 {
    if separation > tol {
        return Rcc8::Dc;
    }
    if separation >= -tol {
        return Rcc8::Ec;
    }
    match (a_in_b >= -tol, b_in_a >= -tol) {
        (true, true) => Rcc8::Eq,
        (true, false) if a_in_b <= tol => Rcc8::Tpp,
        (true, false) => Rcc8::Ntpp,
        (false, true) if b_in_a <= tol => Rcc8::Tppi,
        (false, true) => Rcc8::Ntppi,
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

    #[test]
    fn inverse_swaps_the_proper_parts() {
        assert_eq!(Rcc8::Tpp.inverse(), Rcc8::Tppi);
        assert_eq!(Rcc8::Ntppi.inverse(), Rcc8::Ntpp);
        assert_eq!(Rcc8::Ec.inverse(), Rcc8::Ec);
    }
}
