//! `powderbed validate JOB.json [--max-particles N] [--max-memory-mb MB]`: checks a job as
//! the service admits it (`job::admit_job`: its shape, its values, its estimate against the
//! limits, which default to the service's: `max_particles` 5,000,000, three quarters of the
//! machine's memory, the figures counted) without running it.
//!
//! Exit 0 with the estimate on stdout (spheres, peak memory, results on disk with and
//! without the formats and figures made on request, run time at
//! [`REFERENCE_SPHERES_PER_S`]); exit 2 with every problem on stderr, one per line as
//! `/pointer: sentence`, as `powderbed run` prints them.

use crate::budget::Footprint;
use crate::job::admit_job;
use crate::jobspec::Limits;
use crate::memory::human_bytes;
use crate::preview::REFERENCE_SPHERES_PER_S;
use std::path::PathBuf;
use std::process::ExitCode;

/// `powderbed validate JOB.json`.
#[derive(Clone, Debug, clap::Args)]
pub struct ValidateArgs {
    /// The job specification (JSON).
    pub job: PathBuf,
    /// Largest number of spheres a job may need.
    #[arg(long, default_value_t = Limits::default().max_particles)]
    pub max_particles: u64,
    /// Largest estimated peak memory of the job and of its figures, megabytes (10^6 bytes);
    /// default: three quarters of the machine's memory.
    #[arg(long, value_name = "MB")]
    pub max_memory_mb: Option<u64>,
}

impl ValidateArgs {
    /// The limits the job is checked against: the service's, with these flags.
    pub fn limits(&self) -> Limits {
        Limits::from_flags(self.max_particles, self.max_memory_mb, true)
    }
}

/// Runs the command; see the module doc for exit statuses.
pub fn validate(a: ValidateArgs) -> ExitCode {
    let limits = a.limits();
    let bytes = match std::fs::read(&a.job) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("powderbed validate: cannot read {}: {e}", a.job.display());
            return ExitCode::from(2);
        }
    };
    let spec = match admit_job(&bytes, &limits) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("powderbed validate: {}:\n{e}", a.job.display());
            return ExitCode::from(2);
        }
    };
    let fp = Footprint::of(&spec, spec.drops.as_deref());
    let (spheres, estimated) = spec.planned_total(None);
    let about = if estimated { "about " } else { "" };
    let seconds = fp.work_spheres() / REFERENCE_SPHERES_PER_S;
    println!("{}: valid", a.job.display());
    println!("spheres: {about}{spheres}");
    println!(
        "peak memory: at most {} (the limit is {})",
        human_bytes(fp.peak_bytes(limits.figures)),
        human_bytes(limits.max_memory_bytes)
    );
    println!(
        "disk: at most {} of results, {} with every format and figure",
        human_bytes(fp.disk_bytes(false)),
        human_bytes(fp.disk_bytes(true))
    );
    println!("run time: about {seconds:.1} s (at {REFERENCE_SPHERES_PER_S} spheres/s)");
    ExitCode::SUCCESS
}
