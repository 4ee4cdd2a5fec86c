//! Every version of every skill, the registered workstations, skill sets and the plan library,
//! in SQL: SQLite by default (a path or `sqlite:` URL), PostgreSQL by `postgres://` URL.
//!
//! All queries go through sqlx's `Any` driver with portable SQL (`$N` parameters, integers as
//! `BIGINT`), so each migration (`migrations/0001_kb.sql`, `0002_ontology.sql`) serves both
//! dialects. Versions are
//! append-only: a push adds rows, nothing is ever rewritten, so every version stays showable.

use sqlx::any::AnyRow;
use sqlx::migrate::{Migration, MigrationType, Migrator};
use sqlx::{Row, SqlSafeStr};
use wire::msg;

use crate::error::StoreError;
pub use sql_store::Dialect;
use sql_store::now_ms;

mod ontology;
pub use ontology::{NewOntologyVersion, StoredOntology};

type Result<T> = std::result::Result<T, StoreError>;

use sql_store::{Database, query_err};

/// One stored version of one skill document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StoredSkill {
    /// The document's name (its key chunk under `kb/skills/`).
    pub name: String,
    /// 1, 2, ... per name.
    pub version: u64,
    /// Lower-case hex SHA-256 of `xml`.
    pub content_hash: String,
    /// The document text.
    pub xml: String,
    /// Who or what pushed it.
    pub origin: String,
    /// When it was accepted, Unix milliseconds.
    pub pushed_ms: i64,
}

impl StoredSkill {
    /// The wire message published on `kb/skills/<name>`.
    pub fn to_msg(&self) -> msg::SkillDocument {
        msg::SkillDocument {
            name: self.name.clone(),
            version: self.version,
            content_hash: self.content_hash.clone(),
            xml: self.xml.clone(),
            origin: self.origin.clone(),
            pushed_at_ms: self.pushed_ms,
            ..Default::default()
        }
    }
}

/// A document to store as the next version of its name.
#[derive(Clone, Debug)]
pub struct NewVersion {
    /// The document's name.
    pub name: String,
    /// SHA-256 of `xml`, hex.
    pub content_hash: String,
    /// The document text.
    pub xml: String,
}

/// One plan of the library.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredPlan {
    /// Each step as its action name followed by its arguments.
    pub steps: Vec<Vec<String>>,
    /// How long the planner took to find it.
    pub planner_us: u64,
}

/// The kb-store's durable state.
#[derive(Clone, Debug)]
pub struct Store {
    db: Database,
}

fn migrator(_: Dialect) -> Migrator {
    Migrator::with_migrations(vec![
        Migration::new(
            1,
            "kb".into(),
            MigrationType::Simple,
            include_str!("../migrations/0001_kb.sql").into_sql_str(),
            false,
        ),
        Migration::new(
            2,
            "ontology".into(),
            MigrationType::Simple,
            include_str!("../migrations/0002_ontology.sql").into_sql_str(),
            false,
        ),
    ])
}

fn to_u64(v: i64, table: &'static str, column: &str) -> Result<u64> {
    u64::try_from(v).map_err(|_| StoreError::Corrupt {
        table,
        detail: format!("{column} = {v} is negative"),
    })
}

fn skill_row(row: &AnyRow) -> Result<StoredSkill> {
    let what = "reading a skill_versions row";
    let get = |c: &str| row.try_get::<String, _>(c).map_err(query_err(what));
    let version: i64 = row.try_get("version").map_err(query_err(what))?;
    Ok(StoredSkill {
        name: get("name")?,
        version: to_u64(version, "skill_versions", "version")?,
        content_hash: get("content_hash")?,
        xml: get("xml")?,
        origin: get("origin")?,
        pushed_ms: row.try_get("pushed_ms").map_err(query_err(what))?,
    })
}

/// Members of a skill set as stored: one `name<TAB>version` line each.
fn members_text(members: &[(String, u64)]) -> String {
    members.iter().map(|(n, v)| format!("{n}\t{v}\n")).collect()
}

fn members_parse(text: &str) -> Result<Vec<(String, u64)>> {
    text.lines()
        .map(|line| {
            let corrupt = || StoreError::Corrupt {
                table: "skill_sets",
                detail: format!("member line {line:?}"),
            };
            let (name, version) = line.split_once('\t').ok_or_else(corrupt)?;
            let version = version.parse().map_err(|_| corrupt())?;
            Ok((name.to_string(), version))
        })
        .collect()
}

/// Plan steps as stored: one line per step, action and arguments separated by spaces.
fn steps_text(steps: &[Vec<String>]) -> String {
    steps.iter().map(|s| s.join(" ") + "\n").collect()
}

fn steps_parse(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split_whitespace().map(str::to_string).collect())
        .collect()
}

const SKILL_COLUMNS: &str = "name, version, content_hash, xml, origin, pushed_ms";

impl Store {
    /// Open (creating if needed) and migrate the store at `url`.
    pub async fn open(url: &str) -> Result<Store> {
        // One migration serves both dialects (portable SQL).
        let db = Database::open(url, migrator)
            .await
            .map_err(StoreError::from)?;
        Ok(Store { db })
    }

    /// The dialect the URL selected.
    pub fn dialect(&self) -> Dialect {
        self.db.dialect
    }

    /// Close the pool, waiting for connections to finish.
    pub async fn close(&self) {
        self.db.close().await;
    }

    /// The latest version of every skill, by name.
    pub async fn latest(&self) -> Result<Vec<StoredSkill>> {
        let rows = sqlx::query(
            "SELECT s.name, s.version, s.content_hash, s.xml, s.origin, s.pushed_ms \
             FROM skill_versions s JOIN \
             (SELECT name, MAX(version) AS v FROM skill_versions GROUP BY name) m \
             ON s.name = m.name AND s.version = m.v ORDER BY s.name",
        )
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err("reading the latest skill versions"))?;
        rows.iter().map(skill_row).collect()
    }

    /// Every version of one skill, oldest first.
    pub async fn versions(&self, name: &str) -> Result<Vec<StoredSkill>> {
        let sql =
            format!("SELECT {SKILL_COLUMNS} FROM skill_versions WHERE name = $1 ORDER BY version");
        let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
            .bind(name)
            .fetch_all(&self.db.pool)
            .await
            .map_err(query_err(format!("reading the versions of {name}")))?;
        rows.iter().map(skill_row).collect()
    }

    /// One version of one skill.
    pub async fn version(&self, name: &str, version: u64) -> Result<Option<StoredSkill>> {
        let sql =
            format!("SELECT {SKILL_COLUMNS} FROM skill_versions WHERE name = $1 AND version = $2");
        let row = sqlx::query(sqlx::AssertSqlSafe(sql))
            .bind(name)
            .bind(i64::try_from(version).unwrap_or(i64::MAX))
            .fetch_optional(&self.db.pool)
            .await
            .map_err(query_err(format!("reading {name} version {version}")))?;
        row.as_ref().map(skill_row).transpose()
    }

    /// Store each document as the next version of its name, and record the resulting skill
    /// set, in one transaction: either all of it is stored or none.
    pub async fn insert(
        &self,
        docs: &[NewVersion],
        origin: &str,
        set_hash: &str,
        members: &[(String, u64)],
    ) -> Result<Vec<StoredSkill>> {
        let what = "storing pushed skills";
        let mut tx = self.db.pool.begin().await.map_err(query_err(what))?;
        let pushed_ms = now_ms();
        let mut stored = Vec::new();
        for doc in docs {
            let row = sqlx::query(
                "SELECT COALESCE(MAX(version), 0) AS v FROM skill_versions WHERE name = $1",
            )
            .bind(doc.name.as_str())
            .fetch_one(&mut *tx)
            .await
            .map_err(query_err(what))?;
            let latest: i64 = row.try_get("v").map_err(query_err(what))?;
            let version = latest + 1;
            sqlx::query(
                "INSERT INTO skill_versions (name, version, content_hash, xml, origin, pushed_ms) \
                 VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(doc.name.as_str())
            .bind(version)
            .bind(doc.content_hash.as_str())
            .bind(doc.xml.as_str())
            .bind(origin)
            .bind(pushed_ms)
            .execute(&mut *tx)
            .await
            .map_err(query_err(format!("storing {} version {version}", doc.name)))?;
            stored.push(StoredSkill {
                name: doc.name.clone(),
                version: to_u64(version, "skill_versions", "version")?,
                content_hash: doc.content_hash.clone(),
                xml: doc.xml.clone(),
                origin: origin.to_string(),
                pushed_ms,
            });
        }
        let members = members
            .iter()
            .map(|(n, v)| {
                let new = stored.iter().find(|s| &s.name == n).map(|s| s.version);
                (n.clone(), new.unwrap_or(*v))
            })
            .collect::<Vec<_>>();
        sqlx::query(
            "INSERT INTO skill_sets (set_hash, members, created_ms) VALUES ($1, $2, $3) \
             ON CONFLICT (set_hash) DO NOTHING",
        )
        .bind(set_hash)
        .bind(members_text(&members))
        .bind(pushed_ms)
        .execute(&mut *tx)
        .await
        .map_err(query_err("recording the skill set"))?;
        tx.commit().await.map_err(query_err(what))?;
        Ok(stored)
    }

    /// The skill versions a recorded skill set is made of.
    pub async fn skill_set(&self, set_hash: &str) -> Result<Option<Vec<(String, u64)>>> {
        let row = sqlx::query("SELECT members FROM skill_sets WHERE set_hash = $1")
            .bind(set_hash)
            .fetch_optional(&self.db.pool)
            .await
            .map_err(query_err(format!("reading skill set {set_hash}")))?;
        let Some(row) = row else { return Ok(None) };
        let text: String = row
            .try_get("members")
            .map_err(query_err("reading skill set members"))?;
        members_parse(&text).map(Some)
    }

    /// Register (or replace) a workstation file of the ontology under `name`.
    pub async fn put_workstation(&self, name: &str, xml: &str) -> Result<()> {
        sqlx::query(
            "INSERT INTO workstations (name, xml, registered_ms) VALUES ($1, $2, $3) \
             ON CONFLICT (name) DO UPDATE SET xml = excluded.xml, \
             registered_ms = excluded.registered_ms",
        )
        .bind(name)
        .bind(xml)
        .bind(now_ms())
        .execute(&self.db.pool)
        .await
        .map_err(query_err(format!("registering workstation {name}")))?;
        Ok(())
    }

    /// Every registered workstation as (name, xml), by name.
    pub async fn workstations(&self) -> Result<Vec<(String, String)>> {
        let rows = sqlx::query("SELECT name, xml FROM workstations ORDER BY name")
            .fetch_all(&self.db.pool)
            .await
            .map_err(query_err("reading workstations"))?;
        rows.iter()
            .map(|r| {
                let name = r
                    .try_get("name")
                    .map_err(query_err("reading workstations"))?;
                let xml = r
                    .try_get("xml")
                    .map_err(query_err("reading workstations"))?;
                Ok((name, xml))
            })
            .collect()
    }

    /// The library's plan for a design from a start state under a skill set, if one is stored.
    pub async fn plan(
        &self,
        design: &str,
        state_hash: &str,
        set_hash: &str,
    ) -> Result<Option<StoredPlan>> {
        let what = format!("looking up a plan for {design}");
        let row = sqlx::query(
            "SELECT steps, planner_us FROM plans \
             WHERE design = $1 AND state_hash = $2 AND set_hash = $3",
        )
        .bind(design)
        .bind(state_hash)
        .bind(set_hash)
        .fetch_optional(&self.db.pool)
        .await
        .map_err(query_err(&what))?;
        let Some(row) = row else { return Ok(None) };
        let steps: String = row.try_get("steps").map_err(query_err(&what))?;
        let us: i64 = row.try_get("planner_us").map_err(query_err(&what))?;
        Ok(Some(StoredPlan {
            steps: steps_parse(&steps),
            planner_us: to_u64(us, "plans", "planner_us")?,
        }))
    }

    /// Add a plan to the library; a plan already stored under the same key is kept.
    pub async fn put_plan(
        &self,
        design: &str,
        state_hash: &str,
        set_hash: &str,
        plan: &StoredPlan,
    ) -> Result<()> {
        sqlx::query(
            "INSERT INTO plans (design, state_hash, set_hash, steps, planner_us, created_ms) \
             VALUES ($1, $2, $3, $4, $5, $6) \
             ON CONFLICT (design, state_hash, set_hash) DO NOTHING",
        )
        .bind(design)
        .bind(state_hash)
        .bind(set_hash)
        .bind(steps_text(&plan.steps))
        .bind(i64::try_from(plan.planner_us).unwrap_or(i64::MAX))
        .bind(now_ms())
        .execute(&self.db.pool)
        .await
        .map_err(query_err(format!("storing a plan for {design}")))?;
        Ok(())
    }

    /// How many plans the library holds (all skill sets), for tests and status output.
    pub async fn plan_count(&self) -> Result<u64> {
        let row = sqlx::query("SELECT COUNT(*) AS n FROM plans")
            .fetch_one(&self.db.pool)
            .await
            .map_err(query_err("counting plans"))?;
        let n: i64 = row.try_get("n").map_err(query_err("counting plans"))?;
        to_u64(n, "plans", "count")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn members_and_steps_round_trip() {
        let m = vec![("a".to_string(), 1), ("b-c".to_string(), 12)];
        assert_eq!(members_parse(&members_text(&m)).unwrap(), m);
        let s = vec![vec!["init-robot".to_string(), "robot_1".into()]];
        assert_eq!(steps_parse(&steps_text(&s)), s);
    }
}
