//! The spatial index: one-argument ISR queries, pose updates, and agreement between the BVH
//! broad phase and the all-pairs baseline.

use cell_agent::spatial::{BroadPhase, Isr, SpatialError, SpatialIndex};
use kitfleet_bench::verify_cell as bench;
use nalgebra::Isometry3;

const TOL: f64 = 1e-3;

fn both(objects: usize) -> (SpatialIndex, SpatialIndex) {
    let bvh = SpatialIndex::build_with(bench::cell(objects).expect("cell"), BroadPhase::Bvh);
    let naive = SpatialIndex::build_with(bench::cell(objects).expect("cell"), BroadPhase::AllPairs);
    (bvh.expect("bvh index"), naive.expect("naive index"))
}

#[test]
fn gripper_touches_exactly_the_held_part() {
    let (index, _) = both(100);
    assert_eq!(
        index.in_contact_with("part_gripper", TOL).unwrap(),
        ["held_part"]
    );
    assert_eq!(
        index.in_contact_with("work_table_1", TOL).unwrap(),
        ["kit_tray_1"]
    );
    assert_eq!(
        index.related("work_table_1", Isr::OnTopOf, TOL).unwrap(),
        ["kit_tray_1"]
    );
    assert_eq!(
        index
            .related("parts_tray_0", Isr::ContainedIn, TOL)
            .unwrap()
            .len(),
        10
    );
}

#[test]
fn broad_phase_agrees_with_all_pairs() {
    let (bvh, naive) = both(300);
    let targets = [
        "part_gripper",
        "kit_tray_1",
        "work_table_1",
        "parts_tray_3",
        "part_17",
    ];
    for target in targets {
        for isr in Isr::ALL {
            assert_eq!(
                bvh.related(target, isr, TOL).unwrap(),
                naive.related(target, isr, TOL).unwrap(),
                "{isr}({target})"
            );
        }
        assert_eq!(
            bvh.above_within_footprint(target, TOL).unwrap(),
            naive.above_within_footprint(target, TOL).unwrap()
        );
    }
}

#[test]
fn vision_updates_move_bodies_in_the_index() {
    let (mut bvh, mut naive) = both(200);
    let home = *bvh.body("held_part").unwrap().pose();
    // Dropped by 2 cm: the gripper touches nothing.
    let dropped = Isometry3::translation(0.0, 0.0, -0.02) * home;
    bvh.update("held_part", dropped).unwrap();
    assert!(bvh.in_contact_with("part_gripper", TOL).unwrap().is_empty());
    // Many moves, enough to force a refit, then placed on the kit tray.
    for i in 0..500 {
        let pose = Isometry3::translation(0.001 * (i % 9) as f64, 0.3, 0.0) * home;
        bvh.update("held_part", pose).unwrap();
    }
    let kit_tray = *bvh.body("kit_tray_1").unwrap().pose();
    let on_tray = Isometry3::translation(0.1, 0.05, 0.15) * kit_tray;
    bvh.update("held_part", on_tray).unwrap();
    naive.update("held_part", on_tray).unwrap();
    let above = bvh.above_within_footprint("kit_tray_1", TOL).unwrap();
    assert_eq!(above, ["held_part"]);
    assert_eq!(
        above,
        naive.above_within_footprint("kit_tray_1", TOL).unwrap()
    );
    assert_eq!(
        bvh.in_contact_with("kit_tray_1", TOL).unwrap(),
        naive.in_contact_with("kit_tray_1", TOL).unwrap()
    );
}

#[test]
fn unknown_and_duplicate_bodies_are_errors() {
    let (mut index, _) = both(20);
    assert_eq!(
        index.in_contact_with("nobody", TOL),
        Err(SpatialError::UnknownBody("nobody".into()))
    );
    assert!(index.update("nobody", Isometry3::identity()).is_err());
    let mut bodies = bench::cell(20).unwrap();
    bodies.push(bodies[0].clone());
    assert!(matches!(
        SpatialIndex::build(bodies),
        Err(SpatialError::DuplicateBody(_))
    ));
}
