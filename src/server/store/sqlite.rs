//! The embedded store: one SQLite file (`data_dir/powderbed.sqlite3`) in WAL mode.
//!
//! `synchronous = FULL`: a job is on disk before its `201` leaves, even across a power cut
//! (NORMAL would survive `kill -9` but not that). Statements are short; nothing holds a
//! transaction while a response streams.

use super::{
    Inserted, JobStore, JobWithSpec, ListQuery, NewJob, Recovered, StoreError, StoreResult,
};
use crate::server::model::{JobRecord, JobStatus, parse_rfc3339, rfc3339};
use futures_util::future::BoxFuture;
use sqlx::migrate::{Migration, MigrationType, Migrator};
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteRow,
    SqliteSynchronous,
};
use sqlx::{Row, SqlSafeStr};
use std::path::Path;
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

/// The schema's versions, applied in order by sqlx's migrator (recorded in
/// `_sqlx_migrations`); embedded, so the binary needs no files beside it.
const MIGRATIONS: [(i64, &str, &str); 2] = [
    (1, "jobs", include_str!("../../../migrations/sqlite/0001_jobs.sql")),
    (2, "attempts", include_str!("../../../migrations/sqlite/0002_attempts.sql")),
];

fn migrator() -> Migrator {
    Migrator::with_migrations(
        MIGRATIONS
            .iter()
            .map(|(v, name, sql)| {
                Migration::new(
                    *v,
                    (*name).into(),
                    MigrationType::Simple,
                    (*sql).into_sql_str(),
                    false,
                )
            })
            .collect(),
    )
}

/// The columns of a [`JobRecord`], in `from_row`'s names.
macro_rules! cols {
    () => {
        "id, status, message, seed, placed, total, total_is_estimate, created, started, finished, updated, version, attempts"
    };
}

/// SQLite-backed [`JobStore`].
#[derive(Clone)]
pub struct SqliteStore {
    pool: SqlitePool,
}

impl SqliteStore {
    /// Opens (creating if needed) the database at `path`.
    pub async fn open(path: &Path) -> StoreResult<Self> {
        let opts = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(Duration::from_secs(5));
        let pool = SqlitePoolOptions::new().max_connections(4).connect_with(opts).await?;
        migrator()
            .run(&pool)
            .await
            .map_err(|e| StoreError(format!("migrating the database: {e}")))?;
        Ok(Self { pool })
    }
}

fn to_i64(x: u64) -> i64 {
    x as i64 // bit-preserving: seeds use the whole u64 range
}

fn from_row(row: &SqliteRow) -> StoreResult<JobRecord> {
    let bad = |what: &str| StoreError(format!("corrupt row: {what}"));
    let time = |col: &str| -> StoreResult<Option<OffsetDateTime>> {
        let s: Option<String> = row.try_get(col)?;
        match s {
            None => Ok(None),
            Some(s) => parse_rfc3339(&s).map(Some).ok_or_else(|| bad(col)),
        }
    };
    let id: String = row.try_get("id")?;
    let status: String = row.try_get("status")?;
    Ok(JobRecord {
        id: Uuid::parse_str(&id).map_err(|_| bad("id"))?,
        status: JobStatus::parse(&status).ok_or_else(|| bad("status"))?,
        message: row.try_get("message")?,
        seed: row.try_get::<i64, _>("seed")? as u64,
        placed: row.try_get::<i64, _>("placed")? as u64,
        total: row.try_get::<i64, _>("total")? as u64,
        total_is_estimate: row.try_get::<i64, _>("total_is_estimate")? != 0,
        created: time("created")?.ok_or_else(|| bad("created"))?,
        started: time("started")?,
        finished: time("finished")?,
        updated: time("updated")?.ok_or_else(|| bad("updated"))?,
        version: row.try_get::<i64, _>("version")? as u64,
        attempts: row.try_get::<i64, _>("attempts")? as u32,
    })
}

macro_rules! sql {
    ($($part:expr),+ $(,)?) => { sqlx::query(sqlx::AssertSqlSafe(concat!($($part),+))) };
}

impl SqliteStore {
    async fn get_rec(&self, id: Uuid) -> StoreResult<Option<JobRecord>> {
        let row = sql!("SELECT ", cols!(), " FROM jobs WHERE id = ?")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.as_ref().map(from_row).transpose()
    }

    async fn insert_job(&self, job: NewJob) -> StoreResult<Inserted> {
        let r = &job.rec;
        let res = sql!("INSERT INTO jobs (id, idempotency_key, spec, seed, status, message, placed, total, total_is_estimate, created, started, finished, updated, version) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
            .bind(r.id.to_string())
            .bind(job.idempotency_key.clone())
            .bind(job.spec.clone())
            .bind(to_i64(r.seed))
            .bind(r.status.as_str())
            .bind(r.message.clone())
            .bind(to_i64(r.placed))
            .bind(to_i64(r.total))
            .bind(r.total_is_estimate as i64)
            .bind(rfc3339(r.created))
            .bind(r.started.map(rfc3339))
            .bind(r.finished.map(rfc3339))
            .bind(rfc3339(r.updated))
            .bind(to_i64(r.version))
            .execute(&self.pool)
            .await;
        match res {
            Ok(_) => Ok(Inserted::Created(job.rec)),
            Err(sqlx::Error::Database(e)) if e.is_unique_violation() => {
                let key = job.idempotency_key.clone().unwrap_or_default();
                let (rec, spec) = self
                    .by_key(key)
                    .await?
                    .ok_or_else(|| StoreError("unique violation without a key".into()))?;
                Ok(Inserted::Existing(rec, spec))
            }
            Err(e) => Err(e.into()),
        }
    }

    async fn by_key(&self, key: String) -> StoreResult<Option<JobWithSpec>> {
        let row = sql!("SELECT ", cols!(), ", spec FROM jobs WHERE idempotency_key = ?")
            .bind(key)
            .fetch_optional(&self.pool)
            .await?;
        match row {
            None => Ok(None),
            Some(row) => Ok(Some((from_row(&row)?, row.try_get("spec")?))),
        }
    }

    async fn list_jobs(&self, q: ListQuery) -> StoreResult<Vec<JobRecord>> {
        let filter: String = if q.statuses.is_empty() {
            String::new()
        } else {
            let names: Vec<&str> = q.statuses.iter().map(|s| s.as_str()).collect();
            format!(",{},", names.join(","))
        };
        let before = match q.after {
            Some(id) => {
                let seq: Option<i64> = sqlx::query_scalar("SELECT seq FROM jobs WHERE id = ?")
                    .bind(id.to_string())
                    .fetch_optional(&self.pool)
                    .await?;
                seq.unwrap_or(i64::MAX)
            }
            None => i64::MAX,
        };
        let rows = sql!("SELECT ", cols!(), " FROM jobs WHERE seq < ? AND (? = '' OR instr(?, ',' || status || ',') > 0) ORDER BY seq DESC LIMIT ?")
            .bind(before)
            .bind(&filter)
            .bind(&filter)
            .bind(q.limit as i64)
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(from_row).collect()
    }

    async fn claim_job(&self, id: Uuid, at: OffsetDateTime) -> StoreResult<Option<JobRecord>> {
        let row = sql!("UPDATE jobs SET status = 'running', message = NULL, started = ?, updated = ?, version = version + 1, attempts = attempts + 1 WHERE id = ? AND status = 'accepted' RETURNING ", cols!())
            .bind(rfc3339(at))
            .bind(rfc3339(at))
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.as_ref().map(from_row).transpose()
    }
}

impl JobStore for SqliteStore {
    fn insert(&self, job: NewJob) -> BoxFuture<'_, StoreResult<Inserted>> {
        Box::pin(self.insert_job(job))
    }

    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        Box::pin(self.get_rec(id))
    }

    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobWithSpec>>> {
        Box::pin(self.by_key(key))
    }

    fn get_spec(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Vec<u8>>>> {
        Box::pin(async move {
            Ok(sqlx::query_scalar("SELECT spec FROM jobs WHERE id = ?")
                .bind(id.to_string())
                .fetch_optional(&self.pool)
                .await?)
        })
    }

    fn list(&self, q: ListQuery) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        Box::pin(self.list_jobs(q))
    }

    fn claim(&self, id: Uuid, at: OffsetDateTime) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        Box::pin(self.claim_job(id, at))
    }

    fn save_progress(&self, rec: JobRecord) -> BoxFuture<'_, StoreResult<()>> {
        Box::pin(async move {
            sql!("UPDATE jobs SET placed = ?, total = ?, total_is_estimate = ?, updated = ?, version = ? WHERE id = ? AND status = 'running'")
                .bind(to_i64(rec.placed))
                .bind(to_i64(rec.total))
                .bind(rec.total_is_estimate as i64)
                .bind(rfc3339(rec.updated))
                .bind(to_i64(rec.version))
                .bind(rec.id.to_string())
                .execute(&self.pool)
                .await?;
            Ok(())
        })
    }

    fn finish(&self, rec: JobRecord) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let done = sql!("UPDATE jobs SET status = ?, message = ?, placed = ?, total = ?, total_is_estimate = ?, finished = ?, updated = ?, version = ? WHERE id = ? AND status = 'running'")
                .bind(rec.status.as_str())
                .bind(rec.message.clone())
                .bind(to_i64(rec.placed))
                .bind(to_i64(rec.total))
                .bind(rec.total_is_estimate as i64)
                .bind(rec.finished.map(rfc3339))
                .bind(rfc3339(rec.updated))
                .bind(to_i64(rec.version))
                .bind(rec.id.to_string())
                .execute(&self.pool)
                .await?;
            Ok(done.rows_affected() == 1)
        })
    }

    fn dismiss(
        &self,
        id: Uuid,
        at: OffsetDateTime,
        seen: u64,
    ) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        Box::pin(async move {
            let row = sql!("UPDATE jobs SET status = 'dismissed', message = 'dismissed by request', finished = ?, updated = ?, version = MAX(version, ?) + 1 WHERE id = ? AND status IN ('accepted', 'running') RETURNING ", cols!())
                .bind(rfc3339(at))
                .bind(rfc3339(at))
                .bind(to_i64(seen))
                .bind(id.to_string())
                .fetch_optional(&self.pool)
                .await?;
            row.as_ref().map(from_row).transpose()
        })
    }

    fn requeue(&self, id: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            // Handed back, not ended by a crash: the attempt does not count.
            let res = sql!("UPDATE jobs SET status = 'accepted', message = 'requeued at shutdown', started = NULL, placed = 0, version = version + ?, attempts = MAX(attempts - 1, 0) WHERE status = 'running' AND id = ?")
                .bind(to_i64(bump))
                .bind(id.to_string())
                .execute(&self.pool)
                .await?;
            Ok(res.rows_affected() == 1)
        })
    }

    fn recover(
        &self,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Recovered>> {
        Box::pin(async move {
            let mut tx = self.pool.begin().await?;
            let failed = sql!("UPDATE jobs SET status = 'failed', message = 'the job''s process ended ' || attempts || ' times before it finished (killed, aborted or a power cut); not retried (max_attempts = ' || ? || ')', finished = ?, updated = ?, version = version + ? WHERE status = 'running' AND attempts >= ?")
                .bind(i64::from(max_attempts))
                .bind(rfc3339(at))
                .bind(rfc3339(at))
                .bind(to_i64(bump))
                .bind(i64::from(max_attempts))
                .execute(&mut *tx)
                .await?
                .rows_affected();
            let requeued = sql!("UPDATE jobs SET status = 'accepted', message = 'restarted', started = NULL, placed = 0, version = version + ? WHERE status = 'running'")
                .bind(to_i64(bump))
                .execute(&mut *tx)
                .await?
                .rows_affected();
            tx.commit().await?;
            Ok(Recovered { requeued, failed })
        })
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let res = sql!("DELETE FROM jobs WHERE id = ?")
                .bind(id.to_string())
                .execute(&self.pool)
                .await?;
            Ok(res.rows_affected() == 1)
        })
    }

    fn pending(&self) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>> {
        Box::pin(async move {
            let rows =
                sql!("SELECT ", cols!(), " FROM jobs WHERE status = 'accepted' ORDER BY seq")
                    .fetch_all(&self.pool)
                    .await?;
            rows.iter().map(from_row).collect()
        })
    }

    fn count_by_status(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, u64)>>> {
        Box::pin(async move {
            let rows = sql!("SELECT status, COUNT(*) AS n FROM jobs GROUP BY status")
                .fetch_all(&self.pool)
                .await?;
            let mut out = Vec::new();
            for r in rows {
                let s: String = r.try_get("status")?;
                let n: i64 = r.try_get("n")?;
                if let Some(s) = JobStatus::parse(&s) {
                    out.push((s, n as u64));
                }
            }
            Ok(out)
        })
    }

    fn ping(&self) -> BoxFuture<'_, StoreResult<()>> {
        Box::pin(async move {
            sqlx::query_scalar::<_, i64>("SELECT 1").fetch_one(&self.pool).await?;
            Ok(())
        })
    }
}
