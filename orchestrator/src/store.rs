//! Durable orders and kit states in SQL: SQLite by default, PostgreSQL by `postgres://` URL.
//!
//! **One code path.** Every query goes through sqlx's `Any` driver with portable SQL (`$N`
//! parameters, `RETURNING`, `ON CONFLICT .. DO NOTHING`, integers as `BIGINT`, booleans as 0/1).
//! The dialects differ only in the migration's id column (`AUTOINCREMENT` against an identity
//! column), so the migrations are embedded twice, under `migrations/sqlite` and
//! `migrations/postgres`, and chosen by the URL's scheme; later migrations are the same text in
//! both, kept twice so that each directory is a dialect's whole schema.
//!
//! **Nothing lost, nothing duplicated.**
//! - An order is submitted with a client-chosen request id; submitting it again returns the first
//!   order and its kits, and creates nothing.
//! - A kit's state row is never rewritten once done, and never by a write of an older epoch.
//! - A kit is completed by one row of `completions`, keyed by the kit: the first report wins, a
//!   later one (a duplicate, or a stale cell's) is recognised and counted nowhere.
//! - Each attempt at a kit is one row of `kit_attempts`, keyed by the kit and its number.

use crate::assign::Change;
use crate::attempt::{Attempt, Outcome};
use crate::order::{CellId, Kit, KitId, KitState, Order, OrderId, OrderRequest, Priority};
use sqlx::any::AnyRow;
use sqlx::migrate::{Migration, MigrationType, Migrator};
use sqlx::{Row, SqlSafeStr};

/// A store error, with what was being done.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Opening, a query or reading a row back failed.
    #[error(transparent)]
    Sql(#[from] sql_store::StoreError),
    /// A request id was reused for a different order.
    #[error(
        "request id {request_id:?} was already used for order {order} ({design} x{quantity}), not this one"
    )]
    RequestConflict {
        /// The reused id.
        request_id: String,
        /// The order it names.
        order: OrderId,
        /// That order's design.
        design: String,
        /// That order's quantity.
        quantity: u32,
    },
    /// No such kit.
    #[error("unknown kit {0}")]
    UnknownKit(KitId),
}

impl From<sql_store::OpenError> for StoreError {
    fn from(e: sql_store::OpenError) -> Self {
        StoreError::Sql(e.into())
    }
}

type Result<T> = std::result::Result<T, StoreError>;

use sql_store::{Database, query_err};

pub use sql_store::Dialect;

/// Result of [`Store::submit`].
#[derive(Clone, Debug, PartialEq)]
pub struct Submitted {
    /// The order, new or the one first submitted with this request id.
    pub order: Order,
    /// Its kits as stored.
    pub kits: Vec<Kit>,
    /// `false` when the request id had been submitted before: nothing was created.
    pub fresh: bool,
}

/// Result of [`Store::complete`].
#[derive(Clone, Debug, PartialEq)]
pub enum Completed {
    /// This report completed the kit; `reconciled` when it came from an older epoch than the
    /// kit's current one (a cell that lost the kit finished it anyway).
    First {
        /// Whether the report's epoch was older than the kit's.
        reconciled: bool,
    },
    /// The kit had been completed already, by this cell and epoch.
    Duplicate {
        /// The cell that completed it first.
        cell: CellId,
        /// The epoch of the first completion.
        epoch: u32,
    },
}

/// One kit's completion record.
#[derive(Clone, Debug, PartialEq)]
pub struct CompletionRecord {
    /// The kit.
    pub kit: KitId,
    /// The cell that completed it.
    pub cell: CellId,
    /// The epoch it quoted.
    pub epoch: u32,
    /// Whether BuildKit verified it.
    pub verified: bool,
    /// Whether it came from a stale epoch.
    pub reconciled: bool,
}

/// The orchestrator's durable state.
#[derive(Clone, Debug)]
pub struct Store {
    db: Database,
}

fn migrator(dialect: Dialect) -> Migrator {
    let sqls = match dialect {
        Dialect::Sqlite => [
            include_str!("../migrations/sqlite/0001_orders.sql"),
            include_str!("../migrations/sqlite/0002_kit_attempts.sql"),
        ],
        Dialect::Postgres => [
            include_str!("../migrations/postgres/0001_orders.sql"),
            include_str!("../migrations/postgres/0002_kit_attempts.sql"),
        ],
    };
    let names = ["orders", "kit_attempts"];
    Migrator::with_migrations(
        sqls.into_iter()
            .zip(names)
            .zip(1..)
            .map(|((sql, name), version)| {
                Migration::new(
                    version,
                    name.into(),
                    MigrationType::Simple,
                    sql.into_sql_str(),
                    false,
                )
            })
            .collect(),
    )
}

use sql_store::now_ms;

impl Store {
    /// Open (creating if needed) and migrate the store at `url`.
    pub async fn open(url: &str) -> Result<Store> {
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

    /// Accept an order and create its queued kits, or return the order first submitted with the
    /// same request id. Validate the design ([`crate::Schedule::check`]) before calling this.
    pub async fn submit(&self, request: &OrderRequest) -> Result<Submitted> {
        if let Some(existing) = self.order_by_request(&request.request_id).await? {
            return self.resubmitted(request, existing).await;
        }
        match self.insert_order(request).await {
            Ok(submitted) => Ok(submitted),
            // Another submitter won the race for this request id: return its order.
            Err(err) => match self.order_by_request(&request.request_id).await? {
                Some(existing) => self.resubmitted(request, existing).await,
                None => Err(err),
            },
        }
    }

    async fn resubmitted(&self, request: &OrderRequest, order: Order) -> Result<Submitted> {
        let same = order.design == request.design
            && order.quantity == request.quantity
            && order.priority == request.priority
            && order.due_ms == request.due_ms;
        if !same {
            return Err(StoreError::RequestConflict {
                request_id: order.request_id,
                order: order.id,
                design: order.design,
                quantity: order.quantity,
            });
        }
        let kits = self.kits_of(order.id).await?;
        Ok(Submitted {
            order,
            kits,
            fresh: false,
        })
    }

    async fn insert_order(&self, request: &OrderRequest) -> Result<Submitted> {
        let what = format!("submitting request {}", request.request_id);
        let mut tx = self.db.pool.begin().await.map_err(query_err(&what))?;
        let submitted_ms = now_ms();
        let row = sqlx::query(
            "INSERT INTO orders (request_id, design, quantity, priority, due_ms, submitted_ms) \
             VALUES ($1, $2, $3, $4, $5, $6) RETURNING id",
        )
        .bind(request.request_id.as_str())
        .bind(request.design.as_str())
        .bind(i64::from(request.quantity))
        .bind(request.priority.as_str())
        .bind(request.due_ms)
        .bind(submitted_ms)
        .fetch_one(&mut *tx)
        .await
        .map_err(query_err(&what))?;
        let id = OrderId(row.try_get("id").map_err(query_err(&what))?);
        let order = Order {
            id,
            request_id: request.request_id.clone(),
            design: request.design.clone(),
            quantity: request.quantity,
            priority: request.priority,
            due_ms: request.due_ms,
            submitted_ms,
        };
        let kits = Kit::of_order(&order);
        for kit in &kits {
            sqlx::query(
                "INSERT INTO kits (order_id, idx, design, priority, state, epoch, updated_ms) \
                 VALUES ($1, $2, $3, $4, 'queued', 0, $5)",
            )
            .bind(id.0)
            .bind(i64::from(kit.id.index))
            .bind(kit.design.as_str())
            .bind(kit.priority.as_str())
            .bind(submitted_ms)
            .execute(&mut *tx)
            .await
            .map_err(query_err(&what))?;
        }
        tx.commit().await.map_err(query_err(&what))?;
        Ok(Submitted {
            order,
            kits,
            fresh: true,
        })
    }

    async fn order_by_request(&self, request_id: &str) -> Result<Option<Order>> {
        let row = sqlx::query(
            "SELECT id, request_id, design, quantity, priority, due_ms, submitted_ms \
             FROM orders WHERE request_id = $1",
        )
        .bind(request_id)
        .fetch_optional(&self.db.pool)
        .await
        .map_err(query_err(format!("looking up request {request_id}")))?;
        row.as_ref().map(order_from_row).transpose()
    }

    /// One order.
    pub async fn order(&self, id: OrderId) -> Result<Option<Order>> {
        let row = sqlx::query(
            "SELECT id, request_id, design, quantity, priority, due_ms, submitted_ms \
             FROM orders WHERE id = $1",
        )
        .bind(id.0)
        .fetch_optional(&self.db.pool)
        .await
        .map_err(query_err(format!("reading order {id}")))?;
        row.as_ref().map(order_from_row).transpose()
    }

    /// Every order, oldest first.
    pub async fn orders(&self) -> Result<Vec<Order>> {
        let rows = sqlx::query(
            "SELECT id, request_id, design, quantity, priority, due_ms, submitted_ms \
             FROM orders ORDER BY id",
        )
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err("listing orders"))?;
        rows.iter().map(order_from_row).collect()
    }

    /// The kits of one order, in index order.
    pub async fn kits_of(&self, order: OrderId) -> Result<Vec<Kit>> {
        let rows = sqlx::query(
            "SELECT order_id, idx, design, priority, state, cell, action, reason, verified, epoch \
             FROM kits WHERE order_id = $1 ORDER BY idx",
        )
        .bind(order.0)
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err(format!("reading kits of order {order}")))?;
        rows.iter().map(kit_from_row).collect()
    }

    /// Every kit, in submission order: what [`crate::Schedule::restore`] takes after a restart.
    pub async fn kits(&self) -> Result<Vec<Kit>> {
        let rows = sqlx::query(
            "SELECT order_id, idx, design, priority, state, cell, action, reason, verified, epoch \
             FROM kits ORDER BY order_id, idx",
        )
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err("reading kits"))?;
        rows.iter().map(kit_from_row).collect()
    }

    /// One kit.
    pub async fn kit(&self, id: KitId) -> Result<Option<Kit>> {
        let row = sqlx::query(
            "SELECT order_id, idx, design, priority, state, cell, action, reason, verified, epoch \
             FROM kits WHERE order_id = $1 AND idx = $2",
        )
        .bind(id.order.0)
        .bind(i64::from(id.index))
        .fetch_optional(&self.db.pool)
        .await
        .map_err(query_err(format!("reading kit {id}")))?;
        row.as_ref().map(kit_from_row).transpose()
    }

    /// Persist a kit's state and epoch, unless it is done or the stored epoch is newer.
    /// Returns whether the row changed. Use [`Store::complete`] to mark a kit done.
    pub async fn save_kit(&self, kit: &Kit) -> Result<bool> {
        let (cell, action, reason) = state_columns(&kit.state);
        let state = match kit.state {
            // Done goes through `complete`, which keeps the exactly-once record.
            KitState::Done { .. } => return Ok(false),
            ref other => other.name(),
        };
        let done = sqlx::query(
            "UPDATE kits SET state = $1, cell = $2, action = $3, reason = $4, epoch = $5, \
             updated_ms = $6 WHERE order_id = $7 AND idx = $8 AND state <> 'done' AND epoch <= $5",
        )
        .bind(state)
        .bind(cell)
        .bind(action)
        .bind(reason)
        .bind(i64::from(kit.epoch))
        .bind(now_ms())
        .bind(kit.id.order.0)
        .bind(i64::from(kit.id.index))
        .execute(&self.db.pool)
        .await
        .map_err(query_err(format!("saving kit {}", kit.id)))?;
        Ok(done.rows_affected() == 1)
    }

    /// Persist the schedule's changes (revocations are messages, not state, and are skipped).
    pub async fn apply(&self, changes: &[Change]) -> Result<()> {
        let what = "persisting schedule changes";
        let mut tx = self.db.pool.begin().await.map_err(query_err(what))?;
        let now = now_ms();
        for change in changes {
            let (kit, state, cell, reason, epoch): (KitId, &str, Option<&str>, Option<&str>, _) =
                match change {
                    Change::Assigned { kit, cell, epoch } => {
                        (*kit, "assigned", Some(cell.0.as_str()), None, Some(*epoch))
                    }
                    Change::Queued { kit } => (*kit, "queued", None, None, None),
                    Change::Blocked { kit, reason } => {
                        (*kit, "blocked", None, Some(reason.as_str()), None)
                    }
                    Change::Failed { kit, reason } => {
                        (*kit, "failed", None, Some(reason.as_str()), None)
                    }
                    Change::Revoked { .. } => continue,
                };
            sqlx::query(
                "UPDATE kits SET state = $1, cell = $2, action = NULL, reason = $3, \
                 epoch = COALESCE($4, epoch), updated_ms = $5 \
                 WHERE order_id = $6 AND idx = $7 AND state <> 'done' \
                 AND epoch <= COALESCE($4, epoch)",
            )
            .bind(state)
            .bind(cell)
            .bind(reason)
            .bind(epoch.map(i64::from))
            .bind(now)
            .bind(kit.order.0)
            .bind(i64::from(kit.index))
            .execute(&mut *tx)
            .await
            .map_err(query_err(format!("persisting kit {kit}")))?;
        }
        tx.commit().await.map_err(query_err(what))?;
        Ok(())
    }

    /// Record that `cell` completed a kit under `epoch`: once per kit, whatever the epoch.
    pub async fn complete(
        &self,
        kit: KitId,
        cell: &CellId,
        epoch: u32,
        verified: bool,
    ) -> Result<Completed> {
        let what = format!("completing kit {kit}");
        let mut tx = self.db.pool.begin().await.map_err(query_err(&what))?;
        let row = sqlx::query("SELECT epoch FROM kits WHERE order_id = $1 AND idx = $2")
            .bind(kit.order.0)
            .bind(i64::from(kit.index))
            .fetch_optional(&mut *tx)
            .await
            .map_err(query_err(&what))?
            .ok_or(StoreError::UnknownKit(kit))?;
        let current: i64 = row.try_get("epoch").map_err(query_err(&what))?;
        let reconciled = i64::from(epoch) < current;
        let now = now_ms();
        let inserted = sqlx::query(
            "INSERT INTO completions (order_id, idx, cell, epoch, verified, reconciled, completed_ms) \
             VALUES ($1, $2, $3, $4, $5, $6, $7) ON CONFLICT (order_id, idx) DO NOTHING",
        )
        .bind(kit.order.0)
        .bind(i64::from(kit.index))
        .bind(cell.0.as_str())
        .bind(i64::from(epoch))
        .bind(i64::from(verified))
        .bind(i64::from(reconciled))
        .bind(now)
        .execute(&mut *tx)
        .await
        .map_err(query_err(&what))?;
        if inserted.rows_affected() == 0 {
            tx.rollback().await.map_err(query_err(&what))?;
            let first = self
                .completion(kit)
                .await?
                .ok_or(StoreError::UnknownKit(kit))?;
            return Ok(Completed::Duplicate {
                cell: first.cell,
                epoch: first.epoch,
            });
        }
        sqlx::query(
            "UPDATE kits SET state = 'done', cell = $1, action = NULL, reason = NULL, \
             verified = $2, updated_ms = $3 WHERE order_id = $4 AND idx = $5",
        )
        .bind(cell.0.as_str())
        .bind(i64::from(verified))
        .bind(now)
        .bind(kit.order.0)
        .bind(i64::from(kit.index))
        .execute(&mut *tx)
        .await
        .map_err(query_err(&what))?;
        tx.commit().await.map_err(query_err(&what))?;
        Ok(Completed::First { reconciled })
    }

    /// Record attempt number `number` (from 1) of a kit; recording it again changes nothing.
    pub async fn add_attempt(&self, kit: KitId, number: u32, attempt: &Attempt) -> Result<()> {
        sqlx::query(
            "INSERT INTO kit_attempts (order_id, kit_index, attempt, cell, epoch, outcome, reason, \
             at_ms) VALUES ($1, $2, $3, $4, $5, $6, $7, $8) \
             ON CONFLICT (order_id, kit_index, attempt) DO NOTHING",
        )
        .bind(kit.order.0)
        .bind(i64::from(kit.index))
        .bind(i64::from(number))
        .bind(attempt.cell.0.as_str())
        .bind(i64::from(attempt.epoch))
        .bind(attempt.outcome.as_str())
        .bind(attempt.reason.as_str())
        .bind(attempt.at_ms)
        .execute(&self.db.pool)
        .await
        .map_err(query_err(format!(
            "recording attempt {number} of kit {kit}"
        )))?;
        Ok(())
    }

    /// Every recorded attempt, by kit and number: what [`crate::Schedule::restore_attempts`] takes.
    pub async fn attempts(&self) -> Result<Vec<(KitId, Attempt)>> {
        let rows = sqlx::query(
            "SELECT order_id, kit_index, cell, epoch, outcome, reason, at_ms FROM kit_attempts \
             ORDER BY order_id, kit_index, attempt",
        )
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err("reading kit attempts"))?;
        rows.iter().map(attempt_from_row).collect()
    }

    /// A kit's completion record, if it has one.
    pub async fn completion(&self, kit: KitId) -> Result<Option<CompletionRecord>> {
        let row = sqlx::query(
            "SELECT order_id, idx, cell, epoch, verified, reconciled FROM completions \
             WHERE order_id = $1 AND idx = $2",
        )
        .bind(kit.order.0)
        .bind(i64::from(kit.index))
        .fetch_optional(&self.db.pool)
        .await
        .map_err(query_err(format!("reading completion of kit {kit}")))?;
        row.as_ref().map(completion_from_row).transpose()
    }

    /// Every completion record, in kit order.
    pub async fn completions(&self) -> Result<Vec<CompletionRecord>> {
        let rows = sqlx::query(
            "SELECT order_id, idx, cell, epoch, verified, reconciled FROM completions \
             ORDER BY order_id, idx",
        )
        .fetch_all(&self.db.pool)
        .await
        .map_err(query_err("listing completions"))?;
        rows.iter().map(completion_from_row).collect()
    }
}

/// The (cell, action, reason) columns of a state.
fn state_columns(state: &KitState) -> (Option<&str>, Option<&str>, Option<&str>) {
    match state {
        KitState::Queued => (None, None, None),
        KitState::Assigned { cell } | KitState::Done { cell, .. } => {
            (Some(cell.0.as_str()), None, None)
        }
        KitState::Building { cell, action } => (Some(cell.0.as_str()), Some(action), None),
        KitState::Blocked { reason } | KitState::Failed { reason } => (None, None, Some(reason)),
    }
}

fn corrupt(table: &'static str, detail: impl Into<String>) -> StoreError {
    sql_store::StoreError::Corrupt {
        table,
        detail: detail.into(),
    }
    .into()
}

fn get<'r, T>(row: &'r AnyRow, table: &'static str, column: &str) -> Result<T>
where
    T: sqlx::Decode<'r, sqlx::Any> + sqlx::Type<sqlx::Any>,
{
    row.try_get(column)
        .map_err(|e| corrupt(table, format!("{column}: {e}")))
}

fn narrow(table: &'static str, column: &str, value: i64) -> Result<u32> {
    u32::try_from(value).map_err(|_| corrupt(table, format!("{column} out of range: {value}")))
}

fn priority(table: &'static str, name: &str) -> Result<Priority> {
    Priority::parse(name).ok_or_else(|| corrupt(table, format!("unknown priority {name:?}")))
}

fn order_from_row(row: &AnyRow) -> Result<Order> {
    const T: &str = "orders";
    Ok(Order {
        id: OrderId(get(row, T, "id")?),
        request_id: get(row, T, "request_id")?,
        design: get(row, T, "design")?,
        quantity: narrow(T, "quantity", get(row, T, "quantity")?)?,
        priority: priority(T, &get::<String>(row, T, "priority")?)?,
        due_ms: get(row, T, "due_ms")?,
        submitted_ms: get(row, T, "submitted_ms")?,
    })
}

fn kit_from_row(row: &AnyRow) -> Result<Kit> {
    const T: &str = "kits";
    let id = KitId {
        order: OrderId(get(row, T, "order_id")?),
        index: narrow(T, "idx", get(row, T, "idx")?)?,
    };
    let cell = get::<Option<String>>(row, T, "cell")?.map(CellId);
    let text = |column| get::<Option<String>>(row, T, column).map(Option::unwrap_or_default);
    let need_cell = || {
        cell.clone()
            .ok_or_else(|| corrupt(T, format!("kit {id}: no cell")))
    };
    let state = match get::<String>(row, T, "state")?.as_str() {
        "queued" => KitState::Queued,
        "assigned" => KitState::Assigned { cell: need_cell()? },
        "building" => KitState::Building {
            cell: need_cell()?,
            action: text("action")?,
        },
        "done" => KitState::Done {
            cell: need_cell()?,
            verified: get::<i64>(row, T, "verified")? != 0,
        },
        "blocked" => KitState::Blocked {
            reason: text("reason")?,
        },
        "failed" => KitState::Failed {
            reason: text("reason")?,
        },
        other => return Err(corrupt(T, format!("kit {id}: unknown state {other:?}"))),
    };
    Ok(Kit {
        id,
        design: get(row, T, "design")?,
        priority: priority(T, &get::<String>(row, T, "priority")?)?,
        state,
        epoch: narrow(T, "epoch", get(row, T, "epoch")?)?,
    })
}

fn completion_from_row(row: &AnyRow) -> Result<CompletionRecord> {
    const T: &str = "completions";
    Ok(CompletionRecord {
        kit: KitId {
            order: OrderId(get(row, T, "order_id")?),
            index: narrow(T, "idx", get(row, T, "idx")?)?,
        },
        cell: CellId(get(row, T, "cell")?),
        epoch: narrow(T, "epoch", get(row, T, "epoch")?)?,
        verified: get::<i64>(row, T, "verified")? != 0,
        reconciled: get::<i64>(row, T, "reconciled")? != 0,
    })
}

fn attempt_from_row(row: &AnyRow) -> Result<(KitId, Attempt)> {
    const T: &str = "kit_attempts";
    let kit = KitId {
        order: OrderId(get(row, T, "order_id")?),
        index: narrow(T, "kit_index", get(row, T, "kit_index")?)?,
    };
    let outcome: String = get(row, T, "outcome")?;
    let attempt = Attempt {
        cell: CellId(get(row, T, "cell")?),
        epoch: narrow(T, "epoch", get(row, T, "epoch")?)?,
        outcome: Outcome::parse(&outcome)
            .ok_or_else(|| corrupt(T, format!("kit {kit}: unknown outcome {outcome:?}")))?,
        reason: get(row, T, "reason")?,
        at_ms: get(row, T, "at_ms")?,
    };
    Ok((kit, attempt))
}
