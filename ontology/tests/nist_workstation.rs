//! Every NIST workstation file loads; poses, counts and errors are checked against the files.

use nalgebra::{Isometry3, Vector3};
use ontology::workstation::{self, Format, ObjectClass, Shape, WorkstationError};
use std::path::PathBuf;

fn instance_dir() -> PathBuf {
    test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles")
}

fn aprs(name: &str) -> PathBuf {
    test_peers::aprs(name)
}

fn init1() -> workstation::Workstation {
    workstation::load_file(&instance_dir().join("kittingInstancesInit1.xml")).expect("Init1 loads")
}

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < 1e-9
        && a.rotation.angle_to(&b.rotation) < 1e-9
}

#[test]
fn every_2014_instance_file_loads() {
    let mut files: Vec<_> = std::fs::read_dir(instance_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    files.sort();
    assert!(files.len() >= 11, "{files:?}");
    for f in files {
        let ws = workstation::load_file(&f).unwrap_or_else(|e| panic!("{e}"));
        assert!(ws.objects.len() > 10, "{}", f.display());
        assert!(
            !ws.skus.is_empty() && !ws.kit_designs.is_empty(),
            "{}",
            f.display()
        );
        let doc = ontology::xml::parse_file(&f).unwrap();
        assert_eq!(workstation::detect_format(&doc.root), Format::Kitting2014);
    }
}

#[test]
fn both_2017_aprs_files_load_with_slots() {
    for (file, slots) in [
        ("FanucWorkstationInstance.xml", 6),
        ("MotomanWorkstationInstance.xml", 8),
    ] {
        let ws = workstation::load_file(&aprs(file)).unwrap_or_else(|e| panic!("{e}"));
        let doc = ontology::xml::parse_file(&aprs(file)).unwrap();
        assert_eq!(workstation::detect_format(&doc.root), Format::Aprs2017);
        assert_eq!(ws.objects_of(&ObjectClass::Slot).count(), slots, "{file}");
        assert_eq!(ws.kit_designs.len(), 3, "{file}");
    }
    let ws = workstation::load_file(&aprs("FanucWorkstationInstance.xml")).unwrap();
    let slot = &ws.objects["kit_m2l1_1_slot_mg_2"];
    let tray = &ws.objects["kit_m2l1_vessel_1"];
    let prp = ws.kit_designs["kit_m2l1_design"]
        .parts
        .iter()
        .find(|p| p.name == "part_ref_and_pose_kit_m2l1_mg_2")
        .unwrap();
    assert!(close(&slot.world_pose, &(tray.world_pose * prp.pose)));
    assert!(matches!(
        ws.shape_of("part_large_gear_1"),
        Some(Shape::Cylindrical { .. })
    ));
    assert!(
        matches!(&ws.objects["part_gripper"].class, ObjectClass::EndEffector(t) if t == "GripperTwoJaws")
    );
}

#[test]
fn init1_counts_and_classes() {
    let ws = init1();
    assert_eq!(ws.name, "kitting_workstation_1");
    assert_eq!(ws.objects_of(&ObjectClass::Part).count(), 4);
    assert_eq!(ws.objects_of(&ObjectClass::PartsTray).count(), 3);
    assert_eq!(ws.objects_of(&ObjectClass::KitTray).count(), 1);
    assert_eq!(ws.objects_of(&ObjectClass::EndEffectorHolder).count(), 2);
    assert_eq!(
        ws.objects_of(&ObjectClass::EndEffectorChangingStation)
            .count(),
        1
    );
    assert_eq!(ws.objects_of(&ObjectClass::Robot).count(), 1);
    assert_eq!(ws.objects_of(&ObjectClass::WorkTable).count(), 1);
    assert_eq!(ws.objects_of(&ObjectClass::LargeBoxWithKits).count(), 1);
    assert_eq!(ws.skus.len(), 6);
    assert_eq!(
        ws.effectors_for_sku("stock_keeping_unit_part_a"),
        ["part_gripper"]
    );
    let design = &ws.kit_designs["kit_design_a2b1c1"];
    assert_eq!(design.kit_tray_sku, "stock_keeping_unit_kit_tray");
    assert_eq!(design.parts.len(), 4);
    assert_eq!(
        ws.objects["finished_kit_receiver"].properties["Capacity"],
        "12"
    );
    // The robot's work volume is not modelled: it is kept, with its place.
    assert!(
        ws.unmodelled
            .iter()
            .any(|u| u.path.ends_with("/WorkVolume") && u.loc.pos.line > 1)
    );
}

#[test]
fn part_in_tray_has_world_pose_tray_then_part() {
    let ws = init1();
    let tray = &ws.objects["part_a_tray"];
    let part = &ws.objects["part_a_1"];
    let local = part.primary.as_ref().unwrap().pose;
    assert!(close(&part.world_pose, &(tray.world_pose * local)));
    let expected = Vector3::new(5.5 + 0.159, 1.0 + 0.1, 0.0001);
    assert!((part.world_pose.translation.vector - expected).norm() < 1e-9);
    // The part gripper hangs in its holder with z down: holder ∘ gripper.
    let gripper = &ws.objects["part_gripper"];
    assert!(
        (gripper.world_pose.translation.vector - Vector3::new(8.75, 1.0, 0.49991)).norm() < 1e-9
    );
    assert!((gripper.world_pose.rotation * Vector3::z() + Vector3::z()).norm() < 1e-9);
}

#[test]
fn shapes_are_converted_to_metres() {
    let text = std::fs::read_to_string(instance_dir().join("kittingInstancesInit1.xml")).unwrap();
    let mm = text.replace(
        "<LengthUnit>meter</LengthUnit>",
        "<LengthUnit>millimeter</LengthUnit>",
    );
    let ws = workstation::load_str("mm.xml", &mm).unwrap();
    let Some(Shape::Boxy { length, .. }) = ws.shape_of("part_a_1") else {
        panic!()
    };
    assert!((length - 0.0001).abs() < 1e-12);
    let p = ws.objects["part_a_tray"].world_pose.translation.vector;
    assert!((p.x - 0.0055).abs() < 1e-12);
    assert_eq!(ws.units.length, "millimeter");
}

#[test]
fn external_shapes_load() {
    let ws =
        workstation::load_file(&instance_dir().join("kittingInstancesExternalShape.xml")).unwrap();
    let shape = ws.skus["stock_keeping_unit_part_d"].shape.as_ref().unwrap();
    assert!(matches!(shape, Shape::External { model_file, .. } if model_file == "model/Part_d.gl"));
}

#[test]
fn grasp_poses_are_kept_as_unmodelled() {
    let ws = workstation::load_file(&instance_dir().join("kittingInstancesGrasp.xml")).unwrap();
    assert!(
        ws.unmodelled
            .iter()
            .any(|u| u.path.ends_with("Sku/InternalShape/GraspPose")),
        "{:?}",
        ws.unmodelled
    );
}

#[test]
fn soap_document_workstation_loads() {
    let ws = workstation::load_file(&test_peers::nist(
        "xml/soap/xmlInstanceFiles/soapInstances.xml",
    ))
    .unwrap();
    assert_eq!(ws.name, "kitting_workstation_1");
}

fn init1_edited(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(instance_dir().join("kittingInstancesInit1.xml")).unwrap();
    assert!(text.contains(from));
    text.replacen(from, to, 1)
}

#[test]
fn dangling_ref_object_is_an_error_naming_object_and_place() {
    let text = init1_edited(
        "<RefObjectName>part_a_tray</RefObjectName>",
        "<RefObjectName>no_such_tray</RefObjectName>",
    );
    let err = workstation::load_str("bad.xml", &text).unwrap_err();
    let WorkstationError::Dangling {
        loc,
        object,
        target,
        ..
    } = &err
    else {
        panic!("{err}")
    };
    assert_eq!(
        (object.as_str(), target.as_str()),
        ("part_a_1", "no_such_tray")
    );
    assert_eq!(loc.file, "bad.xml");
    let line = text
        .lines()
        .position(|l| l.contains("<Name>part_a_1_pose</Name>"))
        .unwrap();
    assert_eq!(loc.pos.line as usize, line, "{err}"); // the PrimaryLocation line, just above
    assert!(err.to_string().contains("bad.xml:"), "{err}");
}

#[test]
fn chain_not_ending_at_workstation_is_an_error() {
    // The tray's location is dropped: its parts' chains end at the tray.
    let text = init1_edited(
        "<PrimaryLocation xsi:type=\"PoseOnlyLocationType\">\n      <Name>part_a_tray_pose</Name>",
        "<SecondaryLocation xsi:type=\"PoseOnlyLocationType\">\n      <Name>part_a_tray_pose</Name>",
    )
    .replacen("</PrimaryLocation>\n    <SkuName>stock_keeping_unit_parts_tray</SkuName>\n    <SerialNumber>6", "</SecondaryLocation>\n    <SkuName>stock_keeping_unit_parts_tray</SkuName>\n    <SerialNumber>6", 1);
    let err = workstation::load_str("unrooted.xml", &text).unwrap_err();
    let WorkstationError::Unrooted { end, loc, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(end, "part_a_tray");
    assert!(loc.pos.line > 1, "{err}");
}

#[test]
fn cycle_is_an_error() {
    let text = init1_edited(
        "<RefObjectName>kitting_workstation_1</RefObjectName>\n      <Point>\n        <Name>part_a_tray_point</Name>",
        "<RefObjectName>part_a_1</RefObjectName>\n      <Point>\n        <Name>part_a_tray_point</Name>",
    );
    let err = workstation::load_str("cycle.xml", &text).unwrap_err();
    assert!(matches!(err, WorkstationError::Cycle { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("part_a_tray -> part_a_1 -> part_a_tray")
            || err
                .to_string()
                .contains("part_a_1 -> part_a_tray -> part_a_1"),
        "{err}"
    );
}

#[test]
fn malformed_xml_names_the_line() {
    let err = workstation::load_str(
        "m.xml",
        "<KittingWorkstation>\n<Name>x</Nome>\n</KittingWorkstation>",
    )
    .unwrap_err();
    assert!(matches!(err, WorkstationError::Xml(_)), "{err}");
    assert!(err.to_string().starts_with("m.xml:2:"), "{err}");
}
