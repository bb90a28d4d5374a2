//! The HTTP service (`powderbed serve`): an OGC API - Processes job API around the engine.
//!
//! A tour, in the order a job travels:
//! - [`settings`]: layered configuration (embedded `configs/powderbed.toml`, file, env, flags);
//!   `memory` lowers the job memory to fit an inherited address-space limit.
//! - `routes`: the axum router; `POST /jobs` validates the job (`library`) and stores it
//!   ([`store`]: SQLite on one machine, PostgreSQL for several replicas), which queues it
//!   (the store is the queue, bounded by `max_queued`), and rings the `wakeup`.
//! - `worker`: a fixed pool of threads claims the oldest job from the store, runs it in a
//!   child process (`child`), reports progress to the `hub` (one `watch` channel per live
//!   job) and writes the results directory (`files`).
//! - `lease`: renews the leases of the jobs running here (saving their progress for the
//!   other replicas) and requeues the jobs of replicas whose leases expired.
//! - `routes::events` streams the hub as Server-Sent Events (`follow` feeds it from the
//!   store for jobs running elsewhere); the result routes stream the stored files
//!   (`routes::stored_file`), and `render` makes the viewer formats and figures on first
//!   request. Every route negotiates its representation with `accept` (`?f=`, then `Accept`).
//! - [`Application`] wires it all and runs it until a shutdown signal.
//!
//! Errors are one enum, `error::ApiError`, each variant one row of its problem table
//! (`ApiError::problem`), rendered as RFC 9457 problem documents.

mod accept;
mod assets;
mod child;
mod disk;
mod error;
mod files;
mod follow;
mod hub;
mod lease;
mod library;
mod memory;
mod model;
mod probe;
mod render;
mod retention;
mod routes;
pub mod settings;
mod shedding;
mod startup;
mod state;
pub mod store;
mod study_driver;
mod telemetry;
mod wakeup;
mod worker;

pub use child::worker_main::job_worker_main;
pub use model::{JobRecord, JobStatus, Snapshot};
pub use routes::ROUTES;
pub use settings::{Overrides, Settings};
pub use startup::{Application, shutdown_signal};
pub use worker::{Runner, engine_runner};

use std::path::PathBuf;

/// Flags of `powderbed serve` (each overrides the configuration file and the environment).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct ServeArgs {
    /// Configuration file (TOML); settings it omits keep their defaults. Default:
    /// $POWDERBED_CONFIG, else /etc/powderbed/powderbed.toml if it exists.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Address to listen on, e.g. 127.0.0.1:8080.
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<std::net::SocketAddr>,
    /// Directory of the results (and of the default SQLite database); with PostgreSQL, a
    /// volume every replica mounts.
    #[arg(long, value_name = "DIR")]
    pub data_dir: Option<PathBuf>,
    /// The job store: `sqlite:` (default) or `postgres://user:password@host:port/db`.
    #[arg(long, value_name = "URL")]
    pub database_url: Option<String>,
}

/// Runs the service until SIGINT/SIGTERM.
pub fn run_serve(args: ServeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let flags =
        Overrides { bind: args.bind, data_dir: args.data_dir, database_url: args.database_url };
    let file = Settings::config_file(args.config.as_deref());
    let settings = Settings::load(file.as_deref(), &flags)?;
    telemetry::init_logging(settings.log_format);
    match &file {
        Some(f) => tracing::info!(file = %f.display(), "settings read from {}", f.display()),
        None => tracing::info!("no settings file: defaults and POWDERBED_* variables"),
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("powderbed-http")
        .build()?;
    rt.block_on(async move {
        let app = Application::build(settings).await?;
        app.run_until(shutdown_signal()).await
    })
    .map_err(|e| format!("{e:#}").into())
}

/// Flags of `powderbed health` (the settings are read as `serve` reads them).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct HealthArgs {
    /// Configuration file (TOML), as for `serve`. Default: $POWDERBED_CONFIG, else
    /// /etc/powderbed/powderbed.toml if it exists.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Address the service listens on (its `bind`); a wildcard is probed on loopback.
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<std::net::SocketAddr>,
}

/// `GET /health` on the service the settings describe, within 3 s: exit status 0 when it
/// answers 200 `{"status":"ok"}`, 1 otherwise (the reason on stderr).
pub fn run_health(args: HealthArgs) -> std::process::ExitCode {
    use std::process::ExitCode;
    let flags = Overrides { bind: args.bind, ..Overrides::default() };
    let file = Settings::config_file(args.config.as_deref());
    let settings = match Settings::load(file.as_deref(), &flags) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("powderbed health: {e}");
            return ExitCode::FAILURE;
        }
    };
    let addr = probe::probe_addr(settings.bind);
    match probe::check_health(addr, probe::HEALTH_TIMEOUT) {
        Ok(()) => {
            println!("ok: http://{addr}/health");
            ExitCode::SUCCESS
        }
        Err(why) => {
            eprintln!("powderbed health: unhealthy: {why}");
            ExitCode::FAILURE
        }
    }
}
