//! [`ShedLog`]: the log of jobs refused because the queue is full (503 `queue-full`).
//!
//! Shedding load is the service working as designed, not an error: it is logged at WARN,
//! and under a burst at most one line a second, each with the number of refusals since the
//! line before (`refused`), so that the lines of a burst add up to its 503s. The first
//! refusal of a burst is logged at once; the rest by a task that wakes each second while
//! refusals keep coming and ends after a second without one.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// The message of every line (the count is its field `refused`).
pub const SHED_MESSAGE: &str = "queue full: jobs refused with 503";
/// Shortest interval between two lines.
pub const SHED_LOG_EVERY: Duration = Duration::from_secs(1);

/// Counts refusals and writes their lines (one per service, shared by its handlers).
#[derive(Debug, Default)]
pub struct ShedLog {
    /// Refusals not yet in a line.
    pending: AtomicU64,
    /// Whether a flushing task runs (a burst is under way).
    flushing: AtomicBool,
}

impl ShedLog {
    /// Counts one refused job; logs it now if it starts a burst. Needs a tokio runtime.
    pub fn refused(self: &Arc<Self>, max_queued: usize) {
        self.pending.fetch_add(1, Ordering::SeqCst);
        if self.flushing.swap(true, Ordering::SeqCst) {
            return;
        }
        self.line(max_queued);
        let me = self.clone();
        tokio::spawn(async move {
            loop {
                tokio::time::sleep(SHED_LOG_EVERY).await;
                if me.line(max_queued) > 0 {
                    continue;
                }
                me.flushing.store(false, Ordering::SeqCst);
                // A refusal between the empty line and the store above saw a flusher and
                // left its count pending: take the burst back, or leave it to the next one.
                if me.pending.load(Ordering::SeqCst) == 0
                    || me.flushing.swap(true, Ordering::SeqCst)
                {
                    return;
                }
            }
        });
    }

    /// Logs the pending refusals, if any, and returns how many.
    fn line(&self, max_queued: usize) -> u64 {
        let refused = self.pending.swap(0, Ordering::SeqCst);
        if refused > 0 {
            tracing::warn!(refused, max_queued, "{SHED_MESSAGE}");
        }
        refused
    }
}
