//! The objects of NIST's kittingInstancesInit1.xml, related as the BuildKit would see them.
//!
//! The bodies are written out from the file's numbers (metres, world poses resolved through
//! each PrimaryLocation chain), and the same file is also loaded with
//! `ontology::workstation::load_file`: the two must agree.

use cell_agent::spatial::{Body, Isr, Solid, SpatialIndex, workstation_bodies};
use nalgebra::{Isometry3, Vector3};

const TOL: f64 = 1e-3;

/// (name, world position of the bottom centre, length, width, height).
const OBJECTS: [(&str, [f64; 3], [f64; 3]); 14] = [
    ("work_table_1", [4.0, 1.0, 0.0], [1.6, 0.8, 0.5]),
    ("empty_kit_tray_box", [1.5, 1.0, 0.0], [0.9, 0.7, 0.8]),
    ("kit_tray_1", [1.5, 1.0, 0.0001], [0.5, 0.3, 0.15]),
    ("finished_kit_box", [2.5, 1.0, 0.0], [0.9, 0.7, 0.8]),
    ("part_a_tray", [5.5, 1.0, 0.0], [0.6, 0.3, 0.2]),
    ("part_a_1", [5.659, 1.1, 0.0001], [0.1, 0.08, 0.15]),
    ("part_a_2", [5.659, 0.9, 0.0001], [0.1, 0.08, 0.15]),
    ("part_b_tray", [6.5, 1.0, 0.0], [0.6, 0.3, 0.2]),
    ("part_b_1", [6.42, 1.0, 0.0001], [0.12, 0.08, 0.15]),
    ("part_c_tray", [7.5, 1.0, 0.0], [0.6, 0.3, 0.2]),
    ("part_c_1", [7.61, 1.02, 0.0001], [0.15, 0.08, 0.15]),
    ("changing_station_base", [8.5, 1.0, 0.0], [0.42, 0.1, 0.5]),
    (
        "part_gripper_holder",
        [8.75, 1.0, 0.49991],
        [0.08, 0.08, 0.001],
    ),
    (
        "tray_gripper_holder",
        [8.25, 1.0, 0.49991],
        [0.08, 0.08, 0.001],
    ),
];

fn cell() -> SpatialIndex {
    let bodies = OBJECTS.iter().map(|(name, at, size)| {
        let solid = Solid::Cuboid {
            half_extents: Vector3::from(*size) / 2.0,
        };
        Body::new(*name, Isometry3::translation(at[0], at[1], at[2]), solid).expect("valid body")
    });
    SpatialIndex::build(bodies.collect()).expect("unique names")
}

#[test]
fn every_part_is_contained_in_its_parts_tray_and_nothing_else() {
    let index = cell();
    for (tray, parts) in [
        ("part_a_tray", &["part_a_1", "part_a_2"][..]),
        ("part_b_tray", &["part_b_1"][..]),
        ("part_c_tray", &["part_c_1"][..]),
    ] {
        assert_eq!(index.related(tray, Isr::ContainedIn, TOL).unwrap(), parts);
        for part in parts {
            let r = index.relate(part, tray, TOL).unwrap();
            assert!(Isr::ContainedIn.holds(&r), "{part} in {tray}: {r:?}");
            // 0.1 mm off the tray's floor: tangential along z.
            assert!(r.axis(cell_agent::spatial::Axis::Z) == cell_agent::spatial::Rcc8::Tpp);
            assert!(index.in_contact_with(part, TOL).unwrap().is_empty());
        }
    }
}

#[test]
fn kit_tray_starts_inside_the_empty_kit_tray_box() {
    let index = cell();
    let r = index
        .relate("kit_tray_1", "empty_kit_tray_box", TOL)
        .unwrap();
    assert!(Isr::ContainedIn.holds(&r));
    assert!(!Isr::OnTopOf.holds(&index.relate("kit_tray_1", "work_table_1", TOL).unwrap()));
    assert!(
        index
            .related("work_table_1", Isr::OnTopOf, TOL)
            .unwrap()
            .is_empty()
    );
}

#[test]
fn trays_and_boxes_on_the_floor_touch_nothing() {
    let index = cell();
    for name in [
        "part_a_tray",
        "part_b_tray",
        "part_c_tray",
        "finished_kit_box",
        "work_table_1",
    ] {
        assert!(
            index.in_contact_with(name, TOL).unwrap().is_empty(),
            "{name}"
        );
    }
}

#[test]
fn gripper_holders_sit_flush_against_the_changing_station_base() {
    // The holders' inner edges meet the base's ends (x = 8.29 and 8.71) and they sink
    // 0.09 mm below its top: edge contact, which the file's geometry states only loosely.
    let index = cell();
    assert_eq!(
        index.in_contact_with("changing_station_base", TOL).unwrap(),
        ["part_gripper_holder", "tray_gripper_holder"]
    );
}

#[test]
fn loaded_workstation_gives_the_same_bodies() {
    let path =
        test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml");
    let ws = ontology::workstation::load_file(&path).expect("Init1 loads");
    let (bodies, without_geometry) = workstation_bodies(&ws);
    // Robots, kits, the root and the cup effectors (no InternalShape) have no geometry.
    assert!(without_geometry.iter().any(|n| n == "part_gripper"));
    let loaded = SpatialIndex::build(bodies).expect("unique names");
    let by_hand = cell();
    for (name, ..) in OBJECTS {
        let (l, h) = (loaded.body(name).unwrap(), by_hand.body(name).unwrap());
        for (el, eh) in l.extents().iter().zip(h.extents()) {
            assert!(
                (el[0] - eh[0]).abs() < 1e-9 && (el[1] - eh[1]).abs() < 1e-9,
                "{name}"
            );
        }
    }
    for part in ["part_a_1", "part_a_2", "part_b_1", "part_c_1"] {
        let tray = format!("{}_tray", &part[..6]);
        assert!(
            Isr::ContainedIn.holds(&loaded.relate(part, &tray, TOL).unwrap()),
            "{part}"
        );
    }
}
