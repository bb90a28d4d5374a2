//! `powderbed`: the command line. Thin: parse arguments, call into the library.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "powderbed",
    version,
    about = "Packing of a poured powder layer by exact sequential deposition"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run one job to files.
    Run(powderbed::cli::RunArgs),
    /// Check a job as the service would, and print its estimate (exit 2 with every problem).
    Validate(powderbed::cli::ValidateArgs),
    /// Write the packing of a finished run directory in other formats.
    Export(powderbed::cli::ExportArgs),
    /// Run a study: a family of jobs over one or two fields, or a fit of one to a target.
    Study(powderbed::cli::StudyArgs),
    /// Draw the figures of a finished run directory.
    Figures(powderbed::cli::FiguresArgs),
    /// Measure deposition speed and memory.
    Bench(powderbed::cli::BenchArgs),
    /// Run the HTTP service (the default command).
    #[cfg(feature = "server")]
    Serve(powderbed::server::ServeArgs),
    /// Check that the service the settings describe answers GET /health (exit 0), for a
    /// container's HEALTHCHECK; exit 1 otherwise.
    #[cfg(feature = "server")]
    Health(powderbed::server::HealthArgs),
    /// Run one job for the service, in a process of its own (the service starts it).
    #[cfg(feature = "server")]
    #[command(hide = true)]
    JobWorker,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Run(a)) => powderbed::cli::run(a),
        Some(Command::Validate(a)) => powderbed::cli::validate(a),
        Some(Command::Export(a)) => powderbed::cli::export(a),
        Some(Command::Study(a)) => powderbed::cli::study(a),
        Some(Command::Figures(a)) => powderbed::cli::figures(a),
        Some(Command::Bench(a)) => powderbed::cli::bench(a),
        #[cfg(feature = "server")]
        Some(Command::Serve(a)) => serve(a),
        #[cfg(feature = "server")]
        Some(Command::Health(a)) => powderbed::server::run_health(a),
        #[cfg(feature = "server")]
        Some(Command::JobWorker) => powderbed::server::job_worker_main(),
        #[cfg(feature = "server")]
        None => serve(powderbed::server::ServeArgs::default()),
        #[cfg(not(feature = "server"))]
        None => {
            eprintln!(
                "powderbed was built without the `server` feature: use `powderbed run JOB.json --out DIR`"
            );
            ExitCode::from(2)
        }
    }
}

#[cfg(feature = "server")]
fn serve(a: powderbed::server::ServeArgs) -> ExitCode {
    match powderbed::server::run_serve(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("powderbed: {e}");
            ExitCode::FAILURE
        }
    }
}
