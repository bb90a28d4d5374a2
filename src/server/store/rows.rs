//! What the two stores share once a row is fetched: the decoding of a job row into a
//! [`Snapshot`], of an ended attempt into a [`Reaped`], and of the status counts.
//!
//! The dialects store the same columns in different types (SQLite keeps ids and times as
//! text and flags as integers; PostgreSQL has `UUID`, `TIMESTAMPTZ` and `BOOLEAN`), so each
//! dialect implements [`JobRow`] for its row type (in `dialects`) and the mapping is written
//! once here. The write side is `write`.

use super::{Reaped, Recovered, StoreError, StoreResult};
use crate::server::model::{JobRecord, JobStatus, Snapshot};
use time::OffsetDateTime;
use uuid::Uuid;

/// A fetched row of the job table, read column by column in the dialect's types.
pub(super) trait JobRow {
    /// A text column (`status`, `message`, `replica`); `None` for NULL.
    fn text(&self, col: &str) -> StoreResult<Option<String>>;
    /// A 64-bit integer column (`seed`, bit-preserving; `placed`, `total`, `version`).
    fn int(&self, col: &str) -> StoreResult<i64>;
    /// A nullable 64-bit integer column (`results_bytes`).
    fn opt_int(&self, col: &str) -> StoreResult<Option<i64>>;
    /// `attempts` (a 32-bit `INTEGER` in PostgreSQL).
    fn attempts(&self) -> StoreResult<u32>;
    fn flag(&self, col: &str) -> StoreResult<bool>;
    fn real(&self, col: &str) -> StoreResult<Option<f64>>;
    fn uuid(&self, col: &str) -> StoreResult<Option<Uuid>>;
    fn time(&self, col: &str) -> StoreResult<Option<OffsetDateTime>>;
}

pub(super) fn corrupt(what: &str) -> StoreError {
    StoreError(format!("corrupt row: {what}"))
}

/// A row of `cols!()`.
pub(super) fn snapshot(row: &impl JobRow) -> StoreResult<Snapshot> {
    let status = row.text("status")?.unwrap_or_default();
    let rec = JobRecord {
        id: row.uuid("id")?.ok_or_else(|| corrupt("id"))?,
        status: JobStatus::parse(&status).ok_or_else(|| corrupt(&format!("status {status}")))?,
        message: row.text("message")?,
        seed: row.int("seed")? as u64,
        placed: row.int("placed")? as u64,
        total: row.int("total")? as u64,
        total_is_estimate: row.flag("total_is_estimate")?,
        created: row.time("created")?.ok_or_else(|| corrupt("created"))?,
        started: row.time("started")?,
        finished: row.time("finished")?,
        updated: row.time("updated")?.ok_or_else(|| corrupt("updated"))?,
        version: row.int("version")? as u64,
        attempts: row.attempts()?,
        results_bytes: row.opt_int("results_bytes")?.map(|n| n as u64),
        expired: row.time("expired")?,
        expired_reason: row.text("expired_reason")?,
    };
    Ok(Snapshot {
        rec,
        mean_height_um: row.real("mean_height_um")?,
        spheres_per_s: row.real("spheres_per_s")?,
    })
}

/// The record of a row of `cols!()`.
pub(super) fn record(row: &impl JobRow) -> StoreResult<JobRecord> {
    snapshot(row).map(|s| s.rec)
}

/// The attempts ended by one transaction: the rows (`id, lease_token, replica`) it failed,
/// then those it put back in the queue.
pub(super) fn ended<R: JobRow>(failed: &[R], requeued: &[R]) -> StoreResult<Vec<Reaped>> {
    let reaped = |row: &R, failed: bool| -> StoreResult<Reaped> {
        Ok(Reaped {
            id: row.uuid("id")?.ok_or_else(|| corrupt("id"))?,
            // A token that does not read names no claim: the attempt is ended all the same.
            token: row.uuid("lease_token").unwrap_or(None),
            replica: row.text("replica")?,
            failed,
        })
    };
    let failed = failed.iter().map(|r| reaped(r, true));
    failed.chain(requeued.iter().map(|r| reaped(r, false))).collect()
}

impl Recovered {
    /// The count of what start-up recovery ended.
    pub(super) fn of(ended: &[Reaped]) -> Self {
        let failed = ended.iter().filter(|r| r.failed).count() as u64;
        Recovered { requeued: ended.len() as u64 - failed, failed }
    }
}

/// `(status, COUNT(*))` rows as counts; a status this version does not know is left out.
pub(super) fn status_counts(rows: Vec<(String, i64)>) -> Vec<(JobStatus, u64)> {
    rows.into_iter().filter_map(|(s, n)| Some((JobStatus::parse(&s)?, n as u64))).collect()
}
