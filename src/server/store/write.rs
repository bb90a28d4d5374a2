//! The write side of the job table, once for both dialects: the statements that store a
//! job record (insert, claim, heartbeat, finish, dismiss, requeue), each built as a
//! [`QueryBuilder`] that the store then runs on its own pool.
//!
//! The dialects differ in three ways, each a member of [`Dialect`] (implemented in
//! `dialects`, beside each dialect's `JobRow`, the read side): how a value is bound
//! (SQLite keeps ids and times as text and flags as integers; PostgreSQL has `UUID`,
//! `TIMESTAMPTZ` and `BOOLEAN`), the larger of two integers (`MAX` or `GREATEST`), and the
//! clock of a lease (SQLite: unix milliseconds of this process's clock; PostgreSQL: the
//! database's `now()`, so replicas' clocks do not matter). The placeholders (`?` or `$n`)
//! are the builder's.

use super::{Claim, Heartbeat, NewJob, to_i64};
use crate::server::model::JobRecord;
use sqlx::{Database, QueryBuilder};
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

/// A value to bind, in the service's types; each dialect binds it in its own.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Value {
    Text(Option<String>),
    /// A 64-bit integer (a `u64` through `to_i64`, bit-preserving).
    Int(Option<i64>),
    Real(Option<f64>),
    Flag(bool),
    Id(Uuid),
    Time(Option<OffsetDateTime>),
    Bytes(Vec<u8>),
}

/// What the two stores' SQL dialects do differently on the write side.
pub(super) trait Dialect: Database {
    /// The larger of two integers: `MAX` (SQLite's scalar) or `GREATEST`.
    const GREATEST: &'static str;
    /// The row of the oldest accepted job, for a claim (`... WHERE {OLDEST_ACCEPTED}`).
    const OLDEST_ACCEPTED: &'static str;
    /// Pushes a placeholder and binds `v` to it.
    fn bind(q: &mut QueryBuilder<Self>, v: Value);
    /// Pushes the end of a lease of length `lease` that starts now (`now`: this process's
    /// clock, which PostgreSQL leaves for its own).
    fn push_lease_end(q: &mut QueryBuilder<Self>, now: OffsetDateTime, lease: Duration);
}

/// A column of the job record.
#[derive(Clone, Copy, Debug)]
enum Col {
    Id,
    Status,
    Message,
    Seed,
    Placed,
    Total,
    TotalIsEstimate,
    Created,
    Started,
    Finished,
    Updated,
    Version,
    ResultsBytes,
}

impl Col {
    fn name(self) -> &'static str {
        match self {
            Col::Id => "id",
            Col::Status => "status",
            Col::Message => "message",
            Col::Seed => "seed",
            Col::Placed => "placed",
            Col::Total => "total",
            Col::TotalIsEstimate => "total_is_estimate",
            Col::Created => "created",
            Col::Started => "started",
            Col::Finished => "finished",
            Col::Updated => "updated",
            Col::Version => "version",
            Col::ResultsBytes => "results_bytes",
        }
    }

    /// The column's value in `r`.
    fn of(self, r: &JobRecord) -> Value {
        match self {
            Col::Id => Value::Id(r.id),
            Col::Status => Value::Text(Some(r.status.as_str().into())),
            Col::Message => Value::Text(r.message.clone()),
            Col::Seed => Value::Int(Some(to_i64(r.seed))),
            Col::Placed => Value::Int(Some(to_i64(r.placed))),
            Col::Total => Value::Int(Some(to_i64(r.total))),
            Col::TotalIsEstimate => Value::Flag(r.total_is_estimate),
            Col::Created => Value::Time(Some(r.created)),
            Col::Started => Value::Time(r.started),
            Col::Finished => Value::Time(r.finished),
            Col::Updated => Value::Time(Some(r.updated)),
            Col::Version => Value::Int(Some(to_i64(r.version))),
            Col::ResultsBytes => Value::Int(r.results_bytes.map(to_i64)),
        }
    }
}

/// The columns a new job is stored with (after `idempotency_key` and `spec`).
const INSERTED: [Col; 12] = [
    Col::Id,
    Col::Seed,
    Col::Status,
    Col::Message,
    Col::Placed,
    Col::Total,
    Col::TotalIsEstimate,
    Col::Created,
    Col::Started,
    Col::Finished,
    Col::Updated,
    Col::Version,
];

/// The columns a running job's progress saves (besides its version and rates).
const PROGRESS: [Col; 4] = [Col::Placed, Col::Total, Col::TotalIsEstimate, Col::Updated];

/// The columns a finished job stores.
const FINISHED: [Col; 9] = [
    Col::Status,
    Col::Message,
    Col::Placed,
    Col::Total,
    Col::TotalIsEstimate,
    Col::Finished,
    Col::Updated,
    Col::Version,
    Col::ResultsBytes,
];

/// What the worker's lease-conditional updates also clear.
const NO_LEASE: &str = "lease_until = NULL, mean_height_um = NULL, spheres_per_s = NULL";

/// Pushes `col = value, ...` for `cols` of `rec`.
fn set<D: Dialect>(q: &mut QueryBuilder<D>, rec: &JobRecord, cols: &[Col]) {
    for (k, c) in cols.iter().enumerate() {
        q.push(if k == 0 { "" } else { ", " }).push(c.name()).push(" = ");
        D::bind(q, c.of(rec));
    }
}

/// ` WHERE id = {id} AND lease_token = {token} AND status = 'running'`: the worker's claim
/// still holds.
fn claimed<D: Dialect>(q: &mut QueryBuilder<D>, id: Uuid, token: Uuid) {
    q.push(" WHERE id = ");
    D::bind(q, Value::Id(id));
    q.push(" AND lease_token = ");
    D::bind(q, Value::Id(token));
    q.push(" AND status = 'running'");
}

/// Stores a new job; with `bound`, only while fewer than `bound` jobs are accepted (one
/// statement, for a store that serializes writers; otherwise the caller counts under a
/// lock).
///
/// `study`: the job is a study's, under the planner's key (`studies`).
pub(super) fn insert<D: Dialect>(
    job: &NewJob,
    bound: Option<usize>,
    study: Option<(Uuid, &str)>,
) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("INSERT INTO jobs (idempotency_key, spec");
    if study.is_some() {
        q.push(", study_id, study_key");
    }
    for c in INSERTED {
        q.push(", ").push(c.name());
    }
    q.push(if bound.is_some() { ") SELECT " } else { ") VALUES (" });
    D::bind(&mut q, Value::Text(job.idempotency_key.clone()));
    q.push(", ");
    D::bind(&mut q, Value::Bytes(job.spec.clone()));
    if let Some((id, key)) = study {
        q.push(", ");
        D::bind(&mut q, Value::Id(id));
        q.push(", ");
        D::bind(&mut q, Value::Text(Some(key.to_string())));
    }
    for c in INSERTED {
        q.push(", ");
        D::bind(&mut q, c.of(&job.rec));
    }
    match bound {
        Some(n) => {
            q.push(" WHERE (SELECT COUNT(*) FROM jobs WHERE status = 'accepted') < ");
            D::bind(&mut q, Value::Int(Some(n as i64)));
        }
        None => {
            q.push(")");
        }
    }
    q
}

/// The oldest accepted job -> running under `c`, one more attempt; returns `cols!()`.
pub(super) fn claim<D: Dialect>(c: &Claim) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("UPDATE jobs SET status = 'running', message = NULL, started = ");
    D::bind(&mut q, Value::Time(Some(c.at)));
    q.push(", updated = ");
    D::bind(&mut q, Value::Time(Some(c.at)));
    q.push(", version = version + 1, attempts = attempts + 1, replica = ");
    D::bind(&mut q, Value::Text(Some(c.replica.clone())));
    q.push(", lease_token = ");
    D::bind(&mut q, Value::Id(c.token));
    q.push(", lease_until = ");
    D::push_lease_end(&mut q, c.at, c.lease);
    q.push(", mean_height_um = NULL, spheres_per_s = NULL WHERE ");
    q.push(D::OLDEST_ACCEPTED).push(" RETURNING ").push(cols!());
    q
}

/// Renews the lease of a job running under `b.token` and saves its progress.
pub(super) fn heartbeat<D: Dialect>(b: &Heartbeat) -> QueryBuilder<D> {
    let r = &b.snap.rec;
    let mut q = QueryBuilder::new("UPDATE jobs SET ");
    set(&mut q, r, &PROGRESS);
    q.push(", version = ").push(D::GREATEST).push("(version, ");
    D::bind(&mut q, Col::Version.of(r));
    q.push("), mean_height_um = ");
    D::bind(&mut q, Value::Real(b.snap.mean_height_um));
    q.push(", spheres_per_s = ");
    D::bind(&mut q, Value::Real(b.snap.spheres_per_s));
    q.push(", lease_until = ");
    D::push_lease_end(&mut q, OffsetDateTime::now_utc(), b.lease);
    claimed(&mut q, r.id, b.token);
    q
}

/// running (under `token`) -> `rec`, a terminal record.
pub(super) fn finish<D: Dialect>(rec: &JobRecord, token: Uuid) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("UPDATE jobs SET ");
    set(&mut q, rec, &FINISHED);
    q.push(", ").push(NO_LEASE);
    claimed(&mut q, rec.id, token);
    q
}

/// accepted|running -> dismissed at `at`, the version above both the stored one and
/// `seen`; returns `cols!()`.
pub(super) fn dismiss<D: Dialect>(id: Uuid, at: OffsetDateTime, seen: u64) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new(
        "UPDATE jobs SET status = 'dismissed', message = 'dismissed by request', finished = ",
    );
    D::bind(&mut q, Value::Time(Some(at)));
    q.push(", updated = ");
    D::bind(&mut q, Value::Time(Some(at)));
    q.push(", version = ").push(D::GREATEST).push("(version, ");
    D::bind(&mut q, Value::Int(Some(to_i64(seen))));
    q.push(") + 1, ").push(NO_LEASE).push(" WHERE id = ");
    D::bind(&mut q, Value::Id(id));
    q.push(" AND status IN ('accepted', 'running') RETURNING ").push(cols!());
    q
}

/// running (under `token`) -> accepted with `message`, handed back at shutdown: the version
/// bumped by `bump`, the attempt it used not counted.
pub(super) fn requeue<D: Dialect>(
    id: Uuid,
    token: Uuid,
    bump: u64,
    message: &str,
) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("UPDATE jobs SET status = 'accepted', message = ");
    D::bind(&mut q, Value::Text(Some(message.into())));
    q.push(", started = NULL, placed = 0, version = version + ");
    D::bind(&mut q, Value::Int(Some(to_i64(bump))));
    q.push(", attempts = ").push(D::GREATEST).push("(attempts - 1, 0), ").push(NO_LEASE);
    claimed(&mut q, id, token);
    q
}

/// Records the size of a successful job's results directory.
pub(super) fn results_bytes<D: Dialect>(id: Uuid, bytes: u64) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("UPDATE jobs SET results_bytes = ");
    D::bind(&mut q, Value::Int(Some(to_i64(bytes))));
    q.push(" WHERE id = ");
    D::bind(&mut q, Value::Id(id));
    q.push(" AND status = 'successful'");
    q
}

/// Removes a job.
pub(super) fn delete<D: Dialect>(id: Uuid) -> QueryBuilder<D> {
    let mut q = QueryBuilder::new("DELETE FROM jobs WHERE id = ");
    D::bind(&mut q, Value::Id(id));
    q
}
