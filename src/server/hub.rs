//! Live jobs: for every accepted or running job, a `watch` channel carrying its latest
//! [`Snapshot`] (read by status polls and event streams) and the flag the engine's observer
//! checks to stop. A job leaves the hub when it reaches a terminal state; from then on the
//! store alone answers for it.

use crate::server::model::{JobRecord, Snapshot};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::watch;
use uuid::Uuid;

/// Why a running job is asked to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum StopReason {
    None = 0,
    /// `DELETE /jobs/{id}`: the job becomes dismissed.
    Dismissed = 1,
    /// The service is shutting down: the job goes back to accepted and reruns on restart.
    Shutdown = 2,
}

/// One live job.
pub struct LiveJob {
    pub tx: watch::Sender<Snapshot>,
    stop: AtomicU8,
}

impl LiveJob {
    pub fn stop_reason(&self) -> StopReason {
        match self.stop.load(Ordering::Acquire) {
            1 => StopReason::Dismissed,
            2 => StopReason::Shutdown,
            _ => StopReason::None,
        }
    }

    /// Asks the job to stop; a dismissal is never downgraded to a shutdown.
    pub fn request_stop(&self, why: StopReason) {
        let _ = self.stop.compare_exchange(0, why as u8, Ordering::AcqRel, Ordering::Acquire);
    }

    pub fn snapshot(&self) -> Snapshot {
        self.tx.borrow().clone()
    }
}

/// Every live job, by id.
#[derive(Default)]
pub struct Hub {
    jobs: Mutex<HashMap<Uuid, Arc<LiveJob>>>,
}

impl Hub {
    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<Uuid, Arc<LiveJob>>> {
        self.jobs.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn insert(&self, rec: JobRecord) -> Arc<LiveJob> {
        let (tx, _) = watch::channel(Snapshot::of(rec.clone()));
        let job = Arc::new(LiveJob { tx, stop: AtomicU8::new(0) });
        self.lock().insert(rec.id, job.clone());
        job
    }

    pub fn get(&self, id: Uuid) -> Option<Arc<LiveJob>> {
        self.lock().get(&id).cloned()
    }

    pub fn remove(&self, id: Uuid) -> Option<Arc<LiveJob>> {
        self.lock().remove(&id)
    }

    /// Every live job (for shutdown).
    pub fn all(&self) -> Vec<Arc<LiveJob>> {
        self.lock().values().cloned().collect()
    }
}
