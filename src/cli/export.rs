//! `powderbed export DIR --format vtp,lammps,xyz`: writes the packing of a finished run
//! directory in other formats (`packing.vtp`, `packing.dump`, `packing.xyz`; also `csv` and
//! `json`) beside its other files, from `packing.csv`, without rerunning the job.
//!
//! Exit status: 0 on success, 2 for an unknown format or a directory that is not a run
//! directory, 1 when a file cannot be written.

use crate::export::{ResultFile, write_packing_file};
use std::path::PathBuf;
use std::process::ExitCode;

/// A packing format by its name (`csv`, `json`, `vtp`, `lammps`, `xyz`, `f32`).
pub fn parse_format(s: &str) -> Result<ResultFile, String> {
    ResultFile::packing_format(s).ok_or_else(|| {
        format!("unknown format `{s}`; formats: {}", ResultFile::packing_format_names())
    })
}

/// `powderbed export DIR --format ...`.
#[derive(Clone, Debug, clap::Args)]
pub struct ExportArgs {
    /// A run directory (written by `powderbed run` or the service).
    pub dir: PathBuf,
    /// Formats to write (comma-separated): csv, json, vtp, lammps, xyz, f32.
    #[arg(long, value_delimiter = ',', value_parser = parse_format, required = true)]
    pub format: Vec<ResultFile>,
}

/// Runs the command; see the module doc for exit statuses.
pub fn export(a: ExportArgs) -> ExitCode {
    let run = match super::figures::load(&a.dir) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("powderbed export: {e}");
            return ExitCode::from(2);
        }
    };
    for f in &a.format {
        if let Err(e) = write_packing_file(&a.dir, *f, &run.packing) {
            eprintln!("powderbed export: cannot write {}: {e}", a.dir.join(f.name()).display());
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
