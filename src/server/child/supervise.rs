//! The service's side of a job's process: start it, relay its progress, stop it, and say
//! why it ended.

use super::protocol::{CANCEL, EXIT_ORPHANED, Order, Report};
use crate::engine::{Observer, Progress};
use crate::memory::human_bytes;
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the supervisor looks at the stop flag and the clock.
const TICK: Duration = Duration::from_millis(50);
/// How long a child asked to stop may take before it is killed.
const CANCEL_GRACE: Duration = Duration::from_secs(3);
/// Lines of the child's stderr kept to explain an abort.
const STDERR_LINES: usize = 20;

/// Why the service wants a job's process to end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Keep going.
    No,
    /// Dismissed, or the service is shutting down.
    Requested,
}

/// How a job's process ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ended {
    /// The results directory is complete.
    Done { placed: u64 },
    /// It stopped (or was killed) because the service asked.
    Stopped,
    /// It ran past its time limit and was killed.
    TimedOut,
    /// It could not finish: the reason, for the job's message.
    Failed(String),
}

/// What the supervisor needs besides the order.
pub struct Supervision<'a> {
    /// The executable to run (`powderbed`).
    pub exe: &'a Path,
    /// Receives the child's progress.
    pub observer: &'a mut dyn Observer,
    /// Polled every [`TICK`].
    pub stop: &'a (dyn Fn() -> Stop + Sync),
    /// Kill the child at this instant.
    pub deadline: Option<Instant>,
    /// For log lines.
    pub job: String,
}

/// Runs `order` in a child process of `sup.exe` and waits for it to end.
pub fn run_in_child(order: &Order, sup: Supervision<'_>) -> Ended {
    let spawned = Command::new(sup.exe)
        .arg("job-worker")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .env("RUST_BACKTRACE", "0")
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => {
            return Ended::Failed(format!(
                "could not start the job's process ({}): {e}",
                sup.exe.display()
            ));
        }
    };
    let (Some(stdin), Some(stdout), Some(stderr)) =
        (child.stdin.take(), child.stdout.take(), child.stderr.take())
    else {
        let _ = child.kill();
        let _ = child.wait();
        return Ended::Failed("the job's process has no pipes".into());
    };
    let stdin = Arc::new(Mutex::new(Some(stdin)));
    let child = Arc::new(Mutex::new(child));
    let tail = Arc::new(Mutex::new(VecDeque::new()));

    let mut line = serde_json::to_string(order).unwrap_or_default();
    line.push('\n');
    let sent = write_line(&stdin, &line);

    let finished = AtomicBool::new(false);
    let killed_for = Mutex::new(None::<Ended>);
    let outcome = std::thread::scope(|scope| {
        // stderr: log every line, keep the last few to explain an abort.
        let job = sup.job.clone();
        let tail_w = tail.clone();
        scope.spawn(move || {
            for l in BufReader::new(stderr).lines().map_while(Result::ok) {
                tracing::warn!(job = %job, "job process: {l}");
                let mut t = tail_w.lock().unwrap_or_else(|e| e.into_inner());
                if t.len() == STDERR_LINES {
                    t.pop_front();
                }
                t.push_back(l);
            }
        });
        // The watchdog: stop requests and the deadline.
        scope.spawn(|| {
            let mut asked: Option<Instant> = None;
            while !finished.load(Ordering::Acquire) {
                std::thread::sleep(TICK);
                let now = Instant::now();
                if sup.deadline.is_some_and(|d| now >= d) {
                    kill(&child, &killed_for, Ended::TimedOut);
                    break;
                }
                match (asked, (sup.stop)()) {
                    (None, Stop::Requested) => {
                        asked = Some(now);
                        let _ = write_line(&stdin, &format!("{CANCEL}\n"));
                    }
                    (Some(t), _) if now - t >= CANCEL_GRACE => {
                        kill(&child, &killed_for, Ended::Stopped);
                        break;
                    }
                    _ => {}
                }
            }
        });
        let mut last: Option<Report> = None;
        if sent.is_ok() {
            for l in BufReader::new(stdout).lines().map_while(Result::ok) {
                match serde_json::from_str::<Report>(&l) {
                    Ok(Report::Progress { placed, total, total_is_estimate, mean_height_um }) => {
                        sup.observer.on_progress(&Progress {
                            placed,
                            total,
                            total_is_estimate,
                            mean_height_um,
                        })
                    }
                    Ok(r) => last = Some(r),
                    Err(_) => tracing::warn!(job = %sup.job, "job process wrote `{l}`"),
                }
            }
        }
        // End of stdout: the child is exiting (or closed it and must be made to).
        let status = wait(&child);
        finished.store(true, Ordering::Release);
        // Closing stdin lets a child that is somehow still alive exit.
        stdin.lock().unwrap_or_else(|e| e.into_inner()).take();
        (last, status)
    });
    let (last, status) = outcome;
    if let Some(why) = killed_for.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return why;
    }
    let tail: Vec<String> =
        tail.lock().unwrap_or_else(|e| e.into_inner()).iter().cloned().collect();
    explain(last, status, &tail, order.address_space_bytes)
}

fn write_line(stdin: &Mutex<Option<ChildStdin>>, line: &str) -> std::io::Result<()> {
    let mut g = stdin.lock().unwrap_or_else(|e| e.into_inner());
    match g.as_mut() {
        Some(s) => s.write_all(line.as_bytes()).and_then(|()| s.flush()),
        None => Ok(()),
    }
}

/// Kills the child (once) and records why.
fn kill(child: &Mutex<Child>, why: &Mutex<Option<Ended>>, reason: Ended) {
    let mut w = why.lock().unwrap_or_else(|e| e.into_inner());
    if w.is_none() {
        *w = Some(reason);
        // Once the child has been waited for, `kill` does nothing: no stray signal can hit a
        // reused pid.
        let _ = child.lock().unwrap_or_else(|e| e.into_inner()).kill();
    }
}

/// Waits for the child without holding its lock across the wait, so the watchdog can still
/// kill it.
fn wait(child: &Mutex<Child>) -> std::io::Result<ExitStatus> {
    loop {
        if let Some(s) = child.lock().unwrap_or_else(|e| e.into_inner()).try_wait()? {
            return Ok(s);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The outcome of a child that was not killed by the supervisor.
fn explain(
    last: Option<Report>,
    status: std::io::Result<ExitStatus>,
    stderr: &[String],
    address_space: u64,
) -> Ended {
    match last {
        Some(Report::Done { placed }) => return Ended::Done { placed },
        Some(Report::Cancelled { .. }) => return Ended::Stopped,
        Some(Report::Failed { reason }) => return Ended::Failed(reason),
        Some(Report::Progress { .. }) | None => {}
    }
    let status = match status {
        Ok(s) => s,
        Err(e) => return Ended::Failed(format!("lost track of the job's process: {e}")),
    };
    let alloc = stderr.iter().rev().find(|l| l.contains("memory allocation of"));
    let limit = if address_space > 0 {
        format!(" (its process may map {}; see max_job_memory_mb)", human_bytes(address_space))
    } else {
        String::new()
    };
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            return Ended::Failed(match (sig, alloc) {
                (6, Some(line)) => format!("the job ran out of memory: {line}{limit}"),
                (9, _) => format!(
                    "the job's process was killed by the operating system (SIGKILL), most \
                     likely for lack of memory{limit}"
                ),
                (6, None) => format!("the job's process aborted (SIGABRT): {}", last_words(stderr)),
                (s, _) => format!("the job's process crashed (signal {s}): {}", last_words(stderr)),
            });
        }
    }
    match status.code() {
        Some(c) if c == i32::from(EXIT_ORPHANED) => Ended::Stopped,
        Some(c) => Ended::Failed(format!(
            "the job's process exited with status {c} without a result: {}",
            last_words(stderr)
        )),
        None => Ended::Failed("the job's process ended without a result".into()),
    }
}

fn last_words(stderr: &[String]) -> String {
    let words: Vec<&str> = stderr.iter().rev().take(3).rev().map(String::as_str).collect();
    if words.is_empty() { "it wrote nothing".into() } else { words.join(" / ") }
}
