//! Wakes idle workers: the queue itself is the store (`JobStore::claim_next`); this is only
//! the doorbell.
//!
//! A worker that finds no job waits here until a job is submitted to this replica, or a
//! second passes (jobs submitted to other replicas, or requeued by any of them, are found by
//! that poll), or the replica shuts down. A generation counter under a `Mutex` with a
//! `Condvar`: a ring between a worker's empty claim and its wait is never lost.

use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::Duration;

#[derive(Default)]
struct State {
    rung: u64,
    closed: bool,
}

/// The doorbell between submissions and idle workers.
#[derive(Default)]
pub struct Wakeup {
    state: Mutex<State>,
    ready: Condvar,
}

impl Wakeup {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding this lock cannot leave two integers inconsistent.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The current generation: read it before looking for work, pass it to [`Wakeup::wait`].
    pub fn generation(&self) -> u64 {
        self.lock().rung
    }

    /// A job may be waiting: wakes the idle workers.
    pub fn ring(&self) {
        self.lock().rung += 1;
        self.ready.notify_all();
    }

    /// Waits until rung after generation `seen`, `timeout` passes or it is closed; false if
    /// it timed out.
    pub fn wait(&self, seen: u64, timeout: Duration) -> bool {
        let s = self.lock();
        let (guard, r) = self
            .ready
            .wait_timeout_while(s, timeout, |s| s.rung == seen && !s.closed)
            .unwrap_or_else(|e| e.into_inner());
        drop(guard);
        !r.timed_out()
    }

    /// Workers take no more jobs (shutdown).
    pub fn close(&self) {
        self.lock().closed = true;
        self.ready.notify_all();
    }

    pub fn is_closed(&self) -> bool {
        self.lock().closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn a_ring_before_the_wait_is_not_lost_and_close_wakes_everyone() {
        let w = Arc::new(Wakeup::default());
        let seen = w.generation();
        w.ring();
        assert!(w.wait(seen, Duration::from_secs(30)), "the ring was lost");
        assert!(!w.wait(w.generation(), Duration::from_millis(1)));
        let w2 = w.clone();
        let waiter = std::thread::spawn(move || {
            let seen = w2.generation();
            w2.wait(seen, Duration::from_secs(60));
            w2.is_closed()
        });
        std::thread::sleep(Duration::from_millis(20));
        w.close();
        assert!(waiter.join().unwrap());
    }
}
