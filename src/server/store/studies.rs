//! The studies table and the link of a job to its study (issue 20), once for both dialects:
//! the statements, built over [`Dialect`] like `write`'s, and the decoding of a fetched row
//! over [`JobRow`] like `rows`'.
//!
//! A study's row holds its resolved request (what the planner re-reads after a restart) and
//! its status in the jobs' vocabulary; each of its jobs is an ordinary row of `jobs` with
//! `study_id` and `study_key` (the planner's `JobKey` as JSON), unique together: a planner
//! that plans a job already stored (a restart, two replicas at once) inserts nothing
//! (`ON CONFLICT DO NOTHING`, understood by both). A study's status changes only while it
//! is unfinished, so a dismissed study is never revived by a planner that read it a moment
//! before.

use super::rows::{self, JobRow, corrupt};
use super::write::{self, Dialect, Value};
use super::{NewJob, StoreResult};
use crate::server::model::{JobStatus, Snapshot};
use sqlx::QueryBuilder;
use time::OffsetDateTime;
use uuid::Uuid;

/// A stored study, without its request.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyRecord {
    /// The study's id (a UUID v7).
    pub id: Uuid,
    /// The jobs' vocabulary: accepted (no job started yet), running, successful, failed,
    /// dismissed.
    pub status: JobStatus,
    /// For a failed study, the error (which point, and its job's).
    pub message: Option<String>,
    /// When it was accepted.
    pub created: OffsetDateTime,
    /// When its status or message last changed.
    pub updated: OffsetDateTime,
}

/// A job of a study: the planner's key (JSON) and the job.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyJob {
    /// The planner's `study::JobKey` as JSON (`{"point": p, "seed_index": i}`).
    pub key: String,
    /// The job, as stored.
    pub snap: Snapshot,
}

/// The columns of a study row, without its request.
pub(super) const STUDY_COLS: &str = "id, status, message, created, updated";

/// Stores a new study.
pub(super) fn insert<D: Dialect>(rec: &StudyRecord, request: &[u8]) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new(
        "INSERT INTO studies (id, request, status, message, created, updated) VALUES (",
    );
    D::bind(&mut q, Value::Id(rec.id));
    q.push(", ");
    D::bind(&mut q, Value::Bytes(request.to_vec()));
    q.push(", ");
    D::bind(&mut q, Value::Text(Some(rec.status.as_str().into())));
    q.push(", ");
    D::bind(&mut q, Value::Text(rec.message.clone()));
    q.push(", ");
    D::bind(&mut q, Value::Time(Some(rec.created)));
    q.push(", ");
    D::bind(&mut q, Value::Time(Some(rec.updated)));
    q.push(")");
    q
}

/// The study `id` with its request.
pub(super) fn get<D: Dialect>(id: Uuid) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("SELECT ");
    q.push(STUDY_COLS).push(", request FROM studies WHERE id = ");
    D::bind(&mut q, Value::Id(id));
    q
}

/// The jobs of study `id`, oldest first, with their keys.
pub(super) fn jobs<D: Dialect>(id: Uuid) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("SELECT ");
    q.push(cols!()).push(", study_key FROM jobs WHERE study_id = ");
    D::bind(&mut q, Value::Id(id));
    q.push(" ORDER BY seq");
    q
}

/// Stores a job of study `study` under `key`, unless one is stored under that key already.
pub(super) fn insert_job<D: Dialect>(job: &NewJob, study: Uuid, key: &str) -> QueryBuilder<D> {
    let mut q = write::insert::<D>(job, None, Some((study, key)));
    q.push(" ON CONFLICT DO NOTHING");
    q
}

/// accepted|running -> `status` with `message` at `at`.
pub(super) fn set_status<D: Dialect>(
    id: Uuid,
    status: JobStatus,
    message: Option<String>,
    at: OffsetDateTime,
) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("UPDATE studies SET status = ");
    D::bind(&mut q, Value::Text(Some(status.as_str().into())));
    q.push(", message = ");
    D::bind(&mut q, Value::Text(message));
    q.push(", updated = ");
    D::bind(&mut q, Value::Time(Some(at)));
    q.push(" WHERE id = ");
    D::bind(&mut q, Value::Id(id));
    q.push(" AND status IN ('accepted', 'running')");
    q
}

/// The ids of the unfinished studies, oldest first.
pub(super) const UNFINISHED: &str =
    "SELECT id FROM studies WHERE status IN ('accepted', 'running') ORDER BY created";

/// Removes study `id` (its jobs are removed one by one first, with their results).
pub(super) fn delete<D: Dialect>(id: Uuid) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("DELETE FROM studies WHERE id = ");
    D::bind(&mut q, Value::Id(id));
    q
}

/// A row of [`STUDY_COLS`].
pub(super) fn record(row: &impl JobRow) -> StoreResult<StudyRecord> {
    let status = row.text("status")?.unwrap_or_default();
    Ok(StudyRecord {
        id: row.uuid("id")?.ok_or_else(|| corrupt("id"))?,
        status: JobStatus::parse(&status).ok_or_else(|| corrupt(&format!("status {status}")))?,
        message: row.text("message")?,
        created: row.time("created")?.ok_or_else(|| corrupt("created"))?,
        updated: row.time("updated")?.ok_or_else(|| corrupt("updated"))?,
    })
}

/// A row of [`jobs`].
pub(super) fn job(row: &impl JobRow) -> StoreResult<StudyJob> {
    Ok(StudyJob {
        key: row.text("study_key")?.ok_or_else(|| corrupt("study_key"))?,
        snap: rows::snapshot(row)?,
    })
}
