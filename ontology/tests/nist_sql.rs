//! The SQL face of the world model: one table per class, rows from every NIST file, and the
//! rows read back into exactly the model they came from.

use ontology::sql::{self, Dialect, SqlValue};
use ontology::workstation::{self, Workstation};
use std::path::PathBuf;

fn every_workstation_file() -> Vec<PathBuf> {
    let dir = test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles");
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.push(test_peers::aprs("FanucWorkstationInstance.xml"));
    files.push(test_peers::aprs("MotomanWorkstationInstance.xml"));
    files.sort();
    files
}

fn assert_same(a: &Workstation, b: &Workstation) {
    for (name, o) in &a.objects {
        let p = &b.objects[name];
        assert!((o.world_pose.translation.vector - p.world_pose.translation.vector).norm() < 1e-9);
        assert_eq!(o, p, "{name}");
    }
    assert_eq!(a, b);
}

#[test]
fn rows_read_back_into_the_same_workstation() {
    for f in every_workstation_file() {
        let ws = workstation::load_file(&f).unwrap_or_else(|e| panic!("{e}"));
        let rows = sql::rows(&ws);
        let back =
            sql::workstation_from_rows(&rows).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_same(&ws, &back);
    }
}

#[test]
fn one_table_per_class_in_both_dialects() {
    for d in [Dialect::Sqlite, Dialect::Postgres] {
        let ddl = sql::schema(d);
        for class in [
            "Part",
            "KitTray",
            "EndEffector",
            "Robot",
            "WorkTable",
            "Slot",
            "PhysicalLocation",
        ] {
            assert!(
                ddl.iter()
                    .any(|s| s.starts_with(&format!("CREATE TABLE IF NOT EXISTS \"{class}\""))),
                "{class}"
            );
        }
        let real = if d == Dialect::Postgres {
            "DOUBLE PRECISION"
        } else {
            "REAL"
        };
        assert!(ddl.iter().any(|s| s.contains(real)));
    }
}

#[test]
fn every_row_names_a_table_and_its_columns() {
    let ws = workstation::load_file(&test_peers::nist(
        "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml",
    ))
    .unwrap();
    let tables = sql::tables();
    let rows = sql::rows(&ws);
    for r in &rows {
        let t = tables
            .iter()
            .find(|t| t.name == r.table)
            .unwrap_or_else(|| panic!("{}", r.table));
        let cols: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
        let row_cols: Vec<&str> = r.columns.iter().map(|(c, _)| c.as_str()).collect();
        assert_eq!(cols, row_cols, "{}", r.table);
    }
    let parts = rows.iter().filter(|r| r.table == "Part").count();
    assert_eq!(parts, 4);
    let inserts = sql::insert_statements(Dialect::Sqlite, &rows);
    assert_eq!(inserts.len(), rows.len());
    assert!(inserts[0].starts_with("INSERT INTO \"Workstation\""));
}

#[test]
fn literals_are_exact_and_escaped() {
    for v in [0.1_f64, 1.0 / 3.0, -2.5e-17, 8.75] {
        let lit = SqlValue::Real(v).literal();
        assert_eq!(lit.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{lit}");
    }
    assert_eq!(SqlValue::from("it's").literal(), "'it''s'");
}

#[test]
fn rows_missing_an_object_are_an_error() {
    let ws = workstation::load_file(&test_peers::nist(
        "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml",
    ))
    .unwrap();
    let rows: Vec<_> = sql::rows(&ws)
        .into_iter()
        .filter(|r| !(r.table == "Part" && r.get("_NAME") == Some(&SqlValue::from("part_a_1"))))
        .collect();
    let err = sql::workstation_from_rows(&rows).unwrap_err();
    assert!(err.to_string().contains("part_a_1"), "{err}");
}
