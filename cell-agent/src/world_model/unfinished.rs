//! The kit a cell has begun and not yet cleared away, kept in the world model's database so
//! that an agent killed mid-kit knows, when it starts again, that its cell still holds a
//! half-built kit (the controller kept running) and must be cleared before the next one.

use sqlx::{AssertSqlSafe, Row as _};

use super::{WorldModel, WorldModelError};

/// One row at most: the assignment begun last and not cleared.
const TABLE: &str = "CREATE TABLE IF NOT EXISTS \"_UnfinishedKit\" \
     (\"slot\" BIGINT PRIMARY KEY, \"assignment_id\" TEXT NOT NULL)";

impl WorldModel {
    /// Create the unfinished-kit table, if missing.
    pub(super) async fn create_unfinished_schema(&self) -> Result<(), WorldModelError> {
        sqlx::query(AssertSqlSafe(TABLE))
            .execute(&self.pool)
            .await
            .map_err(self.db())?;
        Ok(())
    }

    /// Record that the cell began `assignment_id`: its cell is not clear until
    /// [`WorldModel::clear_unfinished`].
    pub async fn mark_unfinished(&self, assignment_id: &str) -> Result<(), WorldModelError> {
        let mut tx = self.pool.begin().await.map_err(self.db())?;
        sqlx::query("DELETE FROM \"_UnfinishedKit\"")
            .execute(&mut *tx)
            .await
            .map_err(self.db())?;
        sqlx::query("INSERT INTO \"_UnfinishedKit\" (\"slot\", \"assignment_id\") VALUES (1, $1)")
            .bind(assignment_id.to_string())
            .execute(&mut *tx)
            .await
            .map_err(self.db())?;
        tx.commit().await.map_err(self.db())
    }

    /// The cell is clear again (the kit shipped or scrapped and the cell restocked, or the
    /// kit never touched it).
    pub async fn clear_unfinished(&self) -> Result<(), WorldModelError> {
        sqlx::query("DELETE FROM \"_UnfinishedKit\"")
            .execute(&self.pool)
            .await
            .map_err(self.db())?;
        Ok(())
    }

    /// The assignment a previous run began and never cleared, if any.
    pub async fn unfinished(&self) -> Result<Option<String>, WorldModelError> {
        let row = sqlx::query("SELECT \"assignment_id\" FROM \"_UnfinishedKit\"")
            .fetch_optional(&self.pool)
            .await
            .map_err(self.db())?;
        row.map(|r| r.try_get::<String, _>("assignment_id"))
            .transpose()
            .map_err(self.db())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_kit_begun_is_remembered_by_the_next_run_until_cleared() {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("cell.sqlite").display());
        let first = WorldModel::open(&url).await.unwrap();
        first.create_schema().await.unwrap();
        assert_eq!(first.unfinished().await.unwrap(), None);
        first.mark_unfinished("1.0@1").await.unwrap();
        first.mark_unfinished("1.1@1").await.unwrap();
        first.pool.close().await;

        // A new run on the same file, as after a SIGKILL mid-kit.
        let next = WorldModel::open(&url).await.unwrap();
        next.create_schema().await.unwrap();
        assert_eq!(next.unfinished().await.unwrap().as_deref(), Some("1.1@1"));
        next.clear_unfinished().await.unwrap();
        assert_eq!(next.unfinished().await.unwrap(), None);
    }
}
