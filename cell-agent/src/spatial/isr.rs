//! SOAP's measurable Intermediate State Relations as compositions of RCC-8 and cardinal
//! directions, following soap.owl's `EquivalentClasses` axioms.
//!
//! Axis letters (`X-EC`, `Z-TPP`) are read as RCC-8 between the objects' extents along that
//! world axis (`Relation::per_axis`); this is the reading under which soap.owl's
//! `On_Top_Of` and `Contained_In` mean what their names say. Two deliberate departures:
//!
//! - `In_Contact_With` is written `X-EC ∨ Y-EC ∨ Z-EC`. Evaluated literally it holds for
//!   objects far apart whose shadows merely touch on one axis, and it misses boxes rotated
//!   about z that touch face to face. It is evaluated as the paper's section 4.1.1 states it,
//!   on the three planes, with the guard that no plane is DC: some plane EC, none DC.
//! - `Partially_In` is written as inside along two axes and not contained; literally, a part
//!   in the next tray of a row (inside along y and z, metres away along x) qualifies. The
//!   third axis must also overlap.
//! - `Under` is written with `X-EC` where `On_Top_Of` has `X-EQ`; it is taken as the
//!   inverse of `On_Top_Of` (`EQ`, not `EC`), which the asymmetry almost certainly intended.

use std::fmt;
use std::str::FromStr;

use super::rcc8::{Axis, CardinalDirection, Plane, Rcc8};
use super::relation::Relation;

/// A measurable ISR of SOAP, relating object `a` (the first argument) to object `b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Isr {
    /// `In_Contact_With(a, b)`: the solids touch.
    InContactWith,
    /// `Contained_In(a, b)`: `a` is inside `b` along every axis.
    ContainedIn,
    /// `Not_Contained_In(a, b)`.
    NotContainedIn,
    /// `Partially_In(a, b)`: inside along two axes, but not contained.
    PartiallyIn,
    /// `Partiall_In_And_In_Contact_With(a, b)` (soap.owl's spelling of the class).
    PartiallyInAndInContactWith,
    /// `On_Top_Of(a, b)`: `a` above `b`, their footprints overlapping.
    OnTopOf,
    /// `Under(a, b)`: `a` below `b`, their footprints overlapping.
    Under,
    /// `Under_And_In_Contact_With(a, b)`.
    UnderAndInContactWith,
}

impl Isr {
    /// Every ISR, in declaration order.
    pub const ALL: [Isr; 8] = [
        Isr::InContactWith,
        Isr::ContainedIn,
        Isr::NotContainedIn,
        Isr::PartiallyIn,
        Isr::PartiallyInAndInContactWith,
        Isr::OnTopOf,
        Isr::Under,
        Isr::UnderAndInContactWith,
    ];

    /// The soap.owl class name, e.g. `On_Top_Of`.
    pub fn name(self) -> &'static str {
        match self {
            Isr::InContactWith => "In_Contact_With",
            Isr::ContainedIn => "Contained_In",
            Isr::NotContainedIn => "Not_Contained_In",
            Isr::PartiallyIn => "Partially_In",
            Isr::PartiallyInAndInContactWith => "Partiall_In_And_In_Contact_With",
            Isr::OnTopOf => "On_Top_Of",
            Isr::Under => "Under",
            Isr::UnderAndInContactWith => "Under_And_In_Contact_With",
        }
    }

    /// Whether the ISR holds of `a` relative to `b`, given their relation.
    pub fn holds(self, r: &Relation) -> bool {
        match self {
            Isr::InContactWith => in_contact_with(r),
            Isr::ContainedIn => contained_in(r),
            Isr::NotContainedIn => !contained_in(r),
            Isr::PartiallyIn => partially_in(r),
            Isr::PartiallyInAndInContactWith => partially_in(r) && in_contact_with(r),
            Isr::OnTopOf => on_top_of(r),
            Isr::Under => under(r),
            Isr::UnderAndInContactWith => under(r) && in_contact_with(r),
        }
    }
}

impl fmt::Display for Isr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An ISR name that soap.owl does not define.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a measurable intermediate state relation of soap.owl")]
pub struct UnknownIsr(pub String);

impl FromStr for Isr {
    type Err = UnknownIsr;

    /// Parses the soap.owl name; `-` and `_` are interchangeable, as the paper writes
    /// `In-Contact-With` and soap.owl `In_Contact_With`.
    fn from_str(s: &str) -> Result<Isr, UnknownIsr> {
        let wanted = s.replace('-', "_");
        Isr::ALL
            .into_iter()
            .find(|isr| isr.name().eq_ignore_ascii_case(&wanted))
            .ok_or_else(|| UnknownIsr(s.to_string()))
    }
}

/// The paper's `x-EC ∨ y-EC ∨ z-EC` on planes, guarded: no plane may be disconnected.
pub fn in_contact_with(r: &Relation) -> bool {
    let planes = r.per_plane.map(|(_, rel)| rel);
    planes.contains(&Rcc8::Ec) && !planes.contains(&Rcc8::Dc)
}

/// `(X-TPP ∨ X-NTPP) ∧ (Y-TPP ∨ Y-NTPP) ∧ (Z-TPP ∨ Z-NTPP)`.
pub fn contained_in(r: &Relation) -> bool {
    Axis::XYZ.into_iter().all(|axis| proper_part(r.axis(axis)))
}

/// Inside along two of the three axes, overlapping along the third, and not `Contained_In`.
pub fn partially_in(r: &Relation) -> bool {
    let inside = Axis::XYZ.map(|axis| proper_part(r.axis(axis)));
    let overlapping = Axis::XYZ.map(|axis| r.axis(axis).overlaps());
    let count = inside.iter().filter(|&&i| i).count();
    count == 2 && overlapping.iter().all(|&o| o)
}

/// `Greater-Z ∧ X-overlap ∧ Y-overlap`, overlap being any of EQ, PO, TPP, NTPP and inverses.
pub fn on_top_of(r: &Relation) -> bool {
    r.is(CardinalDirection::GreaterZ) && footprints_overlap(r)
}

/// `Smaller-Z ∧ X-overlap ∧ Y-overlap`: the inverse of `on_top_of`.
pub fn under(r: &Relation) -> bool {
    r.is(CardinalDirection::SmallerZ) && footprints_overlap(r)
}

/// Whether `a` lies wholly above `b` (their z extents meet at most within the tolerance).
pub fn wholly_above(r: &Relation) -> bool {
    r.is(CardinalDirection::GreaterZ) && !r.axis(Axis::Z).overlaps()
}

/// Whether `a`'s footprint lies within `b`'s: the x-y projection is a part of `b`'s.
pub fn within_footprint(r: &Relation) -> bool {
    r.plane(Plane::Xy).is_part_of()
}

/// SOAP's TPP-or-NTPP (EQ is not a proper part).
fn proper_part(rel: Rcc8) -> bool {
    matches!(rel, Rcc8::Tpp | Rcc8::Ntpp)
}

/// The x and y extents overlap (neither DC nor EC).
fn footprints_overlap(r: &Relation) -> bool {
    r.axis(Axis::X).overlaps() && r.axis(Axis::Y).overlaps()
}
