//! `powderbed study STUDY.json --out DIR [--threads N]`: runs a study (`crate::study`,
//! `docs/studies.md`) on this machine, its jobs at once on `N` threads (default: every
//! core), each job single-threaded (a job's results do not depend on its threads).
//!
//! Writes `DIR/study.csv` and `DIR/study.json` (the table: the same rows; the JSON also
//! holds the resolved request, its seeds written in), `DIR/fit.json` for a fit,
//! `DIR/figures/study.svg` and `.png`, and each job's run directory as `powderbed run`
//! writes it, under `DIR/jobs/pNNN-seedS/`. Run again on the same `DIR`, it reuses every
//! run directory whose `job.json` is the job it would run and whose `summary.json` reads
//! back, so an interrupted study resumes where it stopped.
//!
//! Exit status: 0 on success; 2 for a bad study (every problem on stderr, one per line as
//! `/pointer: sentence`, as `powderbed run` prints a job's), or a bad option; 1 when a job
//! fails or a file cannot be written.

use crate::engine::NoObserver;
use crate::export::{Summary, write_run_dir};
use crate::job::{admit_job, run_job};
use crate::jobspec::{JobRequest, Limits};
use crate::rng::fresh_seed;
use crate::study::{Measured, PointJob, Results, Step, Study, StudyLimits, next_step};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `powderbed study STUDY.json --out DIR`.
#[derive(Clone, Debug, clap::Args)]
pub struct StudyArgs {
    /// The study (JSON): `{"base": JOB, "vary": [...], "seeds": k}` or `{"base": JOB,
    /// "fit": {...}}`.
    pub study: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, default_value = "study")]
    pub out: PathBuf,
    /// Jobs run at once (default: every core); each runs on one thread.
    #[arg(long, value_name = "N")]
    pub threads: Option<std::num::NonZeroUsize>,
    /// Largest number of spheres one job may need.
    #[arg(long, default_value_t = Limits::default().max_particles)]
    pub max_particles: u64,
    /// Largest estimated peak memory of one job, megabytes (10^6 bytes); default: three
    /// quarters of the machine's memory shared by the jobs that run at once.
    #[arg(long, value_name = "MB")]
    pub max_memory_mb: Option<u64>,
    /// Most jobs the study may run.
    #[arg(long, default_value_t = crate::study::DEFAULT_MAX_STUDY_JOBS)]
    pub max_study_jobs: u64,
}

impl StudyArgs {
    /// The limits the study and its jobs are admitted against, for `threads` jobs at once.
    pub fn limits(&self, threads: usize) -> StudyLimits {
        let mut job = Limits::from_flags(self.max_particles, self.max_memory_mb, false);
        if self.max_memory_mb.is_none() {
            job.max_memory_bytes = crate::memory::default_job_memory_bytes(threads);
        }
        StudyLimits { job, max_study_jobs: self.max_study_jobs }
    }
}

fn fail(code: u8, msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("powderbed study: {msg}");
    ExitCode::from(code)
}

/// The measures of a run directory left by an earlier run of the same study, if it holds
/// exactly `job`'s results.
fn reuse(dir: &Path, want: &JobRequest, study: &Study) -> Option<Measured> {
    let read = |f: &str| std::fs::read(dir.join(f)).ok();
    let had: JobRequest = serde_json::from_slice(&read("job.json")?).ok()?;
    if &had != want {
        return None;
    }
    let summary: Summary = serde_json::from_slice(&read("summary.json")?).ok()?;
    Some(Measured::of(&summary, &study.measures))
}

/// Runs one job into `jobs/NAME` and returns its measures.
fn run_one(
    jobs: &Path,
    job: &PointJob,
    study: &Study,
    limits: &Limits,
) -> Result<Measured, String> {
    let bytes = serde_json::to_vec(&job.job).map_err(|e| e.to_string())?;
    let spec = admit_job(&bytes, limits).map_err(|e| format!("{}:\n{e}", job.name))?;
    let dir = jobs.join(&job.name);
    let want = spec.to_request(job.seed);
    if let Some(m) = reuse(&dir, &want, study) {
        return Ok(m);
    }
    let out = run_job(&spec, job.seed, None, &mut NoObserver)
        .map_err(|e| format!("{}: {e}", job.name))?;
    write_run_dir(&dir, &out.job, &out.packing, &out.analysis, &out.summary, out.layers.as_deref())
        .map_err(|e| format!("cannot write {}: {e}", dir.display()))?;
    Ok(Measured::of(&out.summary, &study.measures))
}

/// Runs `batch` on `threads` threads; the first failure, if any.
fn run_batch(
    jobs: &Path,
    batch: &[PointJob],
    study: &Study,
    limits: &Limits,
    threads: usize,
    bar: &Option<ProgressBar>,
    results: &mut Results,
) -> Result<(), String> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, Result<Measured, String>)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.min(batch.len()).max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = batch.get(i) else { break };
                    let r = run_one(jobs, job, study, limits);
                    let failed = r.is_err();
                    if let Ok(mut d) = done.lock() {
                        d.push((i, r));
                    }
                    if let Some(b) = bar {
                        b.inc(1);
                        b.set_message(job.name.clone());
                    }
                    if failed {
                        // Let the other threads finish their jobs, but start no more.
                        next.store(batch.len(), Ordering::Relaxed);
                    }
                }
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_default();
    done.sort_by_key(|(i, _)| *i);
    for (i, r) in done {
        results.insert(batch[i].key, r?);
    }
    Ok(())
}

/// Runs the command; see the module doc for exit statuses.
pub fn study(a: StudyArgs) -> ExitCode {
    let threads = super::run::threads_or_all(a.threads);
    let limits = a.limits(threads);
    let bytes = match std::fs::read(&a.study) {
        Ok(b) => b,
        Err(e) => return fail(2, format_args!("cannot read {}: {e}", a.study.display())),
    };
    let study = match Study::from_json(&bytes, &limits, fresh_seed) {
        Ok(s) => s,
        Err(e) => return fail(2, format_args!("{}:\n{e}", a.study.display())),
    };
    let jobs = a.out.join("jobs");
    if let Err(e) = std::fs::create_dir_all(&jobs) {
        return fail(1, format_args!("cannot create {}: {e}", jobs.display()));
    }
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} jobs {msg} (eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    });
    let mut results = Results::new();
    let started = std::time::Instant::now();
    let (table, fit) = loop {
        match next_step(&study, &results) {
            Step::Run(batch) => {
                if let Some(b) = &bar {
                    b.inc_length(batch.len() as u64);
                }
                if let Err(e) =
                    run_batch(&jobs, &batch, &study, &limits.job, threads, &bar, &mut results)
                {
                    return fail(1, e);
                }
            }
            Step::Done { table, fit } => break (table, fit),
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Err(e) = crate::study::write_results(&a.out, &study, &table, fit.as_ref()) {
        return fail(1, e);
    }
    eprintln!(
        "{} points, {} jobs in {:.1} s -> {}",
        table.rows.len(),
        results.len(),
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    if let Some(f) = &fit {
        let g = |v: Option<f64>| v.map_or("n/a".to_string(), |x| crate::math::Brief(x).to_string());
        eprintln!(
            "fit {} = {} ({}): {} = {} +- {} (target {} +- {}), span {}",
            f.field,
            g(f.value),
            if f.reached { "reached" } else { "not reached" },
            f.measure,
            g(f.achieved_mean),
            g(f.achieved_std),
            crate::math::Brief(f.target),
            crate::math::Brief(f.tolerance),
            f.span.map_or("n/a".to_string(), |[l, h]| format!("[{}, {}]", g(Some(l)), g(Some(h)))),
        );
    }
    ExitCode::SUCCESS
}
