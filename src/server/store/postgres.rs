//! The shared store: PostgreSQL, one job table that is the queue of every replica.
//!
//! - A claim takes the oldest accepted job with `FOR UPDATE SKIP LOCKED`, so concurrent
//!   workers on any number of replicas each get a different job and never wait for each
//!   other.
//! - Leases are in the database's clock (`now()`), so the replicas' clocks do not matter.
//! - The queue bound (`max_queued`) holds across replicas: an insert counts the waiting
//!   jobs and inserts under one transaction-scoped advisory lock (inserts are serialized;
//!   claims and everything else are not).
//! - The schema is versioned (`migrate`); sqlx's migrator takes an advisory lock, so
//!   replicas starting together migrate once.

use super::rows;
use super::write;
use super::{
    Claim, Expiry, Heartbeat, Inserted, JobStore, JobWithSpec, ListQuery, NewJob, Reaped,
    Recovered, StoreError, StoreResult, migrate, to_i64,
};
use crate::server::model::{JobRecord, JobStatus, Snapshot};
use futures_util::future::BoxFuture;
use sqlx::postgres::{PgConnectOptions, PgPool, PgPoolOptions};
use sqlx::{Postgres, Row};
use std::str::FromStr;
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

/// The advisory lock that serializes inserts (the queue bound); "powder" in ASCII.
const INSERT_LOCK: i64 = 0x706f_7764_6572;

/// The advisory lock under which one replica at a time selects the jobs to expire.
const RETENTION_LOCK: i64 = 0x7265_7461_696e; // "retain"

/// How long a request waits for a connection before it answers 503 (the database is down
/// or every connection is busy).
const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(5);

/// The running jobs whose claim is dead: `$1` names a replica all of whose claims are dead
/// (it restarted), or is NULL: every lease that has expired.
macro_rules! dead {
    () => {
        "(CASE WHEN $1::text IS NULL THEN COALESCE(lease_until, '-infinity') < now() ELSE replica = $1 END)"
    };
}

/// PostgreSQL-backed [`JobStore`].
#[derive(Clone)]
pub struct PgStore {
    pool: PgPool,
}

impl PgStore {
    /// Connects to `url` (`postgres://user:password@host:port/database?...`) with at most
    /// `connections` connections, and migrates the schema.
    pub async fn connect(url: &str, connections: u32) -> StoreResult<Self> {
        let opts = PgConnectOptions::from_str(url)
            .map_err(|e| StoreError(format!("database_url: {e}")))?
            .application_name("powderbed");
        let pool = PgPoolOptions::new()
            .max_connections(connections)
            .acquire_timeout(ACQUIRE_TIMEOUT)
            .connect_with(opts)
            .await?;
        migrate::migrate(&migrate::POSTGRES, &pool).await?;
        Ok(Self { pool })
    }
}

impl PgStore {
    async fn get_snap(&self, id: Uuid) -> StoreResult<Option<Snapshot>> {
        let row = sql!("SELECT ", cols!(), " FROM jobs WHERE id = $1")
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        row.as_ref().map(rows::snapshot).transpose()
    }

    async fn by_key<'c, E>(&self, key: &str, exec: E) -> StoreResult<Option<JobWithSpec>>
    where
        E: sqlx::PgExecutor<'c>,
    {
        let row = sql!("SELECT ", cols!(), ", spec FROM jobs WHERE idempotency_key = $1")
            .bind(key)
            .fetch_optional(exec)
            .await?;
        match row {
            None => Ok(None),
            Some(row) => Ok(Some((rows::record(&row)?, row.try_get("spec")?))),
        }
    }

    async fn insert_job(&self, job: NewJob) -> StoreResult<Inserted> {
        let mut tx = self.pool.begin().await?;
        sqlx::query("SELECT pg_advisory_xact_lock($1)").bind(INSERT_LOCK).execute(&mut *tx).await?;
        // A retry of a stored job is answered even when the queue is full.
        if let Some(k) = &job.idempotency_key
            && let Some((rec, spec)) = self.by_key(k, &mut *tx).await?
        {
            return Ok(Inserted::Existing(rec, spec));
        }
        let waiting: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM jobs WHERE status = 'accepted'")
                .fetch_one(&mut *tx)
                .await?;
        if waiting >= job.max_queued as i64 {
            return Ok(Inserted::QueueFull);
        }
        write::insert::<Postgres>(&job, None, None).build().execute(&mut *tx).await?;
        tx.commit().await?;
        Ok(Inserted::Created(job.rec))
    }

    async fn list_jobs(&self, q: ListQuery) -> StoreResult<Vec<Snapshot>> {
        let statuses: Vec<String> = q.statuses.iter().map(|s| s.as_str().to_string()).collect();
        let before = match q.after {
            Some(id) => {
                let seq: Option<i64> = sqlx::query_scalar("SELECT seq FROM jobs WHERE id = $1")
                    .bind(id)
                    .fetch_optional(&self.pool)
                    .await?;
                seq.unwrap_or(i64::MAX)
            }
            None => i64::MAX,
        };
        let rows = sql!("SELECT ", cols!(), " FROM jobs WHERE seq < $1 AND (cardinality($2::text[]) = 0 OR status = ANY($2)) ORDER BY seq DESC LIMIT $3")
            .bind(before)
            .bind(statuses)
            .bind(i64::from(q.limit))
            .fetch_all(&self.pool)
            .await?;
        rows.iter().map(rows::snapshot).collect()
    }

    async fn claim_job(&self, c: Claim) -> StoreResult<Option<JobRecord>> {
        let row = write::claim::<Postgres>(&c).build().fetch_optional(&self.pool).await?;
        row.as_ref().map(rows::record).transpose()
    }

    async fn heartbeat_job(&self, b: Heartbeat) -> StoreResult<bool> {
        let res = write::heartbeat::<Postgres>(&b).build().execute(&self.pool).await?;
        Ok(res.rows_affected() == 1)
    }

    /// Running jobs whose claim is dead: every claim of `replica`, or (`None`) every expired
    /// lease. Failed once they have used `max_attempts` (`how` says why they ended), else
    /// accepted again with `requeued_msg`; what happened to each.
    async fn end_attempts(
        &self,
        replica: Option<&str>,
        how: &str,
        requeued_msg: &str,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> StoreResult<Vec<Reaped>> {
        let mut tx = self.pool.begin().await?;
        let failed = sql!("UPDATE jobs SET status = 'failed', message = 'the job''s process ended ' || attempts || ' times before it finished (' || $5 || '); not retried (max_attempts = ' || $2 || ')', finished = $3, updated = $3, version = version + $4, lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL WHERE status = 'running' AND attempts >= $2 AND ", dead!(), " RETURNING id, lease_token, replica")
            .bind(replica)
            .bind(max_attempts as i32)
            .bind(at)
            .bind(to_i64(bump))
            .bind(how)
            .fetch_all(&mut *tx)
            .await?;
        let requeued = sql!("UPDATE jobs SET status = 'accepted', message = $3, started = NULL, placed = 0, version = version + $2, lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL WHERE status = 'running' AND ", dead!(), " RETURNING id, lease_token, replica")
            .bind(replica)
            .bind(to_i64(bump))
            .bind(requeued_msg)
            .fetch_all(&mut *tx)
            .await?;
        tx.commit().await?;
        rows::ended(&failed, &requeued)
    }
}

impl JobStore for PgStore {
    fn kind(&self) -> &'static str {
        "postgres"
    }

    fn is_shared(&self) -> bool {
        true
    }

    fn insert(&self, job: NewJob) -> BoxFuture<'_, StoreResult<Inserted>> {
        Box::pin(self.insert_job(job))
    }

    fn snapshot(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Snapshot>>> {
        Box::pin(self.get_snap(id))
    }

    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobWithSpec>>> {
        Box::pin(async move { self.by_key(&key, &self.pool).await })
    }

    fn get_spec(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Vec<u8>>>> {
        Box::pin(async move {
            Ok(sqlx::query_scalar("SELECT spec FROM jobs WHERE id = $1")
                .bind(id)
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
            let mut q = write::finish::<Postgres>(&rec, token);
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
            let mut q = write::dismiss::<Postgres>(id, at, seen);
            let row = q.build().fetch_optional(&self.pool).await?;
            row.as_ref().map(rows::record).transpose()
        })
    }

    fn requeue(&self, id: Uuid, token: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let mut q =
                write::requeue::<Postgres>(id, token, bump, "requeued: its replica shut down");
            let res = q.build().execute(&self.pool).await?;
            Ok(res.rows_affected() == 1)
        })
    }

    fn recover(
        &self,
        replica: String,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Recovered>> {
        // Other replicas' jobs may be running: only this replica's name is known dead.
        Box::pin(async move {
            let ended = self
                .end_attempts(
                    Some(&replica),
                    "its replica was killed, aborted or lost power",
                    "requeued: its replica restarted",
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
                None,
                "its replica died or lost the database for longer than its lease",
                "requeued: the lease of its replica expired",
                max_attempts,
                bump,
                at,
            )
            .await
        })
    }

    fn live_claims(&self) -> BoxFuture<'_, StoreResult<Vec<(Uuid, Uuid)>>> {
        Box::pin(async move {
            let rows = sqlx::query(
                "SELECT id, lease_token FROM jobs WHERE status = 'running' AND lease_until >= now() AND lease_token IS NOT NULL",
            )
            .fetch_all(&self.pool)
            .await?;
            rows.iter()
                .map(|r| Ok((r.try_get("id")?, r.try_get("lease_token")?)))
                .collect::<Result<_, sqlx::Error>>()
                .map_err(Into::into)
        })
    }

    fn expire(&self, e: Expiry) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        Box::pin(async move {
            let mut tx = self.pool.begin().await?;
            sqlx::query("SELECT pg_advisory_xact_lock($1)")
                .bind(RETENTION_LOCK)
                .execute(&mut *tx)
                .await?;
            let mut ids: Vec<Uuid> = Vec::new();
            if let Some(before) = e.finished_before {
                ids.extend(
                    sqlx::query_scalar::<_, Uuid>("UPDATE jobs SET expired = $1, expired_reason = $2, updated = $1, version = version + 1 WHERE status = 'successful' AND expired IS NULL AND finished <= $3 RETURNING id")
                        .bind(e.at)
                        .bind(&e.age_reason)
                        .bind(before)
                        .fetch_all(&mut *tx)
                        .await?,
                );
            }
            if let Some(max) = e.max_bytes {
                // Newest first: a job goes once the newer ones with it take more than `max`.
                ids.extend(
                    sqlx::query_scalar::<_, Uuid>("UPDATE jobs SET expired = $1, expired_reason = $2, updated = $1, version = version + 1 WHERE expired IS NULL AND id IN (SELECT id FROM (SELECT id, SUM(COALESCE(results_bytes, 0)) OVER (ORDER BY finished DESC, seq DESC) AS kept FROM jobs WHERE status = 'successful' AND expired IS NULL) k WHERE kept > $3) RETURNING id")
                        .bind(e.at)
                        .bind(&e.quota_reason)
                        .bind(to_i64(max))
                        .fetch_all(&mut *tx)
                        .await?,
                );
            }
            tx.commit().await?;
            Ok(ids)
        })
    }

    fn set_results_bytes(&self, id: Uuid, bytes: u64) -> BoxFuture<'_, StoreResult<()>> {
        Box::pin(async move {
            write::results_bytes::<Postgres>(id, bytes).build().execute(&self.pool).await?;
            Ok(())
        })
    }

    fn unmeasured(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
        Box::pin(async move {
            Ok(sqlx::query_scalar("SELECT id FROM jobs WHERE status = 'successful' AND expired IS NULL AND results_bytes IS NULL")
                .fetch_all(&self.pool)
                .await?)
        })
    }

    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
        Box::pin(async move {
            let res = write::delete::<Postgres>(id).build().execute(&self.pool).await?;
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
            sqlx::query_scalar::<_, i32>("SELECT 1").fetch_one(&self.pool).await?;
            Ok(())
        })
    }

    study_methods!(Postgres);
}
