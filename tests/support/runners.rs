//! Stand-ins for the engine that make timing-dependent paths deterministic: each wraps the
//! real `job::run_job_on`, so a job that gets through still produces the real results (on the
//! service's `threads_per_job`).

use powderbed::engine::{Observer, Progress};
use powderbed::job::JobError;
use powderbed::server::Runner;
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// A gate: jobs report progress and wait (cancellably) until the test opens it.
#[derive(Clone, Default)]
pub struct Gate(Arc<(Mutex<bool>, Condvar)>);

impl Gate {
    pub fn open(&self) {
        *self.0.0.lock().unwrap() = true;
        self.0.1.notify_all();
    }

    fn is_open(&self) -> bool {
        *self.0.0.lock().unwrap()
    }

    /// A runner that, before running the real job, reports progress every 10 ms (placed
    /// counting up to `total - 1`) until the gate opens, stopping if cancelled.
    pub fn runner(&self) -> Runner {
        let gate = self.clone();
        Arc::new(move |spec, seed, threads, obs: &mut dyn Observer| {
            let total = spec.particles.unwrap_or(1000).max(2);
            let mut placed = 0;
            while !gate.is_open() {
                if obs.is_cancelled() {
                    return Err(JobError::Cancelled { placed });
                }
                placed = (placed + 1).min(total - 1);
                obs.on_progress(&Progress {
                    placed,
                    total,
                    total_is_estimate: false,
                    mean_height_um: placed as f64 * 1e-3,
                });
                let g = gate.0.0.lock().unwrap();
                let _ = gate.0.1.wait_timeout(g, Duration::from_millis(10)).unwrap();
            }
            powderbed::job::run_job_on(spec, seed, None, threads, obs)
        })
    }
}

/// A runner whose jobs take about `steps * 10 ms`, reporting progress at every step.
pub fn slow(steps: u64) -> Runner {
    Arc::new(move |spec, seed, threads, obs: &mut dyn Observer| {
        for placed in 0..steps {
            if obs.is_cancelled() {
                return Err(JobError::Cancelled { placed });
            }
            obs.on_progress(&Progress {
                placed,
                total: steps,
                total_is_estimate: false,
                mean_height_um: placed as f64,
            });
            std::thread::sleep(Duration::from_millis(10));
        }
        powderbed::job::run_job_on(spec, seed, None, threads, obs)
    })
}

/// A runner that panics on jobs whose seed is 666 and runs the others.
pub fn panics_on_666() -> Runner {
    Arc::new(|spec, seed, threads, obs: &mut dyn Observer| {
        if seed == 666 {
            panic!("the test asked for a panic");
        }
        powderbed::job::run_job_on(spec, seed, None, threads, obs)
    })
}

/// A runner that records the deposition threads it is given (the last job's) in `seen`.
pub fn recording_threads(seen: Arc<std::sync::atomic::AtomicUsize>) -> Runner {
    Arc::new(move |spec, seed, threads, obs: &mut dyn Observer| {
        seen.store(threads, std::sync::atomic::Ordering::SeqCst);
        powderbed::job::run_job_on(spec, seed, None, threads, obs)
    })
}
