//! The HTTP service (STUB; the service helper replaces this).

/// Flags of `powderbed serve`.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct ServeArgs {
    /// Configuration file (TOML).
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
}

/// Runs the service until SIGINT/SIGTERM.
pub fn run_serve(_args: ServeArgs) -> Result<(), Box<dyn std::error::Error>> {
    Err("the service is not built yet".into())
}
