//! Plain rows: what the SQL layer writes and reads, independent of any database driver.

/// One SQL value.
#[derive(Debug, Clone, PartialEq)]
pub enum SqlValue {
    /// NULL.
    Null,
    /// An integer (booleans are 0/1).
    Integer(i64),
    /// A double-precision number; exact through SQLite REAL and PostgreSQL DOUBLE PRECISION.
    Real(f64),
    /// Text.
    Text(String),
}

/// One row of one table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The table.
    pub table: String,
    /// Column names and values, in the table's column order.
    pub columns: Vec<(String, SqlValue)>,
}

impl Row {
    /// The value of a column, if the row has it.
    pub fn get(&self, column: &str) -> Option<&SqlValue> {
        self.columns
            .iter()
            .find(|(c, _)| c == column)
            .map(|(_, v)| v)
    }
}

impl SqlValue {
    /// The value as an SQL literal: text quoted with `''` escaping, reals in shortest exact form.
    pub fn literal(&self) -> String {
        match self {
            SqlValue::Null => "NULL".into(),
            SqlValue::Integer(i) => i.to_string(),
            SqlValue::Real(r) if r.is_finite() => format!("{r:?}"),
            SqlValue::Real(_) => "NULL".into(),
            SqlValue::Text(t) => format!("'{}'", t.replace('\'', "''")),
        }
    }
}

impl From<&str> for SqlValue {
    fn from(s: &str) -> Self {
        SqlValue::Text(s.to_string())
    }
}

impl From<String> for SqlValue {
    fn from(s: String) -> Self {
        SqlValue::Text(s)
    }
}

impl From<f64> for SqlValue {
    fn from(r: f64) -> Self {
        SqlValue::Real(r)
    }
}

impl From<i64> for SqlValue {
    fn from(i: i64) -> Self {
        SqlValue::Integer(i)
    }
}

impl From<bool> for SqlValue {
    fn from(b: bool) -> Self {
        SqlValue::Integer(i64::from(b))
    }
}

impl<T: Into<SqlValue>> From<Option<T>> for SqlValue {
    fn from(o: Option<T>) -> Self {
        o.map_or(SqlValue::Null, Into::into)
    }
}
