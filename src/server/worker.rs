//! The worker pool: `workers` plain threads that each claim the oldest accepted job from the
//! store (the queue of every replica), run it, publish its results directory and record
//! the outcome under their claim. An idle worker waits on the [`Wakeup`] (rung by a
//! submission here, a requeue here, or shutdown) or [`CLAIM_POLL`], whichever comes first.
//!
//! A job runs in a child process of the same binary ([`Executor::Child`], see
//! `server::child`), supervised by its worker thread: whatever the job does to its process
//! (an allocation refused, an abort, a signal, a runaway loop past `max_job_seconds`), the
//! service only records why it ended. Tests that replace the engine with a stand-in run it
//! in the worker thread instead ([`Executor::InProcess`]), where a panic is caught. Store
//! calls from a worker use the runtime's `Handle::block_on` (legal from a non-runtime
//! thread).

use crate::engine::{Observer, Progress};
use crate::job::JobError;
use crate::job::JobOutput;
use crate::jobspec::{JobSpec, Limits};
use crate::server::child::protocol::Order;
use crate::server::child::supervise::{Ended, Stop, Supervision, run_in_child};
use crate::server::child::worker_main::panic_message;
use crate::server::disk::DiskGuard;
use crate::server::files::DataDir;
use crate::server::hub::{Hub, LiveJob, StopReason};
use crate::server::library;
use crate::server::model::{JobRecord, JobStatus, Snapshot, now};
use crate::server::retention::{self, Policy};
use crate::server::store::{Claim, JobStore};
use crate::server::wakeup::Wakeup;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::runtime::Handle;
use uuid::Uuid;

/// Runs one job (its spec, seed and deposition threads, `threads_per_job`) to its results in
/// the worker thread: tests wrap the library's `job::run_job_on` (slower, or panicking) to
/// exercise cancellation and failure paths.
pub type Runner = Arc<
    dyn Fn(&JobSpec, u64, usize, &mut dyn Observer) -> Result<JobOutput, JobError> + Send + Sync,
>;

/// The library's `job::run_job_on` as a [`Runner`].
pub fn engine_runner() -> Runner {
    Arc::new(library::run)
}

/// How a worker runs a job.
pub enum Executor {
    /// In a child process of `exe` (`powderbed job-worker`) with an address-space limit.
    Child { exe: PathBuf, address_space_bytes: u64 },
    /// In the worker thread, through a [`Runner`].
    InProcess(Runner),
}

/// Least interval between two published progress snapshots (bounds version churn).
const PUBLISH_EVERY: Duration = Duration::from_millis(100);
/// Added to a job's version when it is requeued (or dismissed from another replica), so the
/// versions (weak ETags, SSE ids) it shows afterwards never repeat ones it showed before:
/// progress is saved with every lease renewal (`lease::HEARTBEAT_EVERY`, 1 s), so about
/// 10 published versions can be missing from the store, far fewer than 100.
pub const VERSION_GAP: u64 = 100;
/// Longest an idle worker waits before it looks at the store again (jobs submitted to or
/// requeued by other replicas ring no bell here).
pub const CLAIM_POLL: Duration = Duration::from_secs(1);
/// Pause before retrying a failed store call from a worker, and how many retries.
const STORE_RETRY: Duration = Duration::from_secs(1);
const STORE_RETRIES: usize = 10;

/// What every worker (and the lease keeper and reaper) of this replica shares.
pub struct WorkerCtx {
    pub store: Arc<dyn JobStore>,
    pub hub: Arc<Hub>,
    pub wake: Wakeup,
    pub data: DataDir,
    /// This replica's name in the store.
    pub replica: String,
    /// How long a claim's lease lasts without renewal.
    pub lease: Duration,
    pub max_attempts: u32,
    pub limits: Limits,
    pub executor: Executor,
    /// Longest a job may run; `None`: no limit.
    pub max_job_time: Option<Duration>,
    /// Threads of each job's deposition in its process (`threads_per_job`, resolved).
    pub threads_per_job: usize,
    /// No job is claimed while the results volume is below `min_free_disk_mb`.
    pub disk: DiskGuard,
    /// What is removed after a job finishes (`retention_hours`, `max_results_mb`).
    pub retention: Policy,
    pub rt: Handle,
    /// Threads still running their loop.
    pub alive: AtomicUsize,
    /// Threads running a job now.
    pub busy: AtomicUsize,
}

/// The worker threads.
pub struct WorkerPool {
    handles: Vec<std::thread::JoinHandle<()>>,
}

impl WorkerPool {
    pub fn start(ctx: Arc<WorkerCtx>, n: usize) -> std::io::Result<Self> {
        let mut handles = Vec::with_capacity(n);
        for i in 0..n {
            let ctx = ctx.clone();
            ctx.alive.fetch_add(1, Ordering::SeqCst);
            handles.push(std::thread::Builder::new().name(format!("powderbed-worker-{i}")).spawn(
                move || {
                    struct Alive<'a>(&'a AtomicUsize);
                    impl Drop for Alive<'_> {
                        fn drop(&mut self) {
                            self.0.fetch_sub(1, Ordering::SeqCst);
                        }
                    }
                    let _alive = Alive(&ctx.alive);
                    work(&ctx);
                },
            )?);
        }
        Ok(Self { handles })
    }

    /// Waits for every thread to leave its loop (after the wakeup is closed).
    pub fn join(self) {
        for h in self.handles {
            let _ = h.join();
        }
    }
}

/// How a run ended, before it is recorded.
enum Outcome {
    Done,
    Stopped,
    TimedOut,
    Failed(String),
}

/// One worker's loop: claim, run, repeat, until the replica shuts down. While the results
/// volume is below its floor nothing is claimed: the queued jobs wait for space (looked at
/// again every [`CLAIM_POLL`]) rather than fail writing their results.
fn work(ctx: &WorkerCtx) {
    let mut short = false;
    while !ctx.wake.is_closed() {
        let seen = ctx.wake.generation();
        match ctx.disk.short() {
            Some(why) => {
                if !short {
                    tracing::warn!(reason = %why, "not claiming jobs until disk space is freed");
                }
                short = true;
                ctx.wake.wait(seen, CLAIM_POLL);
                continue;
            }
            None if short => {
                short = false;
                tracing::info!("disk space freed; claiming jobs again");
            }
            None => {}
        }
        let token = Uuid::now_v7();
        let claim = Claim { replica: ctx.replica.clone(), token, lease: ctx.lease, at: now() };
        match ctx.rt.block_on(ctx.store.claim_next(claim)) {
            Ok(Some(rec)) => {
                ctx.busy.fetch_add(1, Ordering::SeqCst);
                run_claimed(ctx, rec, token);
                ctx.busy.fetch_sub(1, Ordering::SeqCst);
            }
            Ok(None) => {
                ctx.wake.wait(seen, CLAIM_POLL);
            }
            Err(e) => {
                // The jobs stay accepted in the store; try again after a pause.
                tracing::error!(error = %e, "could not claim a job; retrying in 1 s");
                ctx.wake.wait(ctx.wake.generation(), STORE_RETRY);
            }
        }
    }
}

fn run_claimed(ctx: &WorkerCtx, rec: JobRecord, token: Uuid) {
    let id = rec.id;
    metrics::counter!("powderbed_job_attempts_total").increment(1);
    let live = ctx.hub.start(Snapshot::of(rec.clone()), token);
    if ctx.wake.is_closed() {
        // Claimed as the replica began to shut down: hand it straight back.
        live.request_stop(StopReason::Shutdown);
    }
    tracing::info!(job = %id, seed = rec.seed, attempt = rec.attempts, replica = %ctx.replica, "job started");
    let started = Instant::now();
    let mut obs = JobObserver {
        live: &live,
        rec: rec.clone(),
        started,
        last_publish: started,
        mean_height_um: None,
        deadline: ctx.max_job_time.map(|t| started + t),
    };
    let outcome = match catch_unwind(AssertUnwindSafe(|| execute(ctx, &rec, token, &mut obs))) {
        Ok(o) => o,
        Err(panic) => Outcome::Failed(format!(
            "internal error: the engine panicked: {}",
            panic_message(&panic)
        )),
    };
    let mut fin = obs.rec;
    let t = now();
    fin.updated = t;
    fin.finished = Some(t);
    fin.version += 1;
    match outcome {
        Outcome::Done => {
            fin.status = JobStatus::Successful;
            fin.message = Some(format!("placed {} spheres", fin.placed));
            // What the quota counts (`max_results_mb`).
            fin.results_bytes = crate::server::disk::dir_bytes(&ctx.data.job_dir(id)).ok();
        }
        Outcome::TimedOut | Outcome::Failed(_) => {
            let msg = match outcome {
                Outcome::Failed(m) => m,
                _ => format!(
                    "the job ran longer than max_job_seconds ({} s) and was stopped after {} \
                     spheres; its partial results were removed",
                    ctx.max_job_time.map_or(0, |t| t.as_secs()),
                    fin.placed
                ),
            };
            tracing::warn!(job = %id, error = %msg, "job failed");
            let _ = ctx.data.remove_partial(id, token);
            fin.status = JobStatus::Failed;
            fin.message = Some(msg);
        }
        Outcome::Stopped => {
            let _ = ctx.data.remove_partial(id, token);
            match live.stop_reason() {
                StopReason::Shutdown => {
                    // Back to the queue at once, for any replica: the engine is
                    // deterministic, the rerun ends the same.
                    match ctx.rt.block_on(ctx.store.requeue(id, token, VERSION_GAP)) {
                        Ok(true) => {
                            metrics::counter!("powderbed_jobs_requeued_total", "reason" => "shutdown")
                                .increment(1);
                            tracing::info!(job = %id, "job interrupted by shutdown, requeued");
                        }
                        Ok(false) => {}
                        Err(e) => tracing::error!(job = %id, error = %e,
                            "could not requeue job; it reruns once its lease expires"),
                    }
                }
                // Dismissed: the DELETE handler recorded it. Lost: another attempt owns it.
                StopReason::Dismissed | StopReason::Lost | StopReason::None => {}
            }
            ctx.hub.remove_entry(id, &live);
            return;
        }
    }
    // The results are on disk: keep trying to record that for a while before giving up
    // (then the store still says running, and the job reruns once its lease expires).
    let mut quota = false;
    let mut recorded = ctx.rt.block_on(ctx.store.finish(fin.clone(), token));
    for _ in 0..STORE_RETRIES {
        if recorded.is_ok() {
            break;
        }
        std::thread::sleep(STORE_RETRY);
        recorded = ctx.rt.block_on(ctx.store.finish(fin.clone(), token));
    }
    match recorded {
        Ok(true) => {
            tracing::info!(job = %id, status = fin.status.as_str(), elapsed_s = started.elapsed().as_secs_f64(), "job finished");
            metrics::counter!("powderbed_jobs_finished_total", "status" => fin.status.as_str())
                .increment(1);
            live.tx.send_replace(Snapshot {
                mean_height_um: obs.mean_height_um,
                ..Snapshot::of(fin.clone())
            });
            // Once it is no longer served from the hub (the quota may take this very job).
            quota = fin.status == JobStatus::Successful;
        }
        Ok(false) => {
            // The claim no longer holds. Dismissed while it ran: its results must not
            // appear. Taken by another attempt (this one's lease expired): the files it
            // publishes are the same bytes; leave them.
            match ctx.rt.block_on(ctx.store.get(id)) {
                Ok(Some(r)) if r.status != JobStatus::Dismissed => {
                    tracing::warn!(job = %id, now = r.status.as_str(),
                        "finished a job whose claim was lost; another attempt owns it");
                }
                _ => {
                    let _ = ctx.data.remove(id);
                }
            }
        }
        Err(e) => tracing::error!(job = %id, error = %e, "could not record job outcome"),
    }
    ctx.hub.remove_entry(id, &live);
    if quota
        && let Err(e) =
            ctx.rt.block_on(retention::enforce(ctx.store.as_ref(), &ctx.data, &ctx.retention))
    {
        tracing::warn!(job = %id, error = %e, "could not apply the retention policy");
    }
}

fn execute(ctx: &WorkerCtx, rec: &JobRecord, token: Uuid, obs: &mut JobObserver<'_>) -> Outcome {
    let bytes = match ctx.rt.block_on(ctx.store.get_spec(rec.id)) {
        Ok(Some(s)) => s,
        Ok(None) => return Outcome::Stopped,
        Err(e) => return Outcome::Failed(format!("could not read the job: {e}")),
    };
    // Admitted again: the limits may have changed since it was accepted.
    let spec = match library::parse_job(&bytes, &ctx.limits) {
        Ok(s) => s,
        Err(e) => return Outcome::Failed(format!("the stored job is no longer valid: {e}")),
    };
    let dir = match ctx.data.fresh_partial(rec.id, token) {
        Ok(d) => d,
        Err(e) => return Outcome::Failed(format!("could not write the results: {e}")),
    };
    let ran = match &ctx.executor {
        Executor::Child { exe, address_space_bytes } => {
            let order = Order {
                job: String::from_utf8_lossy(&bytes).into_owned(),
                seed: rec.seed,
                out_dir: dir,
                address_space_bytes: *address_space_bytes,
                max_particles: ctx.limits.max_particles,
                threads: ctx.threads_per_job,
            };
            let live = obs.live;
            let stop =
                || if live.stop_reason() == StopReason::None { Stop::No } else { Stop::Requested };
            let deadline = obs.deadline;
            let job = rec.id.to_string();
            let sup = Supervision { exe, observer: obs, stop: &stop, deadline, job };
            run_in_child(&order, sup)
        }
        Executor::InProcess(runner) => match runner(&spec, rec.seed, ctx.threads_per_job, obs) {
            Ok(out) => match library::write_results(&dir, &out) {
                Ok(()) => Ended::Done { placed: out.packing.spheres.len() as u64 },
                Err(e) => Ended::Failed(format!("could not write the results: {e}")),
            },
            Err(JobError::Cancelled { .. }) if obs.past_deadline() => Ended::TimedOut,
            Err(JobError::Cancelled { .. }) => Ended::Stopped,
            Err(JobError::OutOfMemory(e)) => Ended::Failed(format!("the job ran {e}")),
        },
    };
    match ran {
        Ended::Done { placed } => {
            obs.rec.placed = placed;
            // A claim lost while the job ran (seen by the lease keeper) must not publish over
            // the files of the attempt that owns the job now.
            if matches!(obs.live.stop_reason(), StopReason::Lost | StopReason::Dismissed) {
                return Outcome::Stopped;
            }
            match ctx.data.publish(rec.id, token) {
                Ok(()) => Outcome::Done,
                Err(e) => Outcome::Failed(format!("could not write the results: {e}")),
            }
        }
        Ended::Stopped => Outcome::Stopped,
        Ended::TimedOut => Outcome::TimedOut,
        Ended::Failed(m) => Outcome::Failed(m),
    }
}

/// Carries progress from the engine to the hub (the lease keeper saves it to the store).
struct JobObserver<'a> {
    live: &'a LiveJob,
    rec: JobRecord,
    started: Instant,
    last_publish: Instant,
    mean_height_um: Option<f64>,
    /// When the job must stop (`max_job_seconds`).
    deadline: Option<Instant>,
}

impl JobObserver<'_> {
    fn past_deadline(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

impl Observer for JobObserver<'_> {
    fn on_progress(&mut self, p: &Progress) {
        metrics::counter!("powderbed_spheres_placed_total")
            .increment(p.placed.saturating_sub(self.rec.placed));
        // The total stays the one recorded at submission (`JobSpec::planned_total`, which
        // the engine reports too).
        self.rec.placed = p.placed;
        self.mean_height_um = Some(p.mean_height_um);
        let t = Instant::now();
        if t - self.last_publish < PUBLISH_EVERY {
            return;
        }
        self.last_publish = t;
        self.rec.version += 1;
        self.rec.updated = now();
        let secs = (t - self.started).as_secs_f64();
        self.live.tx.send_replace(Snapshot {
            rec: self.rec.clone(),
            mean_height_um: self.mean_height_um,
            spheres_per_s: (secs > 0.0).then(|| p.placed as f64 / secs),
        });
    }

    fn is_cancelled(&self) -> bool {
        self.live.stop_reason() != StopReason::None || self.past_deadline()
    }
}
