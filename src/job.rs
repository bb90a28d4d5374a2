//! One job from specification to results: deposit, analyse, summarise. The CLI and the
//! service both run jobs through [`run_job`], so their outputs are the same bytes.

use crate::analysis::{Analysis, LayerRow, measure_layers, summarise_layers, try_analyse};
use crate::budget::Footprint;
use crate::engine::{EngineError, Observer, RunStats, deposit_on, spread_on};
use crate::export::Summary;
use crate::jobspec::{Drop, JobRequest, JobSpec, Limits, SpecError};
use crate::memory::OutOfMemory;
use crate::packing::Packing;
use std::time::Instant;

/// Everything a finished job produces.
#[derive(Clone, Debug)]
pub struct JobOutput {
    /// The job as given, with the seed it ran with (the run directory's `job.json`).
    pub job: JobRequest,
    /// The finished bed.
    pub packing: Packing,
    /// Its analysis (docs/model.md 5).
    pub analysis: Analysis,
    /// The figures of `summary.json`.
    pub summary: Summary,
    /// The engine's statistics (not part of the result).
    pub stats: RunStats,
    /// A spread job's layers, one row each (`layers.csv`, `layers.json`); `None` for a
    /// poured bed.
    pub layers: Option<Vec<LayerRow>>,
}

/// Reads a job from its JSON and admits it: valid (`JobSpec::from_json`), and within the
/// limits' memory and work (`budget::Footprint::check`). The command line and the service
/// (on submission, and again when a stored job starts) admit jobs through here alone.
pub fn admit_job(bytes: &[u8], limits: &Limits) -> Result<JobSpec, SpecError> {
    let spec = JobSpec::from_json(bytes, limits)?;
    Footprint::of(&spec, spec.drops.as_deref()).check(limits).map_err(SpecError::Invalid)?;
    Ok(spec)
}

/// Why a job did not produce its results.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JobError {
    /// The observer asked to stop.
    #[error("cancelled after {placed} spheres")]
    Cancelled {
        /// Spheres placed before the stop.
        placed: u64,
    },
    /// The machine refused an allocation the job needed.
    #[error(transparent)]
    OutOfMemory(#[from] OutOfMemory),
}

impl From<EngineError> for JobError {
    fn from(e: EngineError) -> Self {
        match e {
            EngineError::Cancelled { placed } => JobError::Cancelled { placed },
            EngineError::OutOfMemory(e) => JobError::OutOfMemory(e),
        }
    }
}

/// Runs `spec` with `seed` (and the explicit `drops`, if any; else the job's own) to its
/// results, on one thread.
pub fn run_job(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    observer: &mut dyn Observer,
) -> Result<JobOutput, JobError> {
    run_job_on(spec, seed, drops, 1, observer)
}

/// [`run_job`] with the deposition on `threads` threads (`engine::deposit_on`): the same
/// results, sooner.
pub fn run_job_on(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<JobOutput, JobError> {
    if let Some(sp) = spec.spread {
        return run_spread(spec, &sp, seed, threads, observer);
    }
    let start = Instant::now();
    let (packing, stats) = deposit_on(spec, seed, drops, threads, observer)?;
    let elapsed = start.elapsed().as_secs_f64();
    let analysed = Instant::now();
    let analysis = try_analyse(&packing, &spec.analysis)?;
    let summary = Summary::new(&analysis, seed, elapsed, analysed.elapsed().as_secs_f64());
    Ok(JobOutput { job: spec.to_request(seed), packing, analysis, summary, stats, layers: None })
}

/// A spread job (docs/model.md 7): the layers, each measured, and section 5's analysis of
/// the final bed from its substrate.
fn run_spread(
    spec: &JobSpec,
    sp: &crate::jobspec::Spread,
    seed: u64,
    threads: usize,
    observer: &mut dyn Observer,
) -> Result<JobOutput, JobError> {
    let start = Instant::now();
    let run = spread_on(spec, seed, threads, observer)?;
    let elapsed = start.elapsed().as_secs_f64();
    let analysed = Instant::now();
    let bed = (spec.lx_um, spec.ly_um, spec.boundary);
    let rows = measure_layers(&run.layers, sp, bed, spec.psd.d_max())?;
    let analysis = try_analyse(&run.packing, &spec.analysis)?;
    let mut summary = Summary::new(&analysis, seed, elapsed, analysed.elapsed().as_secs_f64());
    summary.substrate_um = Some(run.substrate_um);
    summary.spread = Some(summarise_layers(&rows, sp, run.capped));
    Ok(JobOutput {
        job: spec.to_request(seed),
        packing: run.packing,
        analysis,
        summary,
        stats: run.stats,
        layers: Some(rows),
    })
}
