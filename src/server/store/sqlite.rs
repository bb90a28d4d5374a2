//! The embedded store: one SQLite file (`data_dir/powderbed.sqlite3`) in WAL mode, used by
//! this process alone.
//!
//! `synchronous = FULL`: a job is on disk before its `201` leaves, even across a power cut
//! (NORMAL would survive `kill -9` but not that). Statements are short; nothing holds a
//! transaction while a response streams. SQLite serializes writers, so the claim of the
//! oldest job is one `UPDATE ... WHERE seq = (SELECT ... LIMIT 1)`, and the queue bound one
//! `INSERT ... SELECT ... WHERE (SELECT COUNT(*) ...) < ?`. Leases are kept in this
//! process's clock (unix milliseconds).

use super::rows::{self, JobRow, corrupt};
use super::{
    Claim, Expiry, Heartbeat, Inserted, JobStore, JobWithSpec, ListQuery, NewJob, Reaped,
    Recovered, StoreError, StoreResult, to_i64,
};
use crate::server::model::{JobRecord, JobStatus, Snapshot, parse_rfc3339, rfc3339};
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
const MIGRATIONS: [(i64, &str, &str); 4] = [
    (1, "jobs", include_str!("../../../migrations/sqlite/0001_jobs.sql")),
    (2, "attempts", include_str!("../../../migrations/sqlite/0002_attempts.sql")),
    (3, "leases", include_str!("../../../migrations/sqlite/0003_leases.sql")),
    (4, "retention", include_str!("../../../migrations/sqlite/0004_retention.sql")),
];

/// The migrator of a list of embedded migrations (also used by the PostgreSQL store).
pub(super) fn migrator(migrations: &[(i64, &'static str, &'static str)]) -> Migrator {
    Migrator::with_migrations(
        migrations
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
        migrator(&MIGRATIONS)
            .run(&pool)
            .await
            .map_err(|e| StoreError(format!("migrating the database: {e}")))?;
        Ok(Self { pool })
    }
}

/// Unix milliseconds, the lease clock.
fn millis(t: OffsetDateTime) -> i64 {
    (t.unix_timestamp_nanos() / 1_000_000) as i64
}

fn lease_end(at: OffsetDateTime, lease: Duration) -> i64 {
    millis(at) + lease.as_millis() as i64
}

/// SQLite's affinities: ids and times as text (RFC 3339), flags as integers.
impl JobRow for SqliteRow {
    fn text(&self, col: &str) -> StoreResult<Option<String>> {
        Ok(self.try_get(col)?)
    }
    fn int(&self, col: &str) -> StoreResult<i64> {
        Ok(self.try_get(col)?)
    }
    fn opt_int(&self, col: &str) -> StoreResult<Option<i64>> {
        Ok(self.try_get(col)?)
    }
    fn attempts(&self) -> StoreResult<u32> {
        Ok(self.try_get::<i64, _>("attempts")? as u32)
    }
    fn flag(&self, col: &str) -> StoreResult<bool> {
        Ok(self.try_get::<i64, _>(col)? != 0)
    }
    fn real(&self, col: &str) -> StoreResult<Option<f64>> {
        Ok(self.try_get(col)?)
    }
    fn uuid(&self, col: &str) -> StoreResult<Option<Uuid>> {
        let s: Option<String> = self.try_get(col)?;
        s.map(|s| Uuid::parse_str(&s).map_err(|_| corrupt(col))).transpose()
    }
    fn time(&self, col: &str) -> StoreResult<Option<OffsetDateTime>> {
        let s: Option<String> = self.try_get(col)?;
        s.map(|s| parse_rfc3339(&s).ok_or_else(|| corrupt(col))).transpose()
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
        let r = &job.rec;
        // One statement: SQLite runs it under its write lock, so the count and the insert
        // cannot interleave with another submission.
        let res = sql!("INSERT INTO jobs (id, idempotency_key, spec, seed, status, message, placed, total, total_is_estimate, created, started, finished, updated, version) SELECT ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ? WHERE (SELECT COUNT(*) FROM jobs WHERE status = 'accepted') < ?")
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
            .bind(job.max_queued as i64)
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
        let row = sql!("UPDATE jobs SET status = 'running', message = NULL, started = ?, updated = ?, version = version + 1, attempts = attempts + 1, replica = ?, lease_token = ?, lease_until = ?, mean_height_um = NULL, spheres_per_s = NULL WHERE seq = (SELECT seq FROM jobs WHERE status = 'accepted' ORDER BY seq LIMIT 1) AND status = 'accepted' RETURNING ", cols!())
            .bind(rfc3339(c.at))
            .bind(rfc3339(c.at))
            .bind(&c.replica)
            .bind(c.token.to_string())
            .bind(lease_end(c.at, c.lease))
            .fetch_optional(&self.pool)
            .await?;
        row.as_ref().map(rows::record).transpose()
    }

    async fn heartbeat_job(&self, b: Heartbeat) -> StoreResult<bool> {
        let r = &b.snap.rec;
        let res = sql!("UPDATE jobs SET placed = ?, total = ?, total_is_estimate = ?, updated = ?, version = MAX(version, ?), mean_height_um = ?, spheres_per_s = ?, lease_until = ? WHERE id = ? AND lease_token = ? AND status = 'running'")
            .bind(to_i64(r.placed))
            .bind(to_i64(r.total))
            .bind(r.total_is_estimate as i64)
            .bind(rfc3339(r.updated))
            .bind(to_i64(r.version))
            .bind(b.snap.mean_height_um)
            .bind(b.snap.spheres_per_s)
            .bind(lease_end(OffsetDateTime::now_utc(), b.lease))
            .bind(r.id.to_string())
            .bind(b.token.to_string())
            .execute(&self.pool)
            .await?;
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
            let done = sql!("UPDATE jobs SET status = ?, message = ?, placed = ?, total = ?, total_is_estimate = ?, finished = ?, updated = ?, version = ?, lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL, results_bytes = ? WHERE id = ? AND lease_token = ? AND status = 'running'")
                .bind(rec.status.as_str())
                .bind(rec.message.clone())
                .bind(to_i64(rec.placed))
                .bind(to_i64(rec.total))
                .bind(rec.total_is_estimate as i64)
                .bind(rec.finished.map(rfc3339))
                .bind(rfc3339(rec.updated))
                .bind(to_i64(rec.version))
                .bind(rec.results_bytes.map(to_i64))
                .bind(rec.id.to_string())
                .bind(token.to_string())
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
            let row = sql!("UPDATE jobs SET status = 'dismissed', message = 'dismissed by request', finished = ?, updated = ?, version = MAX(version, ?) + 1, lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL WHERE id = ? AND status IN ('accepted', 'running') RETURNING ", cols!())
                .bind(rfc3339(at))
                .bind(rfc3339(at))
                .bind(to_i64(seen))
                .bind(id.to_string())
                .fetch_optional(&self.pool)
                .await?;
            row.as_ref().map(rows::record).transpose()
        })
    }

    fn requeue(&self, id: Uuid, token: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            // Handed back, not ended by a crash: the attempt does not count.
            let res = sql!("UPDATE jobs SET status = 'accepted', message = 'requeued at shutdown', started = NULL, placed = 0, version = version + ?, attempts = MAX(attempts - 1, 0), lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL WHERE status = 'running' AND id = ? AND lease_token = ?")
                .bind(to_i64(bump))
                .bind(id.to_string())
                .bind(token.to_string())
                .execute(&self.pool)
                .await?;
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
            sql!("UPDATE jobs SET results_bytes = ? WHERE id = ? AND status = 'successful'")
                .bind(to_i64(bytes))
                .bind(id.to_string())
                .execute(&self.pool)
                .await?;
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
            let res = sql!("DELETE FROM jobs WHERE id = ?")
                .bind(id.to_string())
                .execute(&self.pool)
                .await?;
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
}
