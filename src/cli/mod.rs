//! The `run` and `bench` commands (WIP).
use std::process::ExitCode;

/// `powderbed run JOB.json --out DIR`.
#[derive(Clone, Debug, clap::Args)]
pub struct RunArgs {
    /// The job specification (JSON).
    pub job: std::path::PathBuf,
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: std::path::PathBuf,
    /// Explicit drops (CSV `diameter_um,x_um,y_um`) instead of sampling.
    #[arg(long)]
    pub drops: Option<std::path::PathBuf>,
}

/// `powderbed bench`.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchArgs {}

pub fn run(_a: RunArgs) -> ExitCode {
    ExitCode::from(2)
}
pub fn bench(_a: BenchArgs) -> ExitCode {
    ExitCode::from(2)
}
