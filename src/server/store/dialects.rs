//! How each dialect stores the service's types, side by side: the read side (`JobRow`, a
//! fetched row column by column, decoded once in `rows`) and the write side (`Dialect`, a
//! value bound to a statement, the statements written once in `write`).
//!
//! SQLite keeps ids and times as text (RFC 3339) and flags as integers, and its leases in
//! this process's clock (unix milliseconds): it is used by this process alone. PostgreSQL
//! has `UUID`, `TIMESTAMPTZ` and `BOOLEAN`, and leases in the database's clock (`now()`), so
//! that the replicas' clocks do not matter.

use super::StoreResult;
use super::rows::{JobRow, corrupt};
use super::write::{Dialect, Value};
use crate::server::model::{parse_rfc3339, rfc3339};
use sqlx::postgres::PgRow;
use sqlx::sqlite::SqliteRow;
use sqlx::{Postgres, QueryBuilder, Row, Sqlite};
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

/// Unix milliseconds, the lease clock.
pub(super) fn millis(t: OffsetDateTime) -> i64 {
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

/// SQLite's side of the write statements: text ids and times, integer flags, leases in this
/// process's clock; writers are serialized, so the oldest accepted job is simply the first.
impl Dialect for Sqlite {
    const GREATEST: &'static str = "MAX";
    const OLDEST_ACCEPTED: &'static str = "seq = (SELECT seq FROM jobs WHERE status = 'accepted' ORDER BY seq LIMIT 1) AND status = 'accepted'";
    fn bind(q: &mut QueryBuilder<Self>, v: Value) {
        match v {
            Value::Text(s) => q.push_bind(s),
            Value::Int(n) => q.push_bind(n),
            Value::Real(x) => q.push_bind(x),
            Value::Flag(b) => q.push_bind(i64::from(b)),
            Value::Id(id) => q.push_bind(id.to_string()),
            Value::Time(t) => q.push_bind(t.map(rfc3339)),
            Value::Bytes(b) => q.push_bind(b),
        };
    }
    fn push_lease_end(q: &mut QueryBuilder<Self>, now: OffsetDateTime, lease: Duration) {
        q.push_bind(lease_end(now, lease));
    }
}

/// PostgreSQL's native types: `UUID`, `TIMESTAMPTZ`, `BOOLEAN`.
impl JobRow for PgRow {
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
        Ok(self.try_get::<i32, _>("attempts")? as u32)
    }
    fn flag(&self, col: &str) -> StoreResult<bool> {
        Ok(self.try_get(col)?)
    }
    fn real(&self, col: &str) -> StoreResult<Option<f64>> {
        Ok(self.try_get(col)?)
    }
    fn uuid(&self, col: &str) -> StoreResult<Option<Uuid>> {
        Ok(self.try_get(col)?)
    }
    fn time(&self, col: &str) -> StoreResult<Option<OffsetDateTime>> {
        Ok(self.try_get(col)?)
    }
}

/// PostgreSQL's side of the write statements: native types, leases in the database's clock,
/// and a claim that skips the rows other replicas are claiming.
impl Dialect for Postgres {
    const GREATEST: &'static str = "GREATEST";
    const OLDEST_ACCEPTED: &'static str = "id = (SELECT id FROM jobs WHERE status = 'accepted' ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED)";
    fn bind(q: &mut QueryBuilder<Self>, v: Value) {
        match v {
            Value::Text(s) => q.push_bind(s),
            Value::Int(n) => q.push_bind(n),
            Value::Real(x) => q.push_bind(x),
            Value::Flag(b) => q.push_bind(b),
            Value::Id(id) => q.push_bind(id),
            Value::Time(t) => q.push_bind(t),
            Value::Bytes(b) => q.push_bind(b),
        };
    }
    fn push_lease_end(q: &mut QueryBuilder<Self>, _now: OffsetDateTime, lease: Duration) {
        q.push("now() + make_interval(secs => ").push_bind(lease.as_secs_f64()).push(")");
    }
}
