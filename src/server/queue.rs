//! The bounded queue between the HTTP side and the worker threads.
//!
//! A `Mutex<VecDeque>` with a `Condvar`: the async side only pushes and removes (a few
//! microseconds under the lock, never waiting), the workers block in [`JobQueue::pop`].
//! A slot is reserved before the job is stored, so a full queue is refused before anything
//! is written and a stored job always finds its slot.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard};
use uuid::Uuid;

#[derive(Default)]
struct State {
    ids: VecDeque<Uuid>,
    reserved: usize,
    closed: bool,
}

/// FIFO of accepted job ids.
pub struct JobQueue {
    state: Mutex<State>,
    ready: Condvar,
    capacity: usize,
}

/// A reserved slot; released on drop unless [`Slot::fill`]ed.
pub struct Slot<'a> {
    queue: &'a JobQueue,
    live: bool,
}

impl Slot<'_> {
    /// Puts the stored job into its slot.
    pub fn fill(mut self, id: Uuid) {
        self.live = false;
        let mut s = self.queue.lock();
        s.reserved -= 1;
        s.ids.push_back(id);
        drop(s);
        self.queue.ready.notify_one();
    }
}

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        if self.live {
            self.queue.lock().reserved -= 1;
        }
    }
}

impl JobQueue {
    pub fn new(capacity: usize) -> Self {
        Self { state: Mutex::default(), ready: Condvar::new(), capacity }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding this lock cannot leave the deque inconsistent.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Reserves a slot, or `None` when the queue is full or closed.
    pub fn reserve(&self) -> Option<Slot<'_>> {
        let mut s = self.lock();
        if s.closed || s.ids.len() + s.reserved >= self.capacity {
            return None;
        }
        s.reserved += 1;
        Some(Slot { queue: self, live: true })
    }

    /// Enqueues regardless of capacity (jobs recovered at start-up).
    pub fn push_recovered(&self, id: Uuid) {
        self.lock().ids.push_back(id);
        self.ready.notify_one();
    }

    /// Takes a queued job out (it was dismissed); false if it was not queued.
    pub fn remove(&self, id: Uuid) -> bool {
        let mut s = self.lock();
        let before = s.ids.len();
        s.ids.retain(|x| *x != id);
        s.ids.len() != before
    }

    /// Blocks until a job is queued; `None` once closed (shutdown).
    pub fn pop(&self) -> Option<Uuid> {
        let mut s = self.lock();
        loop {
            if s.closed {
                return None;
            }
            if let Some(id) = s.ids.pop_front() {
                return Some(id);
            }
            s = self.ready.wait(s).unwrap_or_else(|e| e.into_inner());
        }
    }

    /// Stops handing out jobs; queued ones stay stored as accepted and run after a restart.
    pub fn close(&self) {
        self.lock().closed = true;
        self.ready.notify_all();
    }

    pub fn len(&self) -> usize {
        self.lock().ids.len()
    }

    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capacity_counts_reservations_and_released_slots_come_back() {
        let q = JobQueue::new(2);
        let a = q.reserve().unwrap();
        let _b = q.reserve().unwrap();
        assert!(q.reserve().is_none());
        drop(a);
        let c = q.reserve().unwrap();
        let id = Uuid::now_v7();
        c.fill(id);
        assert_eq!(q.len(), 1);
        assert!(q.remove(id));
        assert!(q.is_empty());
    }

    #[test]
    fn close_wakes_blocked_workers() {
        let q = std::sync::Arc::new(JobQueue::new(1));
        let q2 = q.clone();
        let t = std::thread::spawn(move || q2.pop());
        std::thread::sleep(std::time::Duration::from_millis(20));
        q.close();
        assert_eq!(t.join().unwrap(), None);
    }
}
