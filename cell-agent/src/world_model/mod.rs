//! The execution world model (paper section 3.3): SQL tables generated from the ontology's
//! classes, filled from the cell's workstation file, and read back as the typed model.
//!
//! One code path serves SQLite (the embedded default, a file URL) and PostgreSQL (selected by a
//! `postgres://` URL) through sqlx's `Any` driver; the DDL differs per dialect and comes from
//! `ontology::sql`.

mod late_bind;
mod unfinished;

pub use late_bind::{StoredConstant, pose_text};

use ontology::sql::{Column, ColumnType, Dialect, Row, SqlValue, Table};
use ontology::workstation::Workstation;
use sqlx::any::AnyRow;
use sqlx::{AnyPool, AssertSqlSafe, Row as _};

/// A failure of the world-model database.
#[derive(Debug, thiserror::Error)]
pub enum WorldModelError {
    /// The database could not be opened.
    #[error("world model: {0}")]
    Open(#[from] sql_store::OpenError),
    /// The database could not be reached or a statement failed.
    #[error("world model database {url}: {source}")]
    Database {
        /// The URL, without credentials.
        url: String,
        /// What sqlx reported.
        #[source]
        source: sqlx::Error,
    },
    /// The rows read back do not form a valid workstation.
    #[error("world model {url}: rows do not form a workstation: {message}")]
    Rows {
        /// The URL, without credentials.
        url: String,
        /// What is wrong.
        message: String,
    },
}

/// A cell's world model database.
#[derive(Clone)]
pub struct WorldModel {
    pool: AnyPool,
    dialect: Dialect,
    url: String,
}

impl WorldModel {
    /// Open (creating if needed) the database at `url`: a path or `sqlite:` URL, or
    /// `postgres://...`.
    pub async fn open(url: &str) -> Result<WorldModel, WorldModelError> {
        // The tables come from the ontology (`create_schema`), not from migrations.
        let (pool, dialect) =
            sql_store::open(
                url,
                |_| sqlx::migrate::Migrator::with_migrations(Vec::new()),
            )
            .await?;
        let dialect = match dialect {
            sql_store::Dialect::Sqlite => Dialect::Sqlite,
            sql_store::Dialect::Postgres => Dialect::Postgres,
        };
        Ok(WorldModel {
            pool,
            dialect,
            url: sql_store::redacted(url),
        })
    }

    fn db(&self) -> impl Fn(sqlx::Error) -> WorldModelError + '_ {
        move |source| WorldModelError::Database {
            url: self.url.clone(),
            source,
        }
    }

    /// Create every table the ontology's classes generate, if missing.
    pub async fn create_schema(&self) -> Result<(), WorldModelError> {
        for table in ontology::sql::tables() {
            let ddl = ontology::sql::create_table(self.dialect, &table);
            sqlx::query(AssertSqlSafe(ddl))
                .execute(&self.pool)
                .await
                .map_err(self.db())?;
        }
        self.create_late_binding_schema().await?;
        self.create_unfinished_schema().await
    }

    /// Replace the model's contents with a workstation, in one transaction.
    pub async fn load(&self, ws: &Workstation) -> Result<(), WorldModelError> {
        let mut tx = self.pool.begin().await.map_err(self.db())?;
        for table in ontology::sql::tables() {
            let sql = format!("DELETE FROM \"{}\"", table.name);
            sqlx::query(AssertSqlSafe(sql))
                .execute(&mut *tx)
                .await
                .map_err(self.db())?;
        }
        let tables = ontology::sql::tables();
        for row in ontology::sql::rows(ws) {
            insert(&mut tx, &tables, &row).await.map_err(self.db())?;
        }
        tx.commit().await.map_err(self.db())
    }

    /// Every row of every table, typed by the generated schema.
    pub async fn rows(&self) -> Result<Vec<Row>, WorldModelError> {
        let mut out = Vec::new();
        for table in ontology::sql::tables() {
            out.extend(self.table_rows(&table).await?);
        }
        Ok(out)
    }

    async fn table_rows(&self, table: &Table) -> Result<Vec<Row>, WorldModelError> {
        let key: Vec<String> = table.key.iter().map(|k| format!("\"{k}\"")).collect();
        let sql = format!(
            "SELECT * FROM \"{}\" ORDER BY {}",
            table.name,
            key.join(", ")
        );
        let rows = sqlx::query(AssertSqlSafe(sql))
            .fetch_all(&self.pool)
            .await
            .map_err(self.db())?;
        rows.iter()
            .map(|r| decode_row(table, r).map_err(self.db()))
            .collect()
    }

    /// Read the whole model back as a workstation.
    pub async fn read_workstation(&self) -> Result<Workstation, WorldModelError> {
        let rows = self.rows().await?;
        ontology::sql::workstation_from_rows(&rows).map_err(|e| WorldModelError::Rows {
            url: self.url.clone(),
            message: e.to_string(),
        })
    }
}

/// Insert one row. A NULL is bound with its column's type: PostgreSQL refuses a text NULL for a
/// double precision column.
async fn insert(
    tx: &mut sqlx::Transaction<'_, sqlx::Any>,
    tables: &[Table],
    row: &Row,
) -> Result<(), sqlx::Error> {
    let column_type = |name: &str| {
        tables
            .iter()
            .find(|t| t.name == row.table)
            .and_then(|t| t.columns.iter().find(|c| c.name == name))
            .map_or(ColumnType::Text, |c| c.ty)
    };
    let names: Vec<String> = row
        .columns
        .iter()
        .map(|(c, _)| format!("\"{c}\""))
        .collect();
    let marks: Vec<String> = (1..=row.columns.len()).map(|i| format!("${i}")).collect();
    let sql = format!(
        "INSERT INTO \"{}\" ({}) VALUES ({})",
        row.table,
        names.join(", "),
        marks.join(", ")
    );
    let mut q = sqlx::query(AssertSqlSafe(sql));
    for (name, v) in &row.columns {
        q = match v {
            SqlValue::Null => match column_type(name) {
                ColumnType::Text => q.bind(Option::<String>::None),
                ColumnType::Real => q.bind(Option::<f64>::None),
                ColumnType::Integer => q.bind(Option::<i64>::None),
            },
            SqlValue::Integer(i) => q.bind(*i),
            SqlValue::Real(r) => q.bind(*r),
            SqlValue::Text(t) => q.bind(t.clone()),
        };
    }
    q.execute(&mut **tx).await.map(|_| ())
}

fn decode_row(table: &Table, r: &AnyRow) -> Result<Row, sqlx::Error> {
    let columns = table
        .columns
        .iter()
        .map(|c| Ok((c.name.clone(), decode_value(c, r)?)))
        .collect::<Result<Vec<_>, sqlx::Error>>()?;
    Ok(Row {
        table: table.name.to_string(),
        columns,
    })
}

fn decode_value(c: &Column, r: &AnyRow) -> Result<SqlValue, sqlx::Error> {
    let name = c.name.as_str();
    Ok(match c.ty {
        ColumnType::Text => r.try_get::<Option<String>, _>(name)?.into(),
        ColumnType::Real => r.try_get::<Option<f64>, _>(name)?.into(),
        ColumnType::Integer => r.try_get::<Option<i64>, _>(name)?.into(),
    })
}
