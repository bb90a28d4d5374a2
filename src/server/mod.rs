//! The HTTP service (`powderbed serve`): an OGC API - Processes job API around the engine.
//!
//! A tour, in the order a job travels:
//! - [`settings`]: layered configuration (embedded `configs/powderbed.toml`, file, env, flags).
//! - `routes`: the axum router; `POST /jobs` validates the job (`library`), stores it
//!   ([`store`], SQLite) and puts it in the bounded `queue`.
//! - `worker`: a fixed pool of threads runs the engine, reports progress to the `hub`
//!   (one `watch` channel per live job) and writes the results directory (`files`).
//! - `routes::events` streams the hub as Server-Sent Events; the result routes stream the
//!   stored files.
//! - [`Application`] wires it all and runs it until a shutdown signal.
//!
//! Errors are one enum, `error::ApiError`, rendered as RFC 9457 problem documents.

mod child;
mod error;
mod files;
mod hub;
mod library;
mod model;
mod queue;
mod routes;
pub mod settings;
mod startup;
mod state;
pub mod store;
mod telemetry;
mod worker;

pub use child::worker_main::job_worker_main;
pub use model::{JobRecord, JobStatus};
pub use routes::ROUTES;
pub use settings::{Overrides, Settings};
pub use startup::{Application, shutdown_signal};
pub use worker::{Runner, engine_runner};

use std::path::PathBuf;

/// Flags of `powderbed serve` (each overrides the configuration file and the environment).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct ServeArgs {
    /// Configuration file (TOML); settings it omits keep their defaults.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Address to listen on, e.g. 127.0.0.1:8080.
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<std::net::SocketAddr>,
    /// Directory of the job database and results.
    #[arg(long, value_name = "DIR")]
    pub data_dir: Option<PathBuf>,
}

/// Runs the service until SIGINT/SIGTERM.
pub fn run_serve(args: ServeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let flags = Overrides { bind: args.bind, data_dir: args.data_dir };
    let settings = Settings::load(args.config.as_deref(), &flags)?;
    telemetry::init_logging(settings.log_format);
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
