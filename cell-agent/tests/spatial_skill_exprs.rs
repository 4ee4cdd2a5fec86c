//! The shipped skill documents' measurable ISRs evaluated on measured relations, and the
//! index answering their one-argument form (Figure 10's `In-Contact-With(endeffector)`).

use cell_agent::spatial::{Body, Solid, SpatialIndex, holds, reach, relate};
use nalgebra::{Isometry3, Vector3};
use ontology::skill::basis::{Plane, Rcc8};
use ontology::skill::{IsrKind, SkillSet, SpatialExpr, parse_dir, shipped_dir};

const TOL: f64 = 1e-3;

fn shipped(name: &str) -> SpatialExpr {
    let docs = parse_dir(&shipped_dir()).expect("shipped skills parse");
    let set = SkillSet::from_documents(docs).expect("shipped skills validate");
    match &set.relation(name).expect("shipped ISR").kind {
        IsrKind::Measurable(expr) => expr.clone(),
        other => panic!("{name} is not measurable: {other:?}"),
    }
}

fn rcc8(relation: Rcc8, plane: Plane) -> SpatialExpr {
    SpatialExpr::Rcc8 {
        relation,
        plane,
        loc: Default::default(),
    }
}

/// `In-Contact-With` with the guard that no plane is DC.
fn guarded_contact() -> SpatialExpr {
    let planes = [Plane::Xy, Plane::Xz, Plane::Yz];
    SpatialExpr::And(vec![
        SpatialExpr::Or(planes.map(|p| rcc8(Rcc8::Ec, p)).to_vec()),
        SpatialExpr::Not(Box::new(SpatialExpr::Or(
            planes.map(|p| rcc8(Rcc8::Dc, p)).to_vec(),
        ))),
    ])
}

fn cuboid(name: &str, at: [f64; 3], size: [f64; 3]) -> Body {
    let half_extents = Vector3::from(size) / 2.0;
    let pose = Isometry3::translation(at[0], at[1], at[2]);
    Body::new(name, pose, Solid::Cuboid { half_extents }).expect("valid box")
}

/// Two parts of kittingInstancesInit1's part_a_tray and a cup on part_a_1's top face.
fn tray_with_gripper() -> Vec<Body> {
    let tip = Isometry3::new(
        Vector3::new(5.659, 1.1, 0.1501),
        Vector3::x() * std::f64::consts::PI,
    );
    vec![
        cuboid("part_a_tray", [5.5, 1.0, 0.0], [0.6, 0.3, 0.2]),
        cuboid("part_a_1", [5.659, 1.1, 0.0001], [0.1, 0.08, 0.15]),
        cuboid("part_a_2", [5.659, 0.9, 0.0001], [0.1, 0.08, 0.15]),
        Body::vacuum_cup("part_gripper", tip, 0.04, 0.025).expect("valid cup"),
    ]
}

#[test]
fn shipped_isrs_hold_where_their_names_say() {
    let table = cuboid("table", [0.0, 0.0, 0.0], [1.6, 0.8, 0.5]);
    let tray = cuboid("kit_tray", [0.0, 0.0, 0.5], [0.5, 0.3, 0.15]);
    let on_top = shipped("On-Top-Of-With-Contact");
    assert!(holds(&on_top, &relate(&tray, &table, TOL)));
    assert!(!holds(&on_top, &relate(&table, &tray, TOL)));
    let parts_tray = cuboid("parts_tray", [0.0, 0.0, 0.0], [0.6, 0.3, 0.2]);
    let sunk = cuboid("sunk", [0.159, 0.1, 0.0001], [0.1, 0.08, 0.15]);
    let proud = cuboid("proud", [0.159, 0.1, 0.12], [0.1, 0.08, 0.15]);
    assert!(holds(
        &shipped("Contained-In"),
        &relate(&sunk, &parts_tray, TOL)
    ));
    assert!(!holds(
        &shipped("Contained-In"),
        &relate(&proud, &parts_tray, TOL)
    ));
    assert!(holds(
        &shipped("Partially-In"),
        &relate(&proud, &parts_tray, TOL)
    ));
    assert!(!holds(
        &shipped("Partially-In"),
        &relate(&sunk, &parts_tray, TOL)
    ));
}

#[test]
fn guarded_contact_finds_only_the_held_part_and_prunes() {
    let index = SpatialIndex::build(tray_with_gripper()).expect("index");
    let guarded = guarded_contact();
    assert_eq!(
        index.targets_of("part_gripper", &guarded, TOL).unwrap(),
        ["part_a_1"]
    );
    let gripper = index.body("part_gripper").unwrap();
    assert!(reach(&guarded, &gripper.extents(), TOL).is_bounded());
}

#[test]
fn shipped_in_contact_with_counts_only_the_touching_part() {
    // The cup on part_a_1 and part_a_2, 20 cm away along y, have touching x-z shadows; the
    // shipped In-Contact-With also requires no plane to be DC, so only part_a_1 is in contact
    // and MatchSKU sees exactly one object (Figure 10).
    let index = SpatialIndex::build(tray_with_gripper()).expect("index");
    let shipped_form = shipped("In-Contact-With");
    assert_eq!(
        index
            .targets_of("part_gripper", &shipped_form, TOL)
            .unwrap(),
        ["part_a_1"]
    );
    let gripper = index.body("part_gripper").unwrap();
    assert!(reach(&shipped_form, &gripper.extents(), TOL).is_bounded());
}
