//! One job from specification to results: deposit, analyse, summarise. The CLI and the
//! service both run jobs through [`run_job`], so their outputs are the same bytes.

use crate::analysis::{Analysis, analyse};
use crate::engine::{EngineError, Observer, RunStats, deposit_with_stats};
use crate::export::Summary;
use crate::packing::Packing;
use crate::spec::{Drop, JobRequest, JobSpec};
use std::time::Instant;

/// Everything a finished job produces.
#[derive(Clone, Debug)]
pub struct JobOutput {
    /// The job as given, with the seed it ran with (the run directory's `job.json`).
    pub job: JobRequest,
    pub packing: Packing,
    pub analysis: Analysis,
    pub summary: Summary,
    pub stats: RunStats,
}

/// Runs `spec` with `seed` (and the explicit `drops`, if any) to its results.
pub fn run_job(
    spec: &JobSpec,
    seed: u64,
    drops: Option<&[Drop]>,
    observer: &mut dyn Observer,
) -> Result<JobOutput, EngineError> {
    let start = Instant::now();
    let (packing, stats) = deposit_with_stats(spec, seed, drops, observer)?;
    let elapsed = start.elapsed().as_secs_f64();
    let analysis = analyse(&packing, &spec.analysis);
    let summary = Summary::new(&analysis, seed, elapsed);
    Ok(JobOutput { job: spec.to_request(seed), packing, analysis, summary, stats })
}
