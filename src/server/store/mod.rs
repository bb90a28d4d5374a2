//! Where jobs live: the [`JobStore`] trait and its SQLite implementation.
//!
//! Every state change is a conditional update (`... WHERE status = 'running'`), so the
//! worker that finishes a job and the request that dismisses it cannot both win. The trait
//! returns boxed futures so the service can hold an `Arc<dyn JobStore>`; a PostgreSQL store
//! would implement the same operations (claims with `FOR UPDATE SKIP LOCKED`).

mod sqlite;

pub use sqlite::SqliteStore;

use crate::server::model::{JobRecord, JobStatus};
use futures_util::future::BoxFuture;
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

pub type StoreResult<T> = Result<T, StoreError>;

/// A stored job with the request it was created from.
pub type JobWithSpec = (JobRecord, Vec<u8>);

/// A job to insert.
#[derive(Clone, Debug)]
pub struct NewJob {
    pub rec: JobRecord,
    /// The request body as sent, re-parsed when the job runs (also after a restart).
    pub spec: Vec<u8>,
    pub idempotency_key: Option<String>,
}

/// What an insert did.
#[derive(Debug)]
pub enum Inserted {
    Created(JobRecord),
    /// The idempotency key was taken: the job it names, and its stored request.
    Existing(JobRecord, Vec<u8>),
}

/// What start-up recovery did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recovered {
    /// Running jobs put back in the queue.
    pub requeued: u64,
    /// Running jobs that had used up their attempts, now failed.
    pub failed: u64,
}

/// A page of the job list.
#[derive(Clone, Debug)]
pub struct ListQuery {
    /// Empty: every status.
    pub statuses: Vec<JobStatus>,
    pub limit: u32,
    /// Newest first; continue after this job.
    pub after: Option<Uuid>,
}

/// Persistent job storage.
pub trait JobStore: Send + Sync + 'static {
    /// Stores a new job (status accepted), unless its idempotency key is taken.
    fn insert(&self, job: NewJob) -> BoxFuture<'_, StoreResult<Inserted>>;
    fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// The job stored under an idempotency key, with its request.
    fn by_idempotency_key(&self, key: String) -> BoxFuture<'_, StoreResult<Option<JobWithSpec>>>;
    fn get_spec(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Vec<u8>>>>;
    fn list(&self, q: ListQuery) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>>;
    /// accepted -> running, counting one more attempt (recorded before the job starts);
    /// `None` if the job is no longer accepted.
    fn claim(&self, id: Uuid, at: OffsetDateTime) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// Saves progress of a running job.
    fn save_progress(&self, rec: JobRecord) -> BoxFuture<'_, StoreResult<()>>;
    /// running -> `rec.status` (terminal); false if the job was no longer running.
    fn finish(&self, rec: JobRecord) -> BoxFuture<'_, StoreResult<bool>>;
    /// accepted|running -> dismissed; the new record, or `None` if already finished. The
    /// new version is above both the stored one and `seen` (the live one, which runs ahead
    /// of the store between progress saves).
    fn dismiss(
        &self,
        id: Uuid,
        at: OffsetDateTime,
        seen: u64,
    ) -> BoxFuture<'_, StoreResult<Option<JobRecord>>>;
    /// running -> accepted for a job handed back at shutdown, with the version bumped by
    /// `bump`; the attempt it used does not count. False if it was not running.
    fn requeue(&self, id: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>>;
    /// At start-up, every job still running had its process end with the service's (killed,
    /// aborted, power cut): back to accepted, or failed with that reason once it has used
    /// `max_attempts` attempts. Versions bumped by `bump`.
    fn recover(
        &self,
        max_attempts: u32,
        bump: u64,
        at: OffsetDateTime,
    ) -> BoxFuture<'_, StoreResult<Recovered>>;
    /// Removes a job; false if there was none.
    fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>>;
    /// Accepted jobs, oldest first (the queue after a restart).
    fn pending(&self) -> BoxFuture<'_, StoreResult<Vec<JobRecord>>>;
    fn count_by_status(&self) -> BoxFuture<'_, StoreResult<Vec<(JobStatus, u64)>>>;
    /// The store answers.
    fn ping(&self) -> BoxFuture<'_, StoreResult<()>>;
}
