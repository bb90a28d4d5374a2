//! Layered configuration: the embedded `configs/powderbed.toml` (every setting with its
//! default), then an optional file, then `POWDERBED_*` environment variables, then flags.

use figment::Figment;
use figment::providers::{Env, Format, Serialized, Toml};
use serde::{Deserialize, Deserializer, Serialize};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

/// The defaults, exactly the shipped file.
pub const DEFAULTS_TOML: &str = include_str!("../../configs/powderbed.toml");

/// The settings file `serve` and `health` read when no `--config` is given and
/// [`CONFIG_ENV`] is unset, if it exists (the image copies `configs/powderbed.toml` there).
pub const DEFAULT_CONFIG_PATH: &str = "/etc/powderbed/powderbed.toml";
/// The environment variable that names the settings file in place of
/// [`DEFAULT_CONFIG_PATH`] (the file must exist); set but empty: no file.
pub const CONFIG_ENV: &str = "POWDERBED_CONFIG";

/// Every setting's key (also the environment suffix, in capitals).
const KEYS: [&str; 22] = [
    "bind",
    "data_dir",
    "workers",
    "max_queued",
    "body_limit_bytes",
    "max_particles",
    "shutdown_deadline_s",
    "auth_tokens",
    "log_format",
    "worker_exe",
    "max_job_memory_mb",
    "max_job_seconds",
    "threads_per_job",
    "max_attempts",
    "job_address_space_mb",
    "database_url",
    "lease_s",
    "replica_id",
    "min_free_disk_mb",
    "retention_hours",
    "max_results_mb",
    "max_study_jobs",
];

/// Address space a job's process maps beyond the heap its job needs: the executable and
/// its libraries, thread stacks, and glibc's per-thread malloc arenas (64 MB reserved each).
pub const ADDRESS_SPACE_HEADROOM_BYTES: u64 = 512 << 20;
/// ... and per deposition thread beyond the first (`threads_per_job`): its stack (2 MiB)
/// and the malloc arena glibc reserves for it (64 MiB), rounded up.
pub const ADDRESS_SPACE_PER_THREAD_BYTES: u64 = 72 << 20;

/// Log output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LogFormat {
    /// One human-readable line an event.
    Text,
    /// One JSON object an event (for a log collector).
    Json,
}

/// The service's settings; see `configs/powderbed.toml` for each one's meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// The listen address (`127.0.0.1:8080`; port 0: any free port).
    pub bind: SocketAddr,
    /// Where the results (and the SQLite database) live.
    pub data_dir: PathBuf,
    /// 0: one per core.
    pub workers: usize,
    /// Jobs waiting for a worker in the whole queue before `POST /jobs` answers 503.
    pub max_queued: usize,
    /// Largest request body, bytes (413 beyond).
    pub body_limit_bytes: usize,
    /// Largest job, in spheres dropped or estimated (422 beyond).
    pub max_particles: u64,
    /// Largest estimated peak memory of one job, MB (10^6 bytes); 0: three quarters of the
    /// machine's memory divided by the workers.
    pub max_job_memory_mb: u64,
    /// Longest a job may run, seconds; 0: no limit.
    pub max_job_seconds: u64,
    /// Threads of one job's deposition (`engine::deposit_on`; the result does not depend on
    /// it); 0: every core. Default 1, so that the workers do not compete for the cores.
    pub threads_per_job: usize,
    /// Starts of a job whose process keeps ending before it finishes, before it is failed.
    pub max_attempts: u32,
    /// Address-space limit of each job's process, MB; 0: from `max_job_memory_mb` with
    /// headroom. Set lower only to exercise the containment.
    pub job_address_space_mb: u64,
    /// Seconds a shutdown waits for running jobs to finish before it stops them (they are
    /// requeued and rerun at the next start).
    pub shutdown_deadline_s: u64,
    /// Bearer tokens the API accepts; empty: no authentication.
    #[serde(deserialize_with = "list_or_csv")]
    pub auth_tokens: Vec<String>,
    /// How the log is written.
    pub log_format: LogFormat,
    /// The powderbed executable that runs work in child processes (jobs, figures); empty:
    /// this executable. Tests point it at the built binary (their own executable is the
    /// test harness).
    #[serde(default)]
    pub worker_exe: PathBuf,
    /// The job store: `sqlite:` (a file in `data_dir`, one machine) or `postgres://...` (a
    /// queue shared by any number of replicas, which must all mount the same `data_dir`).
    pub database_url: String,
    /// Seconds a claimed job's lease lasts without renewal (its replica renews it every
    /// second); a replica that dies has its jobs rerun elsewhere this long after. >= 2.
    pub lease_s: u64,
    /// This process's name in the job store (with its leases, in the logs); empty: a fresh
    /// uuid per start. Set it per replica to have a restarted replica recover its own jobs
    /// at once instead of after their leases.
    pub replica_id: String,
    /// Least free space of the results volume (`data_dir`), MB (10^6 bytes): below it, or
    /// below a job's estimated results, a new job is refused (507) and queued jobs wait.
    /// 0: no floor (only the job's estimate counts).
    pub min_free_disk_mb: u64,
    /// Hours after it finished that a job's result files are removed (its status document
    /// stays, marked `expired`); fractional hours allowed. 0: kept until deleted. >= 0.
    pub retention_hours: f64,
    /// Largest total of the finished jobs' result files, MB: beyond it the oldest jobs'
    /// files are removed (their status documents stay). 0: no quota.
    pub max_results_mb: u64,
    /// Most jobs one study may run (`crate::study::StudyLimits::max_study_jobs`). >= 1.
    pub max_study_jobs: u64,
}

/// Overrides given as flags.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Overrides {
    /// `--bind ADDR`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bind: Option<SocketAddr>,
    /// `--data-dir DIR`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub data_dir: Option<PathBuf>,
    /// `--database-url URL`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub database_url: Option<String>,
}

/// A list given as a TOML array or as one comma-separated string (the environment's form).
fn list_or_csv<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        List(Vec<String>),
        One(String),
    }
    Ok(match Either::deserialize(d)? {
        Either::List(v) => v,
        Either::One(s) => {
            s.split(',').map(str::trim).filter(|t| !t.is_empty()).map(String::from).collect()
        }
    })
}

impl Settings {
    /// The embedded defaults alone.
    pub fn defaults() -> Self {
        Figment::from(Toml::string(DEFAULTS_TOML))
            .extract()
            .expect("the embedded configs/powderbed.toml is valid")
    }

    /// Defaults, then `file`, then the environment, then `flags`.
    pub fn load(file: Option<&Path>, flags: &Overrides) -> Result<Self, Box<figment::Error>> {
        let mut fig = Figment::from(Toml::string(DEFAULTS_TOML));
        if let Some(f) = file {
            if !f.is_file() {
                return Err(Box::new(figment::Error::from(format!(
                    "configuration file {} not found",
                    f.display()
                ))));
            }
            fig = fig.merge(Toml::file(f));
        }
        fig.merge(Env::prefixed("POWDERBED_").filter(|k| KEYS.iter().any(|key| k == *key)))
            .merge(Serialized::defaults(flags))
            .extract()
            .map_err(Box::new)
    }

    /// The settings file to read: `flag` (`--config`), else the one [`CONFIG_ENV`] names
    /// (none if it is empty), else [`DEFAULT_CONFIG_PATH`] if that file exists.
    pub fn config_file(flag: Option<&Path>) -> Option<PathBuf> {
        choose_config_file(flag, std::env::var_os(CONFIG_ENV), Path::new(DEFAULT_CONFIG_PATH))
    }

    /// The limits every job is validated against.
    pub fn limits(&self) -> crate::jobspec::Limits {
        crate::jobspec::Limits {
            max_particles: self.max_particles,
            max_memory_bytes: self.max_job_memory_bytes(),
            memory_setting: "max_job_memory_mb",
            figures: true,
        }
    }

    /// `max_job_memory_mb` in bytes, its default resolved.
    pub fn max_job_memory_bytes(&self) -> u64 {
        if self.max_job_memory_mb == 0 {
            crate::memory::default_job_memory_bytes(self.worker_count())
        } else {
            self.max_job_memory_mb.saturating_mul(1_000_000)
        }
    }

    /// The address-space limit of a job's process, bytes: `job_address_space_mb`, or the
    /// job's memory limit plus [`ADDRESS_SPACE_HEADROOM_BYTES`] (the binary's mappings,
    /// thread stacks and the allocator's reserved arenas count against an address space).
    pub fn job_address_space_bytes(&self) -> u64 {
        if self.job_address_space_mb == 0 {
            let threads = self.job_threads().saturating_sub(1) as u64;
            self.max_job_memory_bytes()
                .saturating_add(ADDRESS_SPACE_HEADROOM_BYTES)
                .saturating_add(threads.saturating_mul(ADDRESS_SPACE_PER_THREAD_BYTES))
        } else {
            self.job_address_space_mb.saturating_mul(1_000_000)
        }
    }

    /// The threads each job's deposition runs on: `threads_per_job`, or every core.
    pub fn job_threads(&self) -> usize {
        match self.threads_per_job {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
    }

    /// The executable child processes run: `worker_exe`, or this executable.
    pub fn worker_exe(&self) -> std::io::Result<PathBuf> {
        if self.worker_exe.as_os_str().is_empty() {
            std::env::current_exe()
        } else {
            Ok(self.worker_exe.clone())
        }
    }

    /// `lease_s` as a duration (at least 2 s: the lease must outlive a missed renewal).
    pub fn lease(&self) -> std::time::Duration {
        std::time::Duration::from_secs(self.lease_s.max(2))
    }

    /// `min_free_disk_mb` in bytes.
    pub fn min_free_disk_bytes(&self) -> u64 {
        self.min_free_disk_mb.saturating_mul(1_000_000)
    }

    /// The limits of a study: its jobs' (`job`, as a job's) and `max_study_jobs`.
    pub fn study_limits(&self, job: &crate::jobspec::Limits) -> crate::study::StudyLimits {
        crate::study::StudyLimits { job: *job, max_study_jobs: self.max_study_jobs }
    }

    /// `max_results_mb` in bytes; `None`: no quota.
    pub fn max_results_bytes(&self) -> Option<u64> {
        (self.max_results_mb > 0).then(|| self.max_results_mb.saturating_mul(1_000_000))
    }

    /// `retention_hours` as a duration; `None`: kept forever. Err: not a finite number >= 0.
    pub fn retention(&self) -> Result<Option<std::time::Duration>, String> {
        let h = self.retention_hours;
        if !h.is_finite() || h < 0.0 {
            return Err(format!("retention_hours must be a number >= 0 (0: keep), not {h}"));
        }
        // Beyond a century it is "forever" (and `Duration` has no infinity).
        Ok((h > 0.0).then(|| std::time::Duration::from_secs_f64(h.min(876_000.0) * 3600.0)))
    }

    /// Worker threads to start.
    pub fn worker_count(&self) -> usize {
        if self.workers == 0 {
            std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
        } else {
            self.workers
        }
    }
}

/// [`Settings::config_file`] with the environment's value and the default path given.
fn choose_config_file(
    flag: Option<&Path>,
    env: Option<std::ffi::OsString>,
    default: &Path,
) -> Option<PathBuf> {
    match (flag, env) {
        (Some(f), _) => Some(f.to_path_buf()),
        (None, Some(e)) if e.is_empty() => None,
        (None, Some(e)) => Some(PathBuf::from(e)),
        (None, None) => default.is_file().then(|| default.to_path_buf()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_file_is_the_flag_then_the_variable_then_the_default_path_if_it_exists() {
        let dir = tempfile::tempdir().unwrap();
        let here = dir.path().join("powderbed.toml");
        let absent = dir.path().join("absent.toml");
        let flag = Path::new("flag.toml");
        assert_eq!(
            choose_config_file(Some(flag), Some("env.toml".into()), &here),
            Some(flag.into())
        );
        assert_eq!(
            choose_config_file(None, Some("env.toml".into()), &here),
            Some("env.toml".into())
        );
        assert_eq!(choose_config_file(None, Some("".into()), &here), None);
        assert_eq!(choose_config_file(None, None, &absent), None);
        std::fs::write(&here, "workers = 1\n").unwrap();
        assert_eq!(choose_config_file(None, None, &here), Some(here.clone()));
    }

    #[test]
    fn embedded_file_gives_the_documented_defaults() {
        let s = Settings::defaults();
        assert_eq!(s.bind, "127.0.0.1:8080".parse().unwrap());
        assert_eq!(s.data_dir, PathBuf::from("./data"));
        assert_eq!(s.max_queued, 64);
        assert_eq!(s.body_limit_bytes, 65536);
        assert!(s.auth_tokens.is_empty());
        assert_eq!(s.log_format, LogFormat::Text);
        assert_eq!(s.database_url, "sqlite:");
        assert_eq!(s.lease_s, 30);
        assert_eq!(s.replica_id, "");
        assert_eq!((s.min_free_disk_mb, s.max_results_mb), (1024, 0));
        assert_eq!(s.retention(), Ok(None));
    }

    #[test]
    fn retention_takes_fractional_hours_and_refuses_negative_ones() {
        let mut s = Settings::defaults();
        s.retention_hours = 0.5;
        assert_eq!(s.retention(), Ok(Some(std::time::Duration::from_secs(1800))));
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            s.retention_hours = bad;
            assert!(s.retention().unwrap_err().contains("retention_hours"), "{bad}");
        }
    }

    // figment's `Jail` closures return its (large) error type.
    #[allow(clippy::result_large_err)]
    #[test]
    fn env_and_flags_override_in_order() {
        figment::Jail::expect_with(|jail| {
            jail.set_env("POWDERBED_WORKERS", "1");
            jail.set_env("POWDERBED_AUTH_TOKENS", "a, b");
            jail.set_env("POWDERBED_BIND", "127.0.0.1:9000");
            jail.set_env("POWDERBED_UNRELATED", "ignored");
            jail.set_env("POWDERBED_DATABASE_URL", "postgres://pb@db/pb");
            jail.set_env("POWDERBED_LEASE_S", "5");
            let flags = Overrides {
                bind: Some("127.0.0.1:9001".parse().unwrap()),
                data_dir: None,
                database_url: Some("postgres://pb@other/pb".into()),
            };
            let s = Settings::load(None, &flags).unwrap();
            assert_eq!(s.workers, 1);
            assert_eq!(s.auth_tokens, vec!["a".to_string(), "b".to_string()]);
            assert_eq!(s.bind, "127.0.0.1:9001".parse().unwrap());
            assert_eq!(s.database_url, "postgres://pb@other/pb");
            assert_eq!(s.lease_s, 5);
            Ok(())
        });
    }

    #[allow(clippy::result_large_err)]
    #[test]
    fn a_file_overrides_defaults_and_env_overrides_the_file() {
        figment::Jail::expect_with(|jail| {
            jail.create_file("pb.toml", "workers = 3\nmax_queued = 5\nlog_format = \"json\"")?;
            jail.set_env("POWDERBED_MAX_QUEUED", "7");
            let s = Settings::load(Some(Path::new("pb.toml")), &Overrides::default()).unwrap();
            assert_eq!((s.workers, s.max_queued, s.log_format), (3, 7, LogFormat::Json));
            jail.create_file("bad.toml", "wokers = 3")?;
            assert!(Settings::load(Some(Path::new("bad.toml")), &Overrides::default()).is_err());
            assert!(
                Settings::load(Some(Path::new("missing.toml")), &Overrides::default()).is_err()
            );
            Ok(())
        });
    }
}
