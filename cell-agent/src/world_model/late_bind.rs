//! Late binding (paper section 3.1): a newly sensed pose goes into the object's
//! PrimaryLocation and world pose, and into the SystemConstant the vision action binds; every
//! update keeps the sim or camera time it was sensed at.

use nalgebra::Isometry3;
use ontology::sql::{CLASS_TABLES, Dialect};
use sqlx::{AssertSqlSafe, Row as _};

use super::{WorldModel, WorldModelError};

/// The DDL of the tables late binding adds beside the ontology's.
fn late_tables(dialect: Dialect) -> [String; 2] {
    let real = match dialect {
        Dialect::Sqlite => "REAL",
        Dialect::Postgres => "DOUBLE PRECISION",
    };
    [
        format!(
            "CREATE TABLE IF NOT EXISTS \"SensedPose\" (\"object\" TEXT PRIMARY KEY, \
             \"x\" {real}, \"y\" {real}, \"z\" {real}, \"qi\" {real}, \"qj\" {real}, \
             \"qk\" {real}, \"qw\" {real}, \"sensed_at\" {real} NOT NULL)"
        ),
        format!(
            "CREATE TABLE IF NOT EXISTS \"SystemConstantValue\" (\"name\" TEXT PRIMARY KEY, \
             \"value\" TEXT NOT NULL, \"object\" TEXT, \"sensed_at\" {real} NOT NULL)"
        ),
    ]
}

/// A SystemConstant's stored value: its text, the object it was located for, and when.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredConstant {
    /// The constant's name.
    pub name: String,
    /// The value as text (a pose is `x y z qi qj qk qw`).
    pub value: String,
    /// The object a vision action located the value for.
    pub object: Option<String>,
    /// When it was sensed or set, seconds.
    pub sensed_at: f64,
}

/// A pose as the seven numbers SQL stores.
/// Binds a pose's seven numbers (translation, then quaternion i j k w) in column order.
trait BindPose {
    fn bind_pose(self, numbers: [f64; 7]) -> Self;
}

impl<'q> BindPose for sqlx::query::Query<'q, sqlx::Any, sqlx::any::AnyArguments> {
    fn bind_pose(self, numbers: [f64; 7]) -> Self {
        numbers.into_iter().fold(self, |q, v| q.bind(v))
    }
}

fn pose_numbers(p: &Isometry3<f64>) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation.quaternion().coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
}

/// A pose as text, the form SystemConstantValue keeps.
pub fn pose_text(p: &Isometry3<f64>) -> String {
    pose_numbers(p).map(|v| v.to_string()).join(" ")
}

impl WorldModel {
    /// Create the late-binding tables (`SensedPose`, `SystemConstantValue`) if missing.
    pub async fn create_late_binding_schema(&self) -> Result<(), WorldModelError> {
        for ddl in late_tables(self.dialect) {
            sqlx::query(AssertSqlSafe(ddl))
                .execute(&self.pool)
                .await
                .map_err(self.db())?;
        }
        Ok(())
    }

    /// Write a sensed pose: the object's primary location becomes this pose relative to the
    /// workstation root, its world pose too, and `SensedPose` records when it was sensed.
    pub async fn late_bind(
        &self,
        object: &str,
        root: &str,
        pose: &Isometry3<f64>,
        sensed_at: f64,
    ) -> Result<(), WorldModelError> {
        let numbers = pose_numbers(pose);
        let mut tx = self.pool.begin().await.map_err(self.db())?;
        let located = "UPDATE \"PhysicalLocation\" SET \"ref_object\" = $1, \"kind\" = 'Pose', \
             \"xsi_type\" = 'PoseLocationType', \"x\" = $2, \"y\" = $3, \"z\" = $4, \"qi\" = $5, \
             \"qj\" = $6, \"qk\" = $7, \"qw\" = $8 WHERE \"object\" = $9 AND \"role\" = 'primary'";
        sqlx::query(located)
            .bind(root.to_string())
            .bind_pose(numbers)
            .bind(object.to_string())
            .execute(&mut *tx)
            .await
            .map_err(self.db())?;
        // The object is in exactly one class table; updating all of them keeps this free of
        // class knowledge.
        for table in CLASS_TABLES {
            let sql = format!(
                "UPDATE \"{table}\" SET \"world_x\" = $1, \"world_y\" = $2, \"world_z\" = $3, \
                 \"world_qi\" = $4, \"world_qj\" = $5, \"world_qk\" = $6, \"world_qw\" = $7 \
                 WHERE \"_NAME\" = $8"
            );
            sqlx::query(AssertSqlSafe(sql))
                .bind_pose(numbers)
                .bind(object.to_string())
                .execute(&mut *tx)
                .await
                .map_err(self.db())?;
        }
        sqlx::query("DELETE FROM \"SensedPose\" WHERE \"object\" = $1")
            .bind(object.to_string())
            .execute(&mut *tx)
            .await
            .map_err(self.db())?;
        sqlx::query(
            "INSERT INTO \"SensedPose\" (\"object\", \"x\", \"y\", \"z\", \"qi\", \"qj\", \
             \"qk\", \"qw\", \"sensed_at\") VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)",
        )
        .bind(object.to_string())
        .bind_pose(numbers)
        .bind(sensed_at)
        .execute(&mut *tx)
        .await
        .map_err(self.db())?;
        tx.commit().await.map_err(self.db())
    }

    /// When an object's pose was last sensed, if ever.
    pub async fn sensed_at(&self, object: &str) -> Result<Option<f64>, WorldModelError> {
        let row = sqlx::query("SELECT \"sensed_at\" FROM \"SensedPose\" WHERE \"object\" = $1")
            .bind(object.to_string())
            .fetch_optional(&self.pool)
            .await
            .map_err(self.db())?;
        row.map(|r| r.try_get::<f64, _>("sensed_at"))
            .transpose()
            .map_err(self.db())
    }

    /// Store a SystemConstant's value (replacing the previous one).
    pub async fn store_constant(&self, c: &StoredConstant) -> Result<(), WorldModelError> {
        let mut tx = self.pool.begin().await.map_err(self.db())?;
        sqlx::query("DELETE FROM \"SystemConstantValue\" WHERE \"name\" = $1")
            .bind(c.name.clone())
            .execute(&mut *tx)
            .await
            .map_err(self.db())?;
        sqlx::query(
            "INSERT INTO \"SystemConstantValue\" (\"name\", \"value\", \"object\", \
             \"sensed_at\") VALUES ($1, $2, $3, $4)",
        )
        .bind(c.name.clone())
        .bind(c.value.clone())
        .bind(c.object.clone())
        .bind(c.sensed_at)
        .execute(&mut *tx)
        .await
        .map_err(self.db())?;
        tx.commit().await.map_err(self.db())
    }

    /// Every stored SystemConstant value, by name.
    pub async fn constants(&self) -> Result<Vec<StoredConstant>, WorldModelError> {
        let rows = sqlx::query(
            "SELECT \"name\", \"value\", \"object\", \"sensed_at\" FROM \"SystemConstantValue\" \
             ORDER BY \"name\"",
        )
        .fetch_all(&self.pool)
        .await
        .map_err(self.db())?;
        rows.iter()
            .map(|r| {
                Ok(StoredConstant {
                    name: r.try_get("name")?,
                    value: r.try_get("value")?,
                    object: r.try_get("object")?,
                    sensed_at: r.try_get("sensed_at")?,
                })
            })
            .collect::<Result<_, sqlx::Error>>()
            .map_err(self.db())
    }
}
