//! The execution world model as SQL: one table per ontology class, rows from an instance file.
//!
//! Design: as NIST's generator did (`AutoGen/*.sql`), each SolidObject class has its own table
//! (`Part`, `KitTray`, `EndEffector`, ...; subclasses outside the model go to
//! `OtherSolidObject` with their class name). Unlike NIST's generator, the classes' data
//! properties do not become per-class columns: what differs between classes (locations, shapes,
//! free-form properties such as `Capacity` or `SerialNumber`) lives in shared tables keyed by
//! object name. That keeps the schema fixed while the ontology grows, and makes the round trip
//! model -> rows -> model exact (poses as translation + unit quaternion in double precision).
//!
//! The crate knows nothing of database servers: it gives DDL text, plain rows and literal
//! INSERT statements for SQLite and PostgreSQL; the services run them through sqlx.

mod read;
mod rows;
mod tables;
mod value;

pub use read::{SqlError, workstation_from_rows};
pub use rows::rows;
pub use tables::{CLASS_TABLES, Column, ColumnType, Table, create_table, tables};
pub use value::{Row, SqlValue};

/// The SQL dialects kitfleet's services use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// SQLite (the embedded default).
    Sqlite,
    /// PostgreSQL (shared between hosts).
    Postgres,
}

/// The DDL statements that create every table (idempotent: `IF NOT EXISTS`).
pub fn schema(dialect: Dialect) -> Vec<String> {
    tables().iter().map(|t| create_table(dialect, t)).collect()
}

/// One INSERT statement per row, with literal values (both dialects accept the same text).
pub fn insert_statements(dialect: Dialect, rows: &[Row]) -> Vec<String> {
    let _ = dialect;
    rows.iter()
        .map(|r| {
            let cols: Vec<String> = r.columns.iter().map(|(c, _)| format!("\"{c}\"")).collect();
            let vals: Vec<String> = r.columns.iter().map(|(_, v)| v.literal()).collect();
            format!(
                "INSERT INTO \"{}\" ({}) VALUES ({})",
                r.table,
                cols.join(", "),
                vals.join(", ")
            )
        })
        .collect()
}
