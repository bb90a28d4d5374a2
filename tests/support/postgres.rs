//! A throwaway PostgreSQL cluster for one test: the Debian `postgresql` package's binaries
//! (`/usr/lib/postgresql/*/bin`, never PATH symlinks), `initdb` in a temporary directory, the
//! server on a free loopback port with its socket in that directory, one database. Run as
//! the unprivileged `postgres` user (via `runuser`) when the tests run as root, as initdb and
//! postgres refuse root. [`Drop`] stops the server and removes everything.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// Printed (to stderr) by every PostgreSQL test on a machine without the package.
pub const SKIPPED: &str = "SKIPPED: PostgreSQL tests need the Debian postgresql package \
                           (apt-get install -y --no-install-recommends postgresql)";

/// A running PostgreSQL server with one database, `powderbed`.
pub struct TestPostgres {
    bin: PathBuf,
    /// Run the binaries as this user (`runuser -u USER --`); `None`: as ourselves.
    user: Option<String>,
    dir: tempfile::TempDir,
    pub port: u16,
    running: bool,
}

/// The newest `/usr/lib/postgresql/<version>/bin` that has initdb, pg_ctl and psql.
fn find_bin() -> Option<PathBuf> {
    let mut found: Vec<(u32, PathBuf)> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .filter_map(|e| {
            let e = e.ok()?;
            let version: u32 = e.file_name().to_str()?.parse().ok()?;
            let bin = e.path().join("bin");
            ["initdb", "pg_ctl", "psql", "postgres"]
                .iter()
                .all(|b| bin.join(b).is_file())
                .then_some((version, bin))
        })
        .collect();
    found.sort();
    found.pop().map(|(_, b)| b)
}

fn is_root() -> bool {
    // The effective uid, without a libc dependency.
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .and_then(|l| l.split_whitespace().nth(2).map(|u| u == "0"))
        })
        .unwrap_or(false)
}

/// The uid and gid of `user` from /etc/passwd.
fn ids_of(user: &str) -> Option<(u32, u32)> {
    let passwd = std::fs::read_to_string("/etc/passwd").ok()?;
    passwd.lines().find_map(|l| {
        let f: Vec<&str> = l.split(':').collect();
        (f.first() == Some(&user))
            .then(|| Some((f.get(2)?.parse().ok()?, f.get(3)?.parse().ok()?)))?
    })
}

impl TestPostgres {
    /// Starts a cluster, or prints [`SKIPPED`] and returns `None` if the package is missing
    /// (panics instead under `POWDERBED_REQUIRE_FIXTURES=1`: `super::missing_fixture`).
    pub fn start() -> Option<Self> {
        let Some(bin) = find_bin() else {
            super::missing_fixture(SKIPPED);
            return None;
        };
        let user = is_root().then(|| "postgres".to_string());
        let dir = tempfile::Builder::new().prefix("powderbed-pg-").tempdir().unwrap();
        if let Some(u) = &user {
            let (uid, gid) = ids_of(u).unwrap_or_else(|| {
                panic!("running as root, the PostgreSQL tests need the `{u}` user (the package creates it)")
            });
            std::os::unix::fs::chown(dir.path(), Some(uid), Some(gid)).unwrap();
        }
        let mut pg = TestPostgres { bin, user, dir, port: 0, running: false };
        let data = pg.data_dir();
        let out = pg.run(
            "initdb",
            &[
                "-D",
                data.to_str().unwrap(),
                "-U",
                "postgres",
                "--auth=trust",
                "-E",
                "UTF8",
                "--no-sync",
                "--no-instructions",
            ],
        );
        assert!(out.status.success(), "initdb failed: {}", String::from_utf8_lossy(&out.stderr));
        // A free port can be taken between our probe and the server's bind: try a few.
        for _ in 0..5 {
            pg.port = super::free_port();
            if pg.pg_ctl_start() {
                pg.running = true;
                break;
            }
        }
        assert!(pg.running, "postgres did not start; its log:\n{}", pg.log());
        let out = pg.psql("postgres", "CREATE DATABASE powderbed");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        Some(pg)
    }

    fn data_dir(&self) -> PathBuf {
        self.dir.path().join("data")
    }

    fn socket_dir(&self) -> &Path {
        self.dir.path()
    }

    fn log_file(&self) -> PathBuf {
        self.dir.path().join("postgres.log")
    }

    /// The server's log so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(self.log_file()).unwrap_or_default()
    }

    /// The URL replicas connect with (TCP on loopback, trust authentication).
    pub fn url(&self) -> String {
        format!("postgres://postgres@127.0.0.1:{}/powderbed", self.port)
    }

    fn command(&self, program: &str) -> Command {
        let exe = self.bin.join(program);
        let mut c = match &self.user {
            Some(u) => {
                let mut c = Command::new("runuser");
                c.args(["-u", u, "--"]).arg(exe);
                c
            }
            None => Command::new(exe),
        };
        c.stdin(Stdio::null()).current_dir(self.dir.path());
        c
    }

    fn run(&self, program: &str, args: &[&str]) -> Output {
        self.command(program)
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("running {program}: {e}"))
    }

    fn pg_ctl_start(&self) -> bool {
        let opts = format!(
            "-p {} -k {} -c listen_addresses=127.0.0.1 -c fsync=off -c full_page_writes=off",
            self.port,
            self.socket_dir().display()
        );
        let data = self.data_dir();
        let log = self.log_file();
        let out = self.run(
            "pg_ctl",
            &[
                "-D",
                data.to_str().unwrap(),
                "-l",
                log.to_str().unwrap(),
                "-o",
                &opts,
                "-w",
                "-t",
                "60",
                "start",
            ],
        );
        out.status.success()
    }

    /// Stops the server (fast: open connections are closed at once), as an outage would.
    pub fn stop(&mut self) {
        let data = self.data_dir();
        let out = self.run("pg_ctl", &["-D", data.to_str().unwrap(), "-m", "fast", "-w", "stop"]);
        assert!(out.status.success(), "pg_ctl stop: {}", String::from_utf8_lossy(&out.stderr));
        self.running = false;
    }

    /// Starts the stopped server again, on the same port.
    pub fn restart(&mut self) {
        assert!(self.pg_ctl_start(), "postgres did not start again; its log:\n{}", self.log());
        self.running = true;
    }

    /// Runs `sql` in database `db` with psql; unaligned, tuples only.
    pub fn psql(&self, db: &str, sql: &str) -> Output {
        let port = self.port.to_string();
        let host = self.socket_dir().to_str().unwrap().to_string();
        self.run(
            "psql",
            &["-h", &host, "-p", &port, "-U", "postgres", "-d", db, "-X", "-A", "-t", "-c", sql],
        )
    }

    /// The result of a query on the `powderbed` database, one row per line, `|` between
    /// columns; panics if it fails.
    pub fn query(&self, sql: &str) -> String {
        let out = self.psql("powderbed", sql);
        assert!(out.status.success(), "psql {sql}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }
}

impl Drop for TestPostgres {
    fn drop(&mut self) {
        if self.running {
            let data = self.data_dir();
            let _ = self
                .command("pg_ctl")
                .args(["-D", data.to_str().unwrap(), "-m", "immediate", "-w", "stop"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status();
        }
    }
}
