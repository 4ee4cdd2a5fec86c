//! Opening kitfleet's SQL stores: the kb-store, the orchestrator and a cell's world model all
//! take one URL, where a file path or `sqlite:` URL means an embedded SQLite file (created if
//! missing) and `postgres://` a PostgreSQL server, and reach it through sqlx's `Any` driver.

use sqlx::AnyPool;
use sqlx::any::AnyPoolOptions;
use sqlx::migrate::Migrator;
use std::time::{SystemTime, UNIX_EPOCH};

/// Which database a URL selected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    /// A SQLite file, created if missing.
    Sqlite,
    /// A PostgreSQL server.
    Postgres,
}

/// Why a store could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The URL names no supported database.
    #[error("unsupported database URL {url:?}: use sqlite:PATH, a file path, or postgres://")]
    UnsupportedUrl {
        /// The URL given.
        url: String,
    },
    /// Could not connect.
    #[error("opening {url}: {source}")]
    Connect {
        /// The URL, without password.
        url: String,
        /// The driver's error.
        source: sqlx::Error,
    },
    /// A migration failed.
    #[error("migrating {url}: {source}")]
    Migrate {
        /// The URL, without password.
        url: String,
        /// The migrator's error.
        source: sqlx::migrate::MigrateError,
    },
}

/// What every kitfleet store can fail with, and what it was doing.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database could not be opened or migrated.
    #[error(transparent)]
    Open(#[from] OpenError),
    /// A query failed.
    #[error("{what}: {source}")]
    Query {
        /// What the store was doing.
        what: String,
        /// The driver's error.
        source: sqlx::Error,
    },
    /// A row the store cannot read back.
    #[error("corrupt row in {table}: {detail}")]
    Corrupt {
        /// The table.
        table: &'static str,
        /// What is wrong.
        detail: String,
    },
}

/// The error of a failed query, saying what the store was doing (for `map_err`).
pub fn query_err(what: impl Into<String>) -> impl FnOnce(sqlx::Error) -> StoreError {
    let what = what.into();
    move |source| StoreError::Query { what, source }
}

/// An open, migrated pool and the dialect its URL selected: what every store is built on.
#[derive(Debug, Clone)]
pub struct Database {
    /// The connections.
    pub pool: AnyPool,
    /// The database the URL selected.
    pub dialect: Dialect,
}

impl Database {
    /// Open (creating a SQLite file if needed) and migrate the database at `url` ([`open`]).
    pub async fn open(
        url: &str,
        migrator: impl FnOnce(Dialect) -> Migrator,
    ) -> Result<Database, OpenError> {
        let (pool, dialect) = open(url, migrator).await?;
        Ok(Database { pool, dialect })
    }

    /// Close the pool, waiting for connections to finish.
    pub async fn close(&self) {
        self.pool.close().await;
    }
}

/// The URL sqlx should connect to, and its dialect: bare paths become `sqlite://` URLs and
/// SQLite files are opened read-write-create.
pub fn normalise(url: &str) -> Result<(String, Dialect), OpenError> {
    if url.starts_with("postgres://") || url.starts_with("postgresql://") {
        return Ok((url.to_string(), Dialect::Postgres));
    }
    let sqlite = if url.starts_with("sqlite:") {
        url.to_string()
    } else if url.contains("://") {
        return Err(OpenError::UnsupportedUrl {
            url: url.to_string(),
        });
    } else {
        format!("sqlite://{url}")
    };
    if sqlite.contains("mode=") {
        return Ok((sqlite, Dialect::Sqlite));
    }
    let sep = if sqlite.contains('?') { '&' } else { '?' };
    Ok((format!("{sqlite}{sep}mode=rwc"), Dialect::Sqlite))
}

/// The URL with any password replaced, for messages.
pub fn redacted(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let userinfo = &url[scheme + 3..at];
            let user = userinfo.split(':').next().unwrap_or("");
            format!("{}{user}:***{}", &url[..scheme + 3], &url[at..])
        }
        _ => url.to_string(),
    }
}

/// Connect to `url` and run the dialect's migrations. SQLite gets one connection, which
/// serialises writers instead of failing them with SQLITE_BUSY, in WAL mode with
/// `synchronous=NORMAL`: a commit survives the process being killed (what a restart test and
/// a crashed service need) without an fsync per commit, which cost 10-20 ms a push; only a
/// power loss or OS crash can take the last commits back.
pub async fn open(
    url: &str,
    migrator: impl FnOnce(Dialect) -> Migrator,
) -> Result<(AnyPool, Dialect), OpenError> {
    sqlx::any::install_default_drivers();
    let (url, dialect) = normalise(url)?;
    let connections = match dialect {
        Dialect::Sqlite => 1,
        Dialect::Postgres => 4,
    };
    let pool = AnyPoolOptions::new()
        .max_connections(connections)
        .after_connect(move |conn, _| {
            Box::pin(async move {
                if dialect == Dialect::Sqlite {
                    sqlx::query("PRAGMA journal_mode=WAL")
                        .execute(&mut *conn)
                        .await?;
                    sqlx::query("PRAGMA synchronous=NORMAL")
                        .execute(&mut *conn)
                        .await?;
                }
                Ok(())
            })
        })
        .connect(&url)
        .await
        .map_err(|source| OpenError::Connect {
            url: redacted(&url),
            source,
        })?;
    migrator(dialect)
        .run(&pool)
        .await
        .map_err(|source| OpenError::Migrate {
            url: redacted(&url),
            source,
        })?;
    Ok((pool, dialect))
}

/// Now, in Unix milliseconds: the time column of every store.
pub fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_millis()).unwrap_or(i64::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_select_dialects() {
        assert_eq!(normalise("kb.db").unwrap().1, Dialect::Sqlite);
        assert_eq!(normalise("kb.db").unwrap().0, "sqlite://kb.db?mode=rwc");
        assert_eq!(
            normalise("sqlite:x.db?mode=ro").unwrap().0,
            "sqlite:x.db?mode=ro"
        );
        assert_eq!(normalise("postgres://u@h/db").unwrap().1, Dialect::Postgres);
        assert!(matches!(
            normalise("mysql://h/db"),
            Err(OpenError::UnsupportedUrl { .. })
        ));
    }

    #[test]
    fn passwords_are_redacted() {
        assert_eq!(
            redacted("postgres://u:secret@h/db"),
            "postgres://u:***@h/db"
        );
        assert_eq!(redacted("sqlite://a.db"), "sqlite://a.db");
    }
}
