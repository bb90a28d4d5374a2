//! The schema's versions, per dialect (`migrations/sqlite/`, `migrations/postgres/`),
//! embedded so that the binary needs no files beside it, and applied in order by sqlx's
//! migrator (recorded in `_sqlx_migrations`; on PostgreSQL under an advisory lock, so
//! replicas starting together migrate once).

use super::{StoreError, StoreResult};
use sqlx::SqlSafeStr;
use sqlx::migrate::{Migrate, Migration, MigrationType, Migrator};

/// One migration: its version, name and SQL.
type Step = (i64, &'static str, &'static str);

/// The SQLite schema.
pub(super) const SQLITE: [Step; 5] = [
    (1, "jobs", include_str!("../../../migrations/sqlite/0001_jobs.sql")),
    (2, "attempts", include_str!("../../../migrations/sqlite/0002_attempts.sql")),
    (3, "leases", include_str!("../../../migrations/sqlite/0003_leases.sql")),
    (4, "retention", include_str!("../../../migrations/sqlite/0004_retention.sql")),
    (5, "studies", include_str!("../../../migrations/sqlite/0005_studies.sql")),
];

/// The PostgreSQL schema.
pub(super) const POSTGRES: [Step; 3] = [
    (1, "jobs", include_str!("../../../migrations/postgres/0001_jobs.sql")),
    (2, "retention", include_str!("../../../migrations/postgres/0002_retention.sql")),
    (3, "studies", include_str!("../../../migrations/postgres/0003_studies.sql")),
];

/// Brings the database behind `pool` to the last of `steps`.
pub(super) async fn migrate<'a, A>(steps: &[Step], pool: A) -> StoreResult<()>
where
    A: sqlx::Acquire<'a>,
    <A::Connection as std::ops::Deref>::Target: Migrate,
{
    let migrations = steps
        .iter()
        .map(|(v, name, sql)| {
            Migration::new(*v, (*name).into(), MigrationType::Simple, (*sql).into_sql_str(), false)
        })
        .collect();
    Migrator::with_migrations(migrations)
        .run(pool)
        .await
        .map_err(|e| StoreError(format!("migrating the database: {e}")))
}
