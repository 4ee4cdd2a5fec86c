//! The tables: one per SolidObject class (as NIST's generator made one per OWL class), plus
//! tables for what objects carry (locations, shapes, properties), SKUs and kit designs.

use super::Dialect;

/// A column's SQL type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// Text.
    Text,
    /// Double precision.
    Real,
    /// 64-bit integer.
    Integer,
}

/// A column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Name.
    pub name: String,
    /// Type.
    pub ty: ColumnType,
    /// Whether NULL is allowed.
    pub nullable: bool,
}

/// A table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table {
    /// Name.
    pub name: &'static str,
    /// Columns in order.
    pub columns: Vec<Column>,
    /// Primary key columns.
    pub key: &'static [&'static str],
}

fn col(name: &str, ty: ColumnType) -> Column {
    Column {
        name: name.to_string(),
        ty,
        nullable: false,
    }
}

fn opt(name: &str, ty: ColumnType) -> Column {
    Column {
        name: name.to_string(),
        ty,
        nullable: true,
    }
}

use ColumnType::{Integer as I, Real as R, Text as T};

/// A pose as seven columns: translation and unit quaternion.
pub const POSE: [&str; 7] = ["x", "y", "z", "qi", "qj", "qk", "qw"];

/// Where in the source file a row came from.
fn source() -> [Column; 2] {
    [col("src_line", I), col("src_col", I)]
}

/// The class tables, one per SolidObject class of the model.
pub const CLASS_TABLES: &[&str] = &[
    "KittingWorkstation",
    "WorkTable",
    "Robot",
    "EndEffectorChangingStation",
    "EndEffectorHolder",
    "EndEffector",
    "Part",
    "PartsTray",
    "PartsBin",
    "KitTray",
    "Kit",
    "Slot",
    "LargeBoxWithKits",
    "LargeBoxWithEmptyKitTrays",
    "LargeContainer",
    "Base",
    "OtherSolidObject",
];

fn pose_columns(prefix: &str) -> Vec<Column> {
    POSE.iter()
        .map(|c| col(&format!("{prefix}{c}"), R))
        .collect()
}

fn class_table(name: &'static str) -> Table {
    let mut columns = vec![col("_NAME", T), opt("concrete_class", T), opt("sku", T)];
    columns.extend(pose_columns("world_"));
    columns.extend(source());
    Table {
        name,
        columns,
        key: &["_NAME"],
    }
}

/// Every table, in creation order.
pub fn tables() -> Vec<Table> {
    let mut out = vec![Table {
        name: "Workstation",
        columns: vec![
            col("_NAME", T),
            col("source", T),
            col("length_unit", T),
            col("angle_unit", T),
            col("weight_unit", T),
        ],
        key: &["_NAME"],
    }];
    out.extend(CLASS_TABLES.iter().map(|n| class_table(n)));
    let mut location = vec![
        col("object", T),
        col("role", T),
        col("ord", I),
        col("_NAME", T),
        col("xsi_type", T),
        col("kind", T),
        col("ref_object", T),
    ];
    location.extend(pose_columns(""));
    location.extend(source());
    out.push(Table {
        name: "PhysicalLocation",
        columns: location,
        key: &["object", "role", "ord"],
    });
    out.push(Table {
        name: "Shape",
        columns: vec![
            col("owner", T),
            col("owner_kind", T),
            col("shape_type", T),
            opt("length", R),
            opt("width", R),
            opt("height", R),
            opt("diameter", R),
            opt("has_top", I),
            opt("model_name", T),
            opt("model_type", T),
            opt("model_file", T),
        ],
        key: &["owner", "owner_kind"],
    });
    out.push(Table {
        name: "ObjectProperty",
        columns: vec![col("object", T), col("key", T), col("value", T)],
        key: &["object", "key"],
    });
    let mut sku = vec![col("_NAME", T), col("description", T), opt("weight", R)];
    sku.extend(source());
    out.push(Table {
        name: "StockKeepingUnit",
        columns: sku,
        key: &["_NAME"],
    });
    out.push(Table {
        name: "SkuEndEffector",
        columns: vec![col("sku", T), col("ord", I), col("end_effector", T)],
        key: &["sku", "ord"],
    });
    let mut design = vec![col("_NAME", T), col("kit_tray_sku", T)];
    design.extend(source());
    out.push(Table {
        name: "KitDesign",
        columns: design,
        key: &["_NAME"],
    });
    let mut prp = vec![
        col("design", T),
        col("ord", I),
        col("_NAME", T),
        col("sku", T),
    ];
    prp.extend(pose_columns(""));
    out.push(Table {
        name: "PartRefAndPose",
        columns: prp,
        key: &["design", "ord"],
    });
    let mut unmodelled = vec![col("ord", I), col("path", T)];
    unmodelled.extend(source());
    out.push(Table {
        name: "UnmodelledElement",
        columns: unmodelled,
        key: &["ord"],
    });
    out
}

fn sql_type(d: Dialect, t: ColumnType) -> &'static str {
    match (d, t) {
        (_, ColumnType::Text) => "TEXT",
        (Dialect::Sqlite, ColumnType::Real) => "REAL",
        (Dialect::Postgres, ColumnType::Real) => "DOUBLE PRECISION",
        (Dialect::Sqlite, ColumnType::Integer) => "INTEGER",
        (Dialect::Postgres, ColumnType::Integer) => "BIGINT",
    }
}

/// `CREATE TABLE IF NOT EXISTS` for a table. Column names are quoted: `key` is reserved in some
/// dialects.
pub fn create_table(d: Dialect, t: &Table) -> String {
    let mut parts: Vec<String> = t
        .columns
        .iter()
        .map(|c| {
            let null = if c.nullable { "" } else { " NOT NULL" };
            format!("\"{}\" {}{null}", c.name, sql_type(d, c.ty))
        })
        .collect();
    let key: Vec<String> = t.key.iter().map(|k| format!("\"{k}\"")).collect();
    parts.push(format!("PRIMARY KEY ({})", key.join(", ")));
    format!(
        "CREATE TABLE IF NOT EXISTS \"{}\" (\n  {}\n)",
        t.name,
        parts.join(",\n  ")
    )
}
