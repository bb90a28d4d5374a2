//! The service's only door into the library: parse a job, run it, write its results.
//!
//! Every call the service makes into `spec`, `job`, `export` goes through here, so the rest
//! of the service never depends on how those modules spell things. A job runs through
//! [`crate::job::run_job`] and its files are written by [`crate::export::write_run_dir`],
//! exactly as `powderbed run JOB.json --out DIR` does, so the service's result files are the
//! CLI's bytes (plus `packing.json`, which the CLI does not write).

use crate::engine::Observer;
use crate::export::{ResultFile, write_atomic, write_packing_json, write_run_dir};
use crate::job::{JobError, JobOutput};
use crate::jobspec::{JobSpec, Limits, SpecError};
use serde_json::Value;
use std::path::Path;

/// Parses, validates and admits a job from its JSON bytes (`SpecError` converts into the
/// API's 400 or 422).
pub fn parse_job(bytes: &[u8], limits: &Limits) -> Result<JobSpec, SpecError> {
    crate::job::admit_job(bytes, limits)
}

/// The number of spheres the job will drop and whether that is an estimate (a layer-height
/// job, or a count larger than the height is expected to need): `JobSpec::planned_total`,
/// which the engine reports too, so a job's total never changes.
pub fn planned_total(spec: &JobSpec) -> (u64, bool) {
    spec.planned_total(None)
}

/// The job's estimated results on disk, bytes (`budget::Footprint::disk_bytes`, with the
/// figures the service can make of it).
pub fn disk_bytes(spec: &JobSpec) -> u64 {
    crate::budget::Footprint::of(spec, spec.drops.as_deref()).disk_bytes(true)
}

/// The preview of a job (`POST /processes/deposition/preview`): its problems, curves and
/// estimate; `Err` only for bytes that are not JSON.
pub fn preview(bytes: &[u8], limits: &Limits) -> Result<crate::preview::Preview, SpecError> {
    crate::preview::preview(bytes, limits)
}

/// JSON Schema of a job, for `/processes/deposition`.
pub fn job_schema() -> Value {
    crate::jobspec::job_json_schema()
}

/// Runs the job to its results (deposition on `threads` threads, analysis, summary), with
/// its own drops if any.
pub fn run(
    spec: &JobSpec,
    seed: u64,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<JobOutput, JobError> {
    crate::job::run_job_on(spec, seed, None, threads, observer)
}

/// Writes the run directory `dir`: `packing.json`, then `write_run_dir`'s files.
pub fn write_results(dir: &Path, out: &JobOutput) -> std::io::Result<()> {
    // `packing.json` first, so the summary, written last, counts it in `timings_s.write`.
    let started = std::time::Instant::now();
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join(ResultFile::PackingJson.name()), |w| {
        write_packing_json(&out.packing, w)
    })?;
    let mut summary = out.summary.clone();
    summary.timings_s.write = started.elapsed().as_secs_f64();
    write_run_dir(dir, &out.job, &out.packing, &out.analysis, &summary, out.layers.as_deref())
}
