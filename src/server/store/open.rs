//! `database_url`: which store to open.

use super::{JobStore, PgStore, SqliteStore, StoreError, StoreResult};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A parsed `database_url`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DatabaseUrl {
    /// `sqlite:` (the file `powderbed.sqlite3` in the data directory) or `sqlite:PATH`.
    Sqlite(Option<PathBuf>),
    /// `postgres://...` or `postgresql://...`, as given.
    Postgres(String),
}

impl DatabaseUrl {
    /// Parses the setting; the error names it and the forms it takes.
    pub fn parse(url: &str) -> Result<Self, String> {
        let url = url.trim();
        if url.is_empty() || url == "sqlite:" || url == "sqlite://" {
            return Ok(DatabaseUrl::Sqlite(None));
        }
        if let Some(path) = url.strip_prefix("sqlite://").or_else(|| url.strip_prefix("sqlite:")) {
            let path = path.split('?').next().unwrap_or(path);
            return Ok(DatabaseUrl::Sqlite(Some(PathBuf::from(path))));
        }
        if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            return Ok(DatabaseUrl::Postgres(url.to_string()));
        }
        Err(format!(
            "database_url must be `sqlite:` (the default: a file in data_dir), `sqlite:PATH` \
             or `postgres://user:password@host:port/database`, not `{}`",
            redacted(url)
        ))
    }

    /// The URL as it may be logged: without its password.
    pub fn display(&self, data_dir: &Path) -> String {
        match self {
            DatabaseUrl::Sqlite(None) => {
                format!("sqlite:{}", data_dir.join("powderbed.sqlite3").display())
            }
            DatabaseUrl::Sqlite(Some(p)) => format!("sqlite:{}", p.display()),
            DatabaseUrl::Postgres(u) => redacted(u),
        }
    }
}

/// `url` with the password of its `user:password@` part replaced by `***`.
fn redacted(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else { return url.to_string() };
    let (authority, tail) = match rest.find(['/', '?']) {
        Some(i) => rest.split_at(i),
        None => (rest, ""),
    };
    match authority.rsplit_once('@') {
        Some((userinfo, host)) if userinfo.contains(':') => {
            let user = userinfo.split(':').next().unwrap_or("");
            format!("{scheme}://{user}:***@{host}{tail}")
        }
        _ => url.to_string(),
    }
}

/// Opens the store `url` names; `data_dir` holds the default SQLite file; a PostgreSQL pool
/// gets `connections` connections.
pub async fn open_store(
    url: &DatabaseUrl,
    data_dir: &Path,
    connections: u32,
) -> StoreResult<Arc<dyn JobStore>> {
    Ok(match url {
        DatabaseUrl::Sqlite(None) => {
            Arc::new(SqliteStore::open(&data_dir.join("powderbed.sqlite3")).await?)
        }
        DatabaseUrl::Sqlite(Some(p)) => Arc::new(SqliteStore::open(p).await?),
        DatabaseUrl::Postgres(u) => Arc::new(
            PgStore::connect(u, connections)
                .await
                .map_err(|e| StoreError(format!("{} ({})", e.0, redacted(u))))?,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_parse_and_passwords_never_show() {
        assert_eq!(DatabaseUrl::parse("sqlite:").unwrap(), DatabaseUrl::Sqlite(None));
        assert_eq!(DatabaseUrl::parse("").unwrap(), DatabaseUrl::Sqlite(None));
        assert_eq!(
            DatabaseUrl::parse("sqlite:///var/lib/pb.sqlite3").unwrap(),
            DatabaseUrl::Sqlite(Some("/var/lib/pb.sqlite3".into()))
        );
        assert_eq!(
            DatabaseUrl::parse("sqlite:jobs.db").unwrap(),
            DatabaseUrl::Sqlite(Some("jobs.db".into()))
        );
        let pg = DatabaseUrl::parse("postgres://pb:s3cret@db:5432/powderbed?sslmode=disable");
        let pg = pg.unwrap();
        let shown = pg.display(Path::new("."));
        assert_eq!(shown, "postgres://pb:***@db:5432/powderbed?sslmode=disable");
        assert_eq!(redacted("postgresql://pb@db/x"), "postgresql://pb@db/x");
        let err = DatabaseUrl::parse("mysql://root:hunter2@db/x").unwrap_err();
        assert!(err.contains("database_url") && !err.contains("hunter2"), "{err}");
    }
}
