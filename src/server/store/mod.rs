//! Where jobs live: the [`JobStore`] trait, its SQLite implementation (one machine, the
//! default) and its PostgreSQL implementation (a job queue shared by any number of replicas).
//!
//! The store *is* the queue: a worker claims the oldest accepted job ([`JobStore::claim_next`],
//! `FOR UPDATE SKIP LOCKED` on PostgreSQL) under a lease that its replica renews every second
//! ([`JobStore::heartbeat`], which also saves the job's progress for the other replicas). A
//! claim is named by a token; every later change the worker makes is conditional on it
//! (`... WHERE id = ? AND lease_token = ? AND status = 'running'`), so a worker whose lease
//! was taken, a request that dismissed the job and the worker that finishes it cannot both
//! win. Expired leases are dead attempts ([`JobStore::reap_expired`]).
//!
//! The trait returns boxed futures so the service can hold an `Arc<dyn JobStore>`.
//!
//! What the two dialects share is written once: the schema's versions and their migrator
//! (`migrate`), the decoding of a fetched row (`rows`) and the statements that store a
//! record (`write`), over how each dialect reads and binds the service's types
//! (`dialects`).

/// The columns of a [`Snapshot`], as [`rows::snapshot`] reads them.
macro_rules! cols {
    () => {
        "id, status, message, seed, placed, total, total_is_estimate, created, started, finished, updated, version, attempts, mean_height_um, spheres_per_s, results_bytes, expired, expired_reason"
    };
}

/// A query of literal parts (the SQL is all constants).
macro_rules! sql {
    ($($part:expr),+ $(,)?) => { sqlx::query(sqlx::AssertSqlSafe(concat!($($part),+))) };
}

/// The study methods of [`JobStore`], written once for the dialect `$D` over its store's
/// `pool` (the statements are `studies`').
macro_rules! study_methods {
    ($D:ty) => {
        fn insert_study(
            &self,
            rec: super::StudyRecord,
            request: Vec<u8>,
        ) -> BoxFuture<'_, StoreResult<()>> {
            Box::pin(async move {
                super::studies::insert::<$D>(&rec, &request).build().execute(&self.pool).await?;
                Ok(())
            })
        }

        fn study(
            &self,
            id: Uuid,
        ) -> BoxFuture<'_, StoreResult<Option<(super::StudyRecord, Vec<u8>)>>> {
            Box::pin(async move {
                let row = super::studies::get::<$D>(id).build().fetch_optional(&self.pool).await?;
                match row {
                    None => Ok(None),
                    Some(row) => Ok(Some((
                        super::studies::record(&row)?,
                        sqlx::Row::try_get(&row, "request")?,
                    ))),
                }
            })
        }

        fn study_jobs(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Vec<super::StudyJob>>> {
            Box::pin(async move {
                let rows = super::studies::jobs::<$D>(id).build().fetch_all(&self.pool).await?;
                rows.iter().map(super::studies::job).collect()
            })
        }

        fn insert_study_job(
            &self,
            job: NewJob,
            study: Uuid,
            key: String,
        ) -> BoxFuture<'_, StoreResult<bool>> {
            Box::pin(async move {
                let mut q = super::studies::insert_job::<$D>(&job, study, &key);
                Ok(q.build().execute(&self.pool).await?.rows_affected() == 1)
            })
        }

        fn set_study_status(
            &self,
            id: Uuid,
            status: JobStatus,
            message: Option<String>,
            at: OffsetDateTime,
        ) -> BoxFuture<'_, StoreResult<bool>> {
            Box::pin(async move {
                let mut q = super::studies::set_status::<$D>(id, status, message, at);
                Ok(q.build().execute(&self.pool).await?.rows_affected() == 1)
            })
        }

        fn unfinished_studies(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
            Box::pin(async move {
                let rows = sqlx::query(super::studies::UNFINISHED).fetch_all(&self.pool).await?;
                rows.iter()
                    .map(|r| {
                        super::rows::JobRow::uuid(r, "id")?
                            .ok_or_else(|| super::rows::corrupt("id"))
                    })
                    .collect()
            })
        }

        fn delete_study(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
            Box::pin(async move {
                let res = super::studies::delete::<$D>(id).build().execute(&self.pool).await?;
                Ok(res.rows_affected() == 1)
            })
        }
    };
}

mod dialects;
mod migrate;
mod open;
mod postgres;
mod rows;
mod sqlite;
mod studies;
mod write;

pub use open::{DatabaseUrl, open_store};
pub use postgres::PgStore;
pub use sqlite::SqliteStore;
pub use studies::{StudyJob, StudyRecord};

use crate::server::model::{JobRecord, JobStatus, Snapshot};
use futures_util::future::BoxFuture;
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

/// A store failure: the database is unreachable, full or corrupt.
#[derive(Debug, thiserror::Error)]
#[error("job store: {0}")]
pub struct StoreError(pub String);

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        StoreError(e.to_string())
    }
}

/// What every store operation returns.
pub type StoreResult<T> = Result<T, StoreError>;

/// A `u64` column value (both dialects store signed 64-bit integers).
fn to_i64(x: u64) -> i64 {
    x as i64 // bit-preserving: seeds use the whole u64 range
}

/// A stored job with the request it was created from.
pub type JobWithSpec = (JobRecord, Vec<u8>);

/// A job to insert.
#[derive(Clone, Debug)]
pub struct NewJob {
    /// The job's record as accepted.
    pub rec: JobRecord,
    /// The request body as sent, re-parsed when the job runs (also after a restart).
    pub spec: Vec<u8>,
    /// The request's `Idempotency-Key`, unique in the store when given.
    pub idempotency_key: Option<String>,
    /// Refuse the job if this many jobs are already waiting (accepted) in the whole store.
    pub max_queued: usize,
}

/// What an insert did.
#[derive(Debug)]
pub enum Inserted {
    /// Stored and queued.
    Created(JobRecord),
    /// The idempotency key was taken: the job it names, and its stored request.
    Existing(JobRecord, Vec<u8>),
    /// `max_queued` jobs are waiting: nothing was stored.
    QueueFull,
}

/// A worker's claim on the oldest accepted job.
#[derive(Clone, Debug)]
pub struct Claim {
    /// The replica that claims (stored with the lease).
    pub replica: String,
    /// Names this claim; every later change by the worker is conditional on it.
    pub token: Uuid,
    /// How long the lease lasts unless renewed.
    pub lease: Duration,
    /// The job's `started` and `updated`.
    pub at: OffsetDateTime,
}

/// A running job's lease renewal, with its progress (what other replicas show).
#[derive(Clone, Debug)]
pub struct Heartbeat {
    /// The job's progress now (saved with the renewal).
    pub snap: Snapshot,
    /// The claim the worker holds ([`Claim::token`]).
    pub token: Uuid,
    /// How long the renewed lease lasts.
    pub lease: Duration,
}

/// What start-up recovery did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recovered {
    /// Running jobs put back in the queue.
    pub requeued: u64,
    /// Running jobs that had used up their attempts, now failed.
    pub failed: u64,
}

/// A job whose lease expired, and what became of it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reaped {
    /// The job.
    pub id: Uuid,
    /// The dead claim (its partial results directory is stale).
    pub token: Option<Uuid>,
    /// The replica that held it.
    pub replica: Option<String>,
    /// It had used up `max_attempts` and is now failed; else it is accepted again.
    pub failed: bool,
}

/// What the retention policy removes ([`JobStore::expire`]): the successful jobs that
/// finished at or before `finished_before` (`retention_hours`), then the oldest of the rest
/// while the results of those kept total more than `max_bytes` (`max_results_mb`).
#[derive(Clone, Debug)]
pub struct Expiry {
    /// Jobs finished at or before this are expired by age; `None`: no age limit.
    pub finished_before: Option<OffsetDateTime>,
    /// Why, for the jobs expired by age (the setting and its value).
    pub age_reason: String,
    /// The quota on the kept jobs' results, bytes; `None`: no quota.
    pub max_bytes: Option<u64>,
    /// Why, for the jobs expired by the quota.
    pub quota_reason: String,
    /// The time recorded as `expired`.
    pub at: OffsetDateTime,
}

/// A page of the job list.
#[derive(Clone, Debug)]
pub struct ListQuery {
    /// Empty: every status.
    pub statuses: Vec<JobStatus>,
    /// Most jobs on the page.
    pub limit: u32,
    /// Newest first; continue after this job.
    pub after: Option<Uuid>,
}

/// Persistent job storage, and the job queue.
pub trait JobStore: Send + Sync + 'static {
    /// Which database: `sqlite` or `postgres` (for `/ready` and the logs).
    fn kind(&self) -> &'static str;
    /// Other processes may use the same store (PostgreSQL): jobs may run in other replicas,
    /// and at start-up a running job is not necessarily dead.
    fn is_shared(&self) -> bool;
    /// Stores a new job (status accepted), unless its idempotency key is taken or
    /// `max_queued` jobs are waiting.
    fn insert(&self, job: NewJob) -> BoxFuture<'_, StoreResult<Inserted>>;
    /// The record alone of [`JobStore::snapshot`].
    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
        Box::pin(async move { Ok(self.snapshot(id).await?.map(|s| s.rec)) })
    }
    /// The record with the progress its replica last saved (mean height, rate).
    fn snapshot(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Snapshot>>>;
    /// The job stored under an idempotency key, with its request.
    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobWithSpec>>>;
    /// The request a job was created from (its JSON bytes).
    fn get_spec(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Vec<u8>>>>;
    /// A page of jobs, newest first ([`ListQuery`]).
    fn list(&self, q: ListQuery) -> BoxFuture<'_, StoreResult<Vec<Snapshot>>>;
    /// The oldest accepted job -> running under `claim`, counting one more attempt (recorded
    /// before the job starts); `None` if no job is waiting.
    fn claim_next(&self, claim: Claim) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// Renews the lease of a job running under `beat.token` and saves its progress; false if
    /// the claim no longer holds (dismissed, removed, or its lease expired and was taken).
    fn heartbeat(&self, beat: Heartbeat) -> BoxFuture<'_, StoreResult<bool>>;
    /// running (under `token`) -> `rec.status` (terminal); false if the claim no longer holds.
    fn finish(&self, rec: JobRecord, token: Uuid) -> BoxFuture<'_, StoreResult<bool>>;
    /// accepted|running -> dismissed; the new record, or `None` if already finished. The
    /// new version is above both the stored one and `seen` (the live one, which runs ahead
    /// of the store between progress saves).
    fn dismiss(
        &self,
        id: Uuid,
        at: OffsetDateTime,
        seen: u64,
    ) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// running (under `token`) -> accepted for a job handed back at shutdown, with the
    /// version bumped by `bump`; the attempt it used does not count. False if the claim no
    /// longer holds.
    fn requeue(&self, id: Uuid, token: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>>;
    /// At start-up, jobs whose process ended with this replica's previous run (killed,
    /// aborted, power cut): back to accepted, or failed with that reason once they have used
    /// `max_attempts` attempts. Versions bumped by `bump`. A store that only this process
    /// uses (SQLite) counts every running job; a shared one only those held under the name
    /// `replica` (a replica with a configured `replica_id` recovers its own at once; the
    /// others wait for their leases to expire).
    fn recover(
        &self,
        replica: String,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Recovered>>;
    /// Every running job whose lease has expired (its replica died, hung or lost the
    /// database for longer than the lease): a dead attempt. Back to accepted, or failed once
    /// it has used `max_attempts`. Versions bumped by `bump`.
    fn reap_expired(
        &self,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Vec<Reaped>>>;
    /// The claims (job, token) of running jobs whose lease has not expired: the partial
    /// results directories that are being written now.
    fn live_claims(&self) -> BoxFuture<'_, StoreResult<Vec<(Uuid, Uuid)>>>;
    /// Marks the jobs `expiry` selects as expired (version bumped, record kept) and returns
    /// them, each to exactly one caller: the one that removes its files. On PostgreSQL the
    /// selection runs under an advisory lock, so replicas sweeping at once never both count
    /// the same total (one decides, the other finds nothing left).
    fn expire(&self, expiry: Expiry) -> BoxFuture<'_, StoreResult<Vec<Uuid>>>;
    /// Records the size of a successful job's results directory (measured again after a
    /// viewer format or figure was added to it).
    fn set_results_bytes(&self, id: Uuid, bytes: u64) -> BoxFuture<'_, StoreResult<()>>;
    /// Successful jobs, not expired, whose results size was never recorded (finished before
    /// the store kept it): measured at start-up.
    fn unmeasured(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>>;
    /// Removes a job; false if there was none.
    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>>;
    /// How many jobs each status has (`/metrics`, `/ready`: the whole store's).
    fn count_by_status(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, u64)>>>;
    /// The store answers.
    fn ping(&self) -> BoxFuture<'_, StoreResult<()>>;

    // Studies (`studies`).

    /// Stores a new study with its resolved request.
    fn insert_study(&self, rec: StudyRecord, request: Vec<u8>) -> BoxFuture<'_, StoreResult<()>>;
    /// The study with its resolved request.
    fn study(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<(StudyRecord, Vec<u8>)>>>;
    /// The jobs of a study, oldest first, each with its planner's key.
    fn study_jobs(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Vec<StudyJob>>>;
    /// Stores a job of study `study` under `key` (not counted against `max_queued`: the
    /// study was admitted as a whole); false if one is stored under that key already.
    fn insert_study_job(
        &self,
        job: NewJob,
        study: Uuid,
        key: String,
    ) -> BoxFuture<'_, StoreResult<bool>>;
    /// accepted|running -> `status`; false if the study is finished (or gone).
    fn set_study_status(
        &self,
        id: Uuid,
        status: JobStatus,
        message: Option<String>,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<bool>>;
    /// The studies accepted or running, oldest first: what a planner re-plans.
    fn unfinished_studies(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>>;
    /// Removes a study's row; false if there was none.
    fn delete_study(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>>;
}
