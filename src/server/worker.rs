//! The worker pool: `workers` plain threads that pop job ids from the [`JobQueue`], run each
//! job, publish its results directory and record the outcome.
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
use crate::server::child::protocol::Order;
use crate::server::child::supervise::{Ended, Stop, Supervision, run_in_child};
use crate::server::child::worker_main::panic_message;
use crate::server::files::DataDir;
use crate::server::hub::{Hub, LiveJob, StopReason};
use crate::server::library;
use crate::server::model::{JobRecord, JobStatus, Snapshot, now};
use crate::server::queue::JobQueue;
use crate::server::store::JobStore;
use crate::spec::{JobSpec, Limits};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::runtime::Handle;
use uuid::Uuid;

/// Runs one job to its results in the worker thread: tests wrap the library's
/// `job::run_job` (slower, or panicking) to exercise cancellation and failure paths.
pub type Runner =
    Arc<dyn Fn(&JobSpec, u64, &mut dyn Observer) -> Result<JobOutput, JobError> + Send + Sync>;

/// The library's `job::run_job` as a [`Runner`].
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
/// Least interval between two progress writes to the store.
const SAVE_EVERY: Duration = Duration::from_secs(2);
/// Added to a job's version when it is requeued, so the versions (weak ETags, SSE ids) it
/// shows after a restart never repeat ones it showed before: at most
/// `SAVE_EVERY / PUBLISH_EVERY` = 20 published versions can be missing from the store.
pub const VERSION_GAP: u64 = 100;
/// Pause before retrying a failed store call from a worker, and how many retries.
const STORE_RETRY: Duration = Duration::from_secs(1);
const STORE_RETRIES: usize = 10;

/// What every worker shares.
pub struct WorkerCtx {
    pub store: Arc<dyn JobStore>,
    pub hub: Arc<Hub>,
    pub queue: Arc<JobQueue>,
    pub data: DataDir,
    pub limits: Limits,
    pub executor: Executor,
    /// Longest a job may run; `None`: no limit.
    pub max_job_time: Option<Duration>,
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
                    while let Some(id) = ctx.queue.pop() {
                        ctx.busy.fetch_add(1, Ordering::SeqCst);
                        run_job(&ctx, id);
                        ctx.busy.fetch_sub(1, Ordering::SeqCst);
                    }
                },
            )?);
        }
        Ok(Self { handles })
    }

    /// Waits for every thread to leave its loop (after the queue is closed).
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

fn run_job(ctx: &WorkerCtx, id: Uuid) {
    let Some(live) = ctx.hub.get(id) else { return };
    if live.stop_reason() != StopReason::None {
        return;
    }
    let rec = match ctx.rt.block_on(ctx.store.claim(id, now())) {
        Ok(Some(r)) => r,
        Ok(None) => {
            // Dismissed between the pop and the claim.
            ctx.hub.remove(id);
            return;
        }
        Err(e) => {
            // The job stays accepted in the store; try again after a pause (it also reruns
            // after a restart).
            tracing::error!(job = %id, error = %e, "could not claim job; retrying in 1 s");
            std::thread::sleep(STORE_RETRY);
            ctx.queue.push_recovered(id);
            return;
        }
    };
    live.tx.send_replace(Snapshot::of(rec.clone()));
    tracing::info!(job = %id, seed = rec.seed, "job started");
    let started = Instant::now();
    let mut obs = JobObserver {
        ctx,
        live: &live,
        rec: rec.clone(),
        started,
        last_publish: started,
        last_save: started,
        mean_height_um: None,
        deadline: ctx.max_job_time.map(|t| started + t),
    };
    let outcome = match catch_unwind(AssertUnwindSafe(|| execute(ctx, &rec, &mut obs))) {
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
            fin.total = fin.total.max(fin.placed);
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
            let _ = ctx.data.remove(id);
            fin.status = JobStatus::Failed;
            fin.message = Some(msg);
        }
        Outcome::Stopped => {
            let _ = ctx.data.remove(id);
            if live.stop_reason() == StopReason::Shutdown {
                // Back to the queue: the engine is deterministic, the rerun ends the same.
                if let Err(e) = ctx.rt.block_on(ctx.store.requeue(id, VERSION_GAP)) {
                    tracing::error!(job = %id, error = %e, "could not requeue job");
                }
                tracing::info!(job = %id, "job interrupted by shutdown, requeued");
            }
            // Dismissed: the DELETE handler already recorded and announced it.
            ctx.hub.remove(id);
            return;
        }
    }
    // The results are on disk: keep trying to record that for a while before giving up
    // (then the store still says running, and the job reruns after a restart).
    let mut recorded = ctx.rt.block_on(ctx.store.finish(fin.clone()));
    for _ in 0..STORE_RETRIES {
        if recorded.is_ok() {
            break;
        }
        std::thread::sleep(STORE_RETRY);
        recorded = ctx.rt.block_on(ctx.store.finish(fin.clone()));
    }
    match recorded {
        Ok(true) => {
            tracing::info!(job = %id, status = fin.status.as_str(), elapsed_s = started.elapsed().as_secs_f64(), "job finished");
            metrics::counter!("powderbed_jobs_finished_total", "status" => fin.status.as_str())
                .increment(1);
            live.tx
                .send_replace(Snapshot { mean_height_um: obs.mean_height_um, ..Snapshot::of(fin) });
        }
        Ok(false) => {
            // Dismissed while it ran: its results must not appear.
            let _ = ctx.data.remove(id);
        }
        Err(e) => tracing::error!(job = %id, error = %e, "could not record job outcome"),
    }
    ctx.hub.remove(id);
}

fn execute(ctx: &WorkerCtx, rec: &JobRecord, obs: &mut JobObserver<'_>) -> Outcome {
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
    let dir = match ctx.data.fresh_partial(rec.id) {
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
            };
            let live = obs.live;
            let stop =
                || if live.stop_reason() == StopReason::None { Stop::No } else { Stop::Requested };
            let deadline = obs.deadline;
            let job = rec.id.to_string();
            let sup = Supervision { exe, observer: obs, stop: &stop, deadline, job };
            run_in_child(&order, sup)
        }
        Executor::InProcess(runner) => match runner(&spec, rec.seed, obs) {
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
            match ctx.data.publish(rec.id) {
                Ok(()) => Outcome::Done,
                Err(e) => Outcome::Failed(format!("could not write the results: {e}")),
            }
        }
        Ended::Stopped => Outcome::Stopped,
        Ended::TimedOut => Outcome::TimedOut,
        Ended::Failed(m) => Outcome::Failed(m),
    }
}

/// Carries progress from the engine to the hub (and, now and then, the store).
struct JobObserver<'a> {
    ctx: &'a WorkerCtx,
    live: &'a LiveJob,
    rec: JobRecord,
    started: Instant,
    last_publish: Instant,
    last_save: Instant,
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
        self.rec.placed = p.placed;
        self.rec.total = p.total;
        self.rec.total_is_estimate = p.total_is_estimate;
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
        if t - self.last_save >= SAVE_EVERY {
            self.last_save = t;
            if let Err(e) = self.ctx.rt.block_on(self.ctx.store.save_progress(self.rec.clone())) {
                tracing::warn!(job = %self.rec.id, error = %e, "could not save progress");
            }
        }
    }

    fn is_cancelled(&self) -> bool {
        self.live.stop_reason() != StopReason::None || self.past_deadline()
    }
}
