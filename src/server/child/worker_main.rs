//! `powderbed job-worker`: one job in a process of its own (see the module `child`). Not for
//! people: the service starts it and speaks [`super::protocol`] with it.

use super::protocol::{CANCEL, EXIT_BAD_ORDER, EXIT_ORPHANED, Order, Report};
use crate::engine::{Observer, Progress};
use crate::job::{JobError, run_job_on};
use crate::jobspec::{JobSpec, Limits};
use crate::server::library;
use std::io::{BufRead, Write};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Reports progress on stdout and reads the cancel flag the stdin thread sets.
struct PipeObserver {
    cancel: Arc<AtomicBool>,
}

fn send(r: &Report) {
    let mut out = std::io::stdout().lock();
    // If the service is gone, stdout is closed too and the stdin thread ends the process.
    let _ = serde_json::to_writer(&mut out, r);
    let _ = out.write_all(b"\n");
    let _ = out.flush();
}

impl Observer for PipeObserver {
    fn on_progress(&mut self, p: &Progress) {
        send(&Report::Progress {
            placed: p.placed,
            total: p.total,
            total_is_estimate: p.total_is_estimate,
            mean_height_um: p.mean_height_um,
        });
    }
    fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Limits the address space of this process to `bytes`, so that an allocation beyond it
/// fails (a `try_reserve` error, or an abort) in this process alone, before the machine
/// runs short. Never above the hard limit it inherited (only root may raise that; the
/// service already keeps `bytes` under it, see `server::memory`): soft = hard = the smaller.
fn limit_address_space(bytes: u64) -> std::io::Result<()> {
    use rustix::process::{Resource, Rlimit, getrlimit, setrlimit};
    let bytes = getrlimit(Resource::As).maximum.map_or(bytes, |hard| hard.min(bytes));
    setrlimit(Resource::As, Rlimit { current: Some(bytes), maximum: Some(bytes) })
        .map_err(std::io::Error::from)
}

/// The child's `main`.
pub fn job_worker_main() -> ExitCode {
    let mut line = String::new();
    if std::io::stdin().lock().read_line(&mut line).is_err() {
        return ExitCode::from(EXIT_BAD_ORDER);
    }
    let order: Order = match serde_json::from_str(&line) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("powderbed job-worker: cannot read the order: {e}");
            return ExitCode::from(EXIT_BAD_ORDER);
        }
    };
    if order.address_space_bytes > 0
        && let Err(e) = limit_address_space(order.address_space_bytes)
    {
        send(&Report::Failed { reason: format!("could not limit the job's memory: {e}") });
        return ExitCode::SUCCESS;
    }
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    std::thread::spawn(move || {
        for l in std::io::stdin().lock().lines() {
            match l {
                Ok(l) if l.trim() == CANCEL => flag.store(true, Ordering::Relaxed),
                Ok(_) => {}
                Err(_) => break,
            }
        }
        // The service closed the pipe: it stopped or died. Nobody wants the result.
        std::process::exit(i32::from(EXIT_ORPHANED));
    });
    send(&run(&order, cancel));
    ExitCode::SUCCESS
}

fn run(order: &Order, cancel: Arc<AtomicBool>) -> Report {
    let limits = Limits {
        max_particles: order.max_particles,
        max_memory_bytes: u64::MAX,
        ..Limits::default()
    };
    let spec = match JobSpec::from_json(order.job.as_bytes(), &limits) {
        Ok(s) => s,
        Err(e) => {
            return Report::Failed { reason: format!("the stored job is no longer valid: {e}") };
        }
    };
    let mut obs = PipeObserver { cancel };
    let ran = catch_unwind(AssertUnwindSafe(|| {
        let out = run_job_on(&spec, order.seed, None, order.threads.max(1), &mut obs)?;
        Ok::<_, JobError>((
            out.packing.spheres.len() as u64,
            library::write_results(&order.out_dir, &out),
        ))
    }));
    match ran {
        Ok(Ok((placed, Ok(())))) => Report::Done { placed },
        Ok(Ok((_, Err(e)))) => {
            Report::Failed { reason: format!("could not write the results: {e}") }
        }
        Ok(Err(JobError::Cancelled { placed })) => Report::Cancelled { placed },
        Ok(Err(JobError::OutOfMemory(e))) => Report::Failed {
            reason: format!(
                "the job ran out of memory: {} needs {} more than its process could get{}",
                e.what,
                crate::memory::human_bytes(e.bytes),
                if order.address_space_bytes > 0 {
                    format!(
                        " (its process may map {}; see max_job_memory_mb)",
                        crate::memory::human_bytes(order.address_space_bytes)
                    )
                } else {
                    String::new()
                }
            ),
        },
        Err(panic) => Report::Failed {
            reason: format!("internal error: the engine panicked: {}", panic_message(&panic)),
        },
    }
}

/// The text of a caught panic.
pub fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}
