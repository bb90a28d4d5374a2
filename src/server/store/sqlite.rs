//! The embedded store: one SQLite file (`data_dir/powderbed.sqlite3`) in WAL mode, used by
//! this process alone.
//!
//! `synchronous = FULL`: a job is on disk before its `201` leaves, even across a power cut
//! (NORMAL would survive `kill -9` but not that). Statements are short; nothing holds a
//! transaction while a response streams. SQLite serializes writers, so the claim of the
//! oldest job is one `UPDATE ... WHERE seq = (SELECT ... LIMIT 1)`, and the queue bound one
//! `INSERT ... SELECT ... WHERE (SELECT COUNT(*) ...) < ?`. Leases are kept in this
//! process's clock (unix milliseconds).

use super::dialects::millis;
use super::rows::{self, JobRow, corrupt};
use super::write;
use super::{
    Claim, Expiry, Heartbeat, Inserted, JobStore, JobWithSpec, ListQuery, NewJob, Reaped,
    Recovered, StoreError, StoreResult, migrate, to_i64,
};
use crate::server::model::{JobRecord, JobStatus, Snapshot, rfc3339};
use futures_util::future::BoxFuture;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use sqlx::{Row, Sqlite};
use std::path::Path;
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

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
        migrate::migrate(&migrate::SQLITE, &pool).await?;
        Ok(Self { pool })
    }
}

impl SqliteStore {
    async fn get_snap(&self, id: Uuid) -> StoreResult<Option<Snapshot>> {
        let row = sql!("SELECT ", cols!(), " FROM jobs WHERE id = ?")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.as_ref().map(rows::snapshot).transpose()
    }

    async fn insert_job(&self, job: NewJob) -> StoreResult<Inserted> {
        // One statement: SQLite runs it under its write lock, so the count and the insert
        // cannot interleave with another submission.
        let res = write::insert::<Sqlite>(&job, Some(job.max_queued), None)
            .build()
            .execute(&self.pool)
            .await;
        let existing = |key: Option<String>| async move {
            match key {
                Some(k) => self.by_key(k).await,
                None => Ok(None),
            }
        };
        match res {
            Ok(done) if done.rows_affected() == 1 => Ok(Inserted::Created(job.rec)),
            // Full; but a retry of a stored job is answered even then.
            Ok(_) => Ok(match existing(job.idempotency_key.clone()).await? {
                Some((rec, spec)) => Inserted::Existing(rec, spec),
                None => Inserted::QueueFull,
            }),
            Err(sqlx::Error::Database(e)) if e.is_unique_violation() => {
                let (rec, spec) = existing(job.idempotency_key.clone())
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
            Some(row) => Ok(Some((rows::record(&row)?, row.try_get("spec")?))),
        }
    }

    async fn list_jobs(&self, q: ListQuery) -> StoreResult<Vec<Snapshot>> {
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
        rows.iter().map(rows::snapshot).collect()
    }

    async fn claim_job(&self, c: Claim) -> StoreResult<Option<JobRecord>> {
        let row = write::claim::<Sqlite>(&c).build().fetch_optional(&self.pool).await?;
        row.as_ref().map(rows::record).transpose()
    }

    async fn heartbeat_job(&self, b: Heartbeat) -> StoreResult<bool> {
        let res = write::heartbeat::<Sqlite>(&b).build().execute(&self.pool).await?;
        Ok(res.rows_affected() == 1)
    }

    /// Running jobs whose lease ends before `before_ms` (every one: `i64::MAX`; a job
    /// claimed before leases existed has none): failed once they have used `max_attempts`
    /// (`how` says why they ended), else accepted again; what happened to each.
    async fn end_attempts(
        &self,
        before_ms: i64,
        how: &'static str,
        requeued_msg: &'static str,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> StoreResult<Vec<Reaped>> {
        let mut tx = self.pool.begin().await?;
        let fail = format!(
            "UPDATE jobs SET status = 'failed', message = 'the job''s process ended ' || attempts || ' times before it finished ({how}); not retried (max_attempts = ' || ? || ')', finished = ?, updated = ?, version = version + ?, lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL WHERE status = 'running' AND attempts >= ? AND IFNULL(lease_until, 0) < ? RETURNING id, lease_token, replica"
        );
        let failed = sqlx::query(sqlx::AssertSqlSafe(fail))
            .bind(i64::from(max_attempts))
            .bind(rfc3339(at))
            .bind(rfc3339(at))
            .bind(to_i64(bump))
            .bind(i64::from(max_attempts))
            .bind(before_ms)
            .fetch_all(&mut *tx)
            .await?;
        let requeue = format!(
            "UPDATE jobs SET status = 'accepted', message = '{requeued_msg}', started = NULL, placed = 0, version = version + ?, lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL WHERE status = 'running' AND IFNULL(lease_until, 0) < ? RETURNING id, lease_token, replica"
        );
        let requeued = sqlx::query(sqlx::AssertSqlSafe(requeue))
            .bind(to_i64(bump))
            .bind(before_ms)
            .fetch_all(&mut *tx)
            .await?;
        tx.commit().await?;
        rows::ended(&failed, &requeued)
    }
}

impl JobStore for SqliteStore {
    fn kind(&self) -> &'static str {
        "sqlite"
    }

    fn is_shared(&self) -> bool {
        false
    }

    fn insert(&self, job: NewJob) -> BoxFuture<'_, StoreResult<Inserted>> {
        Box::pin(self.insert_job(job))
    }

    fn snapshot(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Snapshot>>> {
        Box::pin(self.get_snap(id))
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

    fn list(&self, q: ListQuery) -> BoxFuture<'_, StoreResult<Vec<Snapshot>>> {
        Box::pin(self.list_jobs(q))
    }

    fn claim_next(&self, claim: Claim) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        Box::pin(self.claim_job(claim))
    }

    fn heartbeat(&self, beat: Heartbeat) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(self.heartbeat_job(beat))
    }

    fn finish(&self, rec: JobRecord, token: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let mut q = write::finish::<Sqlite>(&rec, token);
            let done = q.build().execute(&self.pool).await?;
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
            let mut q = write::dismiss::<Sqlite>(id, at, seen);
            let row = q.build().fetch_optional(&self.pool).await?;
            row.as_ref().map(rows::record).transpose()
        })
    }

    fn requeue(&self, id: Uuid, token: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let mut q = write::requeue::<Sqlite>(id, token, bump, "requeued at shutdown");
            let res = q.build().execute(&self.pool).await?;
            Ok(res.rows_affected() == 1)
        })
    }

    fn recover(
        &self,
        _replica: String,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Recovered>> {
        // Only this process uses the file: whatever was running died with its last run.
        Box::pin(async move {
            let ended = self
                .end_attempts(
                    i64::MAX,
                    "killed, aborted or a power cut",
                    "restarted",
                    max_attempts,
                    bump,
                    at,
                )
                .await?;
            Ok(Recovered::of(&ended))
        })
    }

    fn reap_expired(
        &self,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Vec<Reaped>>> {
        Box::pin(async move {
            self.end_attempts(
                millis(OffsetDateTime::now_utc()),
                "its lease expired: the service hung or lost its database",
                "requeued: its lease expired",
                max_attempts,
                bump,
                at,
            )
            .await
        })
    }

    fn live_claims(&self) -> BoxFuture<'_, StoreResult<Vec<(Uuid, Uuid)>>> {
        Box::pin(async move {
            let rows = sql!(
                "SELECT id, lease_token FROM jobs WHERE status = 'running' AND lease_until >= ?"
            )
            .bind(millis(OffsetDateTime::now_utc()))
            .fetch_all(&self.pool)
            .await?;
            let mut out = Vec::with_capacity(rows.len());
            for r in rows {
                let id: String = r.try_get("id")?;
                let token: Option<String> = r.try_get("lease_token")?;
                if let (Ok(id), Some(Ok(t))) =
                    (Uuid::parse_str(&id), token.as_deref().map(Uuid::parse_str))
                {
                    out.push((id, t));
                }
            }
            Ok(out)
        })
    }

    fn expire(&self, e: Expiry) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        // Each statement runs under SQLite's write lock: a job is marked once.
        Box::pin(async move {
            let mut rows = Vec::new();
            if let Some(before) = e.finished_before {
                rows.extend(
                    sql!("UPDATE jobs SET expired = ?, expired_reason = ?, updated = ?, version = version + 1 WHERE status = 'successful' AND expired IS NULL AND julianday(finished) <= julianday(?) RETURNING id")
                        .bind(rfc3339(e.at))
                        .bind(&e.age_reason)
                        .bind(rfc3339(e.at))
                        .bind(rfc3339(before))
                        .fetch_all(&self.pool)
                        .await?,
                );
            }
            if let Some(max) = e.max_bytes {
                // Newest first: a job goes once the newer ones with it take more than `max`.
                rows.extend(
                    sql!("UPDATE jobs SET expired = ?, expired_reason = ?, updated = ?, version = version + 1 WHERE expired IS NULL AND id IN (SELECT id FROM (SELECT id, SUM(COALESCE(results_bytes, 0)) OVER (ORDER BY julianday(finished) DESC, seq DESC) AS kept FROM jobs WHERE status = 'successful' AND expired IS NULL) WHERE kept > ?) RETURNING id")
                        .bind(rfc3339(e.at))
                        .bind(&e.quota_reason)
                        .bind(rfc3339(e.at))
                        .bind(to_i64(max))
                        .fetch_all(&self.pool)
                        .await?,
                );
            }
            rows.iter().map(|r| r.uuid("id")?.ok_or_else(|| corrupt("id"))).collect()
        })
    }

    fn set_results_bytes(&self, id: Uuid, bytes: u64) -> BoxFuture<'_, StoreResult<()>> {
        Box::pin(async move {
            write::results_bytes::<Sqlite>(id, bytes).build().execute(&self.pool).await?;
            Ok(())
        })
    }

    fn unmeasured(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        Box::pin(async move {
            let rows = sql!("SELECT id FROM jobs WHERE status = 'successful' AND expired IS NULL AND results_bytes IS NULL")
                .fetch_all(&self.pool)
                .await?;
            rows.iter().map(|r| r.uuid("id")?.ok_or_else(|| corrupt("id"))).collect()
        })
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let res = write::delete::<Sqlite>(id).build().execute(&self.pool).await?;
            Ok(res.rows_affected() == 1)
        })
    }

    fn count_by_status(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, u64)>>> {
        Box::pin(async move {
            let counts = sqlx::query_as("SELECT status, COUNT(*) FROM jobs GROUP BY status")
                .fetch_all(&self.pool)
                .await?;
            Ok(rows::status_counts(counts))
        })
    }

    fn ping(&self) -> BoxFuture<'_, StoreResult<()>> {
        Box::pin(async move {
            sqlx::query_scalar::<_, i64>("SELECT 1").fetch_one(&self.pool).await?;
            Ok(())
        })
    }

    study_methods!(Sqlite);
}
