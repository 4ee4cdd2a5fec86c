//! RCC-8 per plane and axis, cardinal directions, 3D contact and the SOAP ISRs, on hand-made
//! bodies whose answers can be worked out on paper.

use std::f64::consts::FRAC_PI_4;

use cell_agent::spatial::{Axis, Body, CardinalDirection as Dir, Isr, Plane, Rcc8, Solid, relate};
use nalgebra::{Isometry3, Vector3};

const TOL: f64 = 1e-3;

fn cuboid(name: &str, at: [f64; 3], size: [f64; 3]) -> Body {
    cuboid_turned(name, at, size, 0.0)
}

/// A box whose bottom centre is at `at`, turned `yaw` radians about z.
fn cuboid_turned(name: &str, at: [f64; 3], size: [f64; 3], yaw: f64) -> Body {
    let pose = Isometry3::new(Vector3::from(at), Vector3::z() * yaw);
    let half_extents = Vector3::from(size) / 2.0;
    Body::new(name, pose, Solid::Cuboid { half_extents }).expect("valid box")
}

fn planes(a: &Body, b: &Body) -> [Rcc8; 3] {
    relate(a, b, TOL).per_plane.map(|(_, r)| r)
}

#[test]
fn part_on_a_table_is_ec_in_the_vertical_planes_and_inside_from_above() {
    let table = cuboid("table", [0.0, 0.0, 0.0], [1.6, 0.8, 0.5]);
    let part = cuboid("part", [0.2, 0.1, 0.5], [0.1, 0.08, 0.15]);
    let r = relate(&part, &table, TOL);
    assert_eq!(planes(&part, &table), [Rcc8::Ntpp, Rcc8::Ec, Rcc8::Ec]);
    assert!(r.is(Dir::GreaterZ));
    assert!(r.contact);
    assert!(r.distance.abs() < 1e-6);
    assert!(Isr::InContactWith.holds(&r));
    assert!(Isr::OnTopOf.holds(&r));
    assert!(!Isr::Under.holds(&r));
    assert!(Isr::Under.holds(&relate(&table, &part, TOL)));
    // At the table's edge the footprint touches the table's boundary from inside.
    let edge = cuboid("edge", [0.75, 0.0, 0.5], [0.1, 0.08, 0.15]);
    assert_eq!(relate(&edge, &table, TOL).plane(Plane::Xy), Rcc8::Tpp);
}

#[test]
fn part_resting_on_a_tray_base_is_inside_its_footprint() {
    // A kit tray modelled by its 1 cm base: a part standing on it.
    let base = cuboid("kit_tray_base", [0.0, 0.0, 0.5], [0.5, 0.3, 0.01]);
    let part = cuboid("part", [-0.14, 0.07, 0.51], [0.1, 0.08, 0.15]);
    assert_eq!(planes(&part, &base), [Rcc8::Ntpp, Rcc8::Ec, Rcc8::Ec]);
    assert_eq!(planes(&base, &part), [Rcc8::Ntppi, Rcc8::Ec, Rcc8::Ec]);
    // Pushed against the tray's corner the footprint becomes tangential.
    let cornered = cuboid("cornered", [-0.2, 0.11, 0.51], [0.1, 0.08, 0.15]);
    assert_eq!(relate(&cornered, &base, TOL).plane(Plane::Xy), Rcc8::Tpp);
}

#[test]
fn part_in_an_open_tray_is_contained() {
    // NIST models an open tray by its outer box; part_a_1 of kittingInstancesInit1.
    let tray = cuboid("part_a_tray", [0.0, 0.0, 0.0], [0.6, 0.3, 0.2]);
    let part = cuboid("part_a_1", [0.159, 0.1, 0.0001], [0.1, 0.08, 0.15]);
    let r = relate(&part, &tray, TOL);
    // 0.1 mm above the tray's bottom: tangential in the vertical planes and along z.
    assert_eq!(planes(&part, &tray), [Rcc8::Ntpp, Rcc8::Tpp, Rcc8::Tpp]);
    assert_eq!(r.axis(Axis::Z), Rcc8::Tpp);
    assert_eq!(r.axis(Axis::X), Rcc8::Ntpp);
    assert!(Isr::ContainedIn.holds(&r));
    assert!(!Isr::NotContainedIn.holds(&r));
    assert!(!Isr::InContactWith.holds(&r));
    assert!(
        r.distance < -0.05,
        "deep inside the tray's box: {}",
        r.distance
    );
    // Lifted half out of the tray it is only partially in.
    let lifted = cuboid("lifted", [0.159, 0.1, 0.12], [0.1, 0.08, 0.15]);
    let r = relate(&lifted, &tray, TOL);
    assert!(Isr::PartiallyIn.holds(&r));
    assert!(!Isr::ContainedIn.holds(&r));
}

#[test]
fn held_part_touches_the_gripper_from_below() {
    let part = cuboid("part", [1.0, 2.0, 0.8], [0.1, 0.08, 0.15]);
    // The cup's tip on the part's top face, tool z pointing down as CRCL has it.
    let tip = Isometry3::new(
        Vector3::new(1.0, 2.0, 0.95),
        Vector3::x() * std::f64::consts::PI,
    );
    let cup = Body::vacuum_cup("part_gripper", tip, 0.04, 0.025).expect("valid cup");
    let e = cup.extents();
    assert!((e[2][0] - 0.95).abs() < 1e-9 && (e[2][1] - 0.975).abs() < 1e-9);
    let r = relate(&part, &cup, TOL);
    assert_eq!(planes(&part, &cup), [Rcc8::Ntppi, Rcc8::Ec, Rcc8::Ec]);
    assert!(r.is(Dir::SmallerZ));
    assert!(r.contact);
    assert!(Isr::UnderAndInContactWith.holds(&r));
    // Dropped by 5 mm, it no longer touches.
    let dropped = cuboid("part", [1.0, 2.0, 0.795], [0.1, 0.08, 0.15]);
    let r = relate(&dropped, &cup, TOL);
    assert!(!r.contact && !Isr::InContactWith.holds(&r));
    assert!((r.distance - 0.005).abs() < 1e-5, "gap {}", r.distance);
}

#[test]
fn disjoint_boxes_are_disconnected_and_far_shadows_do_not_touch() {
    let a = cuboid("a", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
    let b = cuboid("b", [3.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
    let r = relate(&a, &b, TOL);
    // Side by side along x: apart on both planes containing x, identical seen along x.
    assert_eq!(planes(&a, &b), [Rcc8::Dc, Rcc8::Dc, Rcc8::Eq]);
    assert!(!r.contact && (r.distance - 2.0).abs() < 1e-5);
    assert!(r.is(Dir::SmallerX) && !r.is(Dir::GreaterX));
    // Touching faces along x would make the y-z shadows EC too; here c's x-z shadow
    // touches a's, but c is 2 m away along y: soap.owl's literal X-EC ∨ Y-EC ∨ Z-EC
    // would call that contact, the guarded form does not.
    let c = cuboid("c", [1.0, 3.0, 0.0], [1.0, 1.0, 1.0]);
    let r = relate(&c, &a, TOL);
    assert_eq!(r.plane(Plane::Xz), Rcc8::Ec);
    assert_eq!(r.axis(Axis::X), Rcc8::Ec);
    assert!(!Isr::InContactWith.holds(&r) && !r.contact);
}

#[test]
fn cardinal_directions_name_the_side_a_lies_on() {
    let b = cuboid("b", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
    let cases = [
        ([2.0, 0.0, 0.0], Dir::GreaterX),
        ([-2.0, 0.0, 0.0], Dir::SmallerX),
        ([0.0, 2.0, 0.0], Dir::GreaterY),
        ([0.0, -2.0, 0.0], Dir::SmallerY),
        ([0.0, 0.0, 1.0], Dir::GreaterZ),
        ([0.0, 0.0, -1.5], Dir::SmallerZ),
    ];
    for (at, dir) in cases {
        let a = cuboid("a", at, [1.0, 1.0, 1.0]);
        assert_eq!(relate(&a, &b, TOL).cardinal, vec![dir], "a at {at:?}");
    }
    // Directions compare centres: a box overlapping b still lies on the side of its centre.
    let a = cuboid("a", [0.2, 0.0, 0.0], [1.0, 1.0, 1.0]);
    assert_eq!(relate(&a, &b, TOL).cardinal, vec![Dir::GreaterX]);
    // Centres within the tolerance: no direction holds.
    let a = cuboid("a", [0.0005, -0.0005, 0.0], [1.0, 1.0, 1.0]);
    assert!(relate(&a, &b, TOL).cardinal.is_empty());
    // Diagonally away: two directions at once.
    let a = cuboid("a", [2.0, 0.0, 1.0], [1.0, 1.0, 1.0]);
    assert_eq!(
        relate(&a, &b, TOL).cardinal,
        vec![Dir::GreaterX, Dir::GreaterZ]
    );
}

#[test]
fn rotated_boxes_project_exactly() {
    let half_diagonal = 0.5 * 2f64.sqrt();
    let square = cuboid("square", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
    // A unit cube turned 45° about z touching the square's face with its vertical edge.
    let x = 0.5 + half_diagonal;
    let turned = cuboid_turned("turned", [x, 0.0, 0.0], [1.0, 1.0, 1.0], FRAC_PI_4);
    let r = relate(&turned, &square, TOL);
    assert_eq!(r.plane(Plane::Xy), Rcc8::Ec);
    assert!(r.contact && Isr::InContactWith.holds(&r));
    // Moved diagonally so that its world AABB overlaps the square's corner by 10 cm but the
    // solids stay apart: the exact projection sees the gap, an AABB would not.
    let d = 0.5 + half_diagonal / 2.0 + 0.08;
    let apart = cuboid_turned("apart", [d, d, 0.0], [1.0, 1.0, 1.0], FRAC_PI_4);
    let ext = apart.extents();
    assert!(ext[0][0] < 0.5 && ext[1][0] < 0.5, "AABBs overlap");
    let r = relate(&apart, &square, TOL);
    assert_eq!(r.plane(Plane::Xy), Rcc8::Dc);
    assert!(!r.contact && r.distance > 0.0);
    // Two turned cubes face to face along the diagonal: the axis extents overlap (so the
    // literal per-axis X-EC ∨ Y-EC ∨ Z-EC would miss it) but the x-y shadows touch.
    let s = half_diagonal;
    let first = cuboid_turned("first", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], FRAC_PI_4);
    let second = cuboid_turned("second", [s, s, 0.0], [1.0, 1.0, 1.0], FRAC_PI_4);
    let r = relate(&first, &second, TOL);
    assert_eq!(r.axis(Axis::X), Rcc8::Po);
    assert_eq!(r.plane(Plane::Xy), Rcc8::Ec);
    assert!(r.contact && Isr::InContactWith.holds(&r));
}

#[test]
fn tolerance_edges_on_a_plane() {
    let a = cuboid("a", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
    let at = |x: f64| cuboid("b", [x, 0.0, 0.0], [1.0, 1.0, 1.0]);
    let xy = |b: &Body| relate(&a, b, TOL).plane(Plane::Xy);
    assert_eq!(xy(&at(1.0009)), Rcc8::Ec, "0.9 mm gap");
    assert_eq!(xy(&at(1.0011)), Rcc8::Dc, "1.1 mm gap");
    assert_eq!(xy(&at(0.9991)), Rcc8::Ec, "0.9 mm overlap");
    assert_eq!(xy(&at(0.9989)), Rcc8::Po, "1.1 mm overlap");
    assert!(relate(&a, &at(1.0009), TOL).contact);
    assert!(!relate(&a, &at(1.0011), TOL).contact);
    assert!(relate(&a, &at(0.9991), TOL).contact);
    assert!(!relate(&a, &at(0.9989), TOL).contact);
    // A looser tolerance turns the 1.1 mm gap into contact.
    assert_eq!(relate(&a, &at(1.0011), 2e-3).plane(Plane::Xy), Rcc8::Ec);
    // Boxes within the tolerance of each other are equal.
    let b = cuboid("b", [0.0004, 0.0, 0.0], [1.0, 1.0, 1.0]);
    assert_eq!(planes(&a, &b), [Rcc8::Eq, Rcc8::Eq, Rcc8::Eq]);
}

#[test]
fn upright_cylinders_side_by_side_touch() {
    let cyl = |name: &str, x: f64| {
        let solid = Solid::Cylinder {
            radius: 0.05,
            half_height: 0.1,
        };
        Body::new(name, Isometry3::translation(x, 0.0, 0.0), solid).expect("valid cylinder")
    };
    let r = relate(&cyl("a", 0.0), &cyl("b", 0.1), TOL);
    assert_eq!(r.plane(Plane::Xy), Rcc8::Ec);
    assert!(r.contact && Isr::InContactWith.holds(&r));
    let r = relate(&cyl("a", 0.0), &cyl("b", 0.105), TOL);
    assert_eq!(r.plane(Plane::Xy), Rcc8::Dc);
    assert!((r.distance - 0.005).abs() < 1e-5);
}

#[test]
fn isr_names_parse_as_the_paper_and_soap_write_them() {
    assert_eq!("In-Contact-With".parse::<Isr>(), Ok(Isr::InContactWith));
    assert_eq!("On_Top_Of".parse::<Isr>(), Ok(Isr::OnTopOf));
    assert!("Hovering_Near".parse::<Isr>().is_err());
    for isr in Isr::ALL {
        assert_eq!(isr.name().parse::<Isr>(), Ok(isr));
    }
}

#[test]
fn bodies_without_geometry_are_refused() {
    let flat = Solid::Cuboid {
        half_extents: Vector3::new(1.0, 1.0, 0.0),
    };
    assert!(Body::new("flat", Isometry3::identity(), flat).is_err());
    let shape = ontology::workstation::Shape::External {
        model_name: "m".into(),
        model_type: "STL".into(),
        model_file: "m.stl".into(),
    };
    assert!(Body::from_shape("ext", Isometry3::identity(), &shape).is_err());
}
