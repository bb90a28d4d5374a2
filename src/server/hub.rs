//! Live jobs: a `watch` channel carrying the latest [`Snapshot`] of every job this replica
//! runs or follows, read by status polls and event streams.
//!
//! - A job *running here* (a worker of this replica holds its claim) is fed by the worker
//!   ten times a second and carries the flag the worker's supervisor checks to stop it.
//! - A job *followed* (an event stream is open here, but the job waits in the queue or runs
//!   on another replica) is fed by a follower task that reads the store once a second
//!   (`server::follow`). When a worker here claims a followed job it adopts the entry, so
//!   open streams keep reading the same channel.
//!
//! Versions only grow on a channel ([`LiveJob::publish_if_newer`]), so a stale read of the
//! store never takes a stream backwards. A job leaves the hub when it ends here or nobody
//! follows it; from then on the store alone answers for it.

use crate::server::model::Snapshot;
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
    /// `DELETE /jobs/{id}` (on any replica): the job is dismissed.
    Dismissed = 1,
    /// This replica is shutting down: the job goes back to the queue.
    Shutdown = 2,
    /// The claim no longer holds (its lease expired and the job was requeued, or it was
    /// removed): another attempt owns the job now.
    Lost = 3,
}

/// One live job.
pub struct LiveJob {
    pub tx: watch::Sender<Snapshot>,
    stop: AtomicU8,
    /// The claim under which a worker of this replica runs the job; `None`: followed.
    claim: Mutex<Option<Uuid>>,
}

impl LiveJob {
    fn new(snap: Snapshot, claim: Option<Uuid>) -> Arc<Self> {
        let (tx, _) = watch::channel(snap);
        Arc::new(Self { tx, stop: AtomicU8::new(0), claim: Mutex::new(claim) })
    }

    pub fn stop_reason(&self) -> StopReason {
        match self.stop.load(Ordering::Acquire) {
            1 => StopReason::Dismissed,
            2 => StopReason::Shutdown,
            3 => StopReason::Lost,
            _ => StopReason::None,
        }
    }

    /// Asks the job to stop; the first reason given stands.
    pub fn request_stop(&self, why: StopReason) {
        let _ = self.stop.compare_exchange(0, why as u8, Ordering::AcqRel, Ordering::Acquire);
    }

    pub fn snapshot(&self) -> Snapshot {
        self.tx.borrow().clone()
    }

    /// The claim token if a worker of this replica runs the job.
    pub fn claim(&self) -> Option<Uuid> {
        *self.claim.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn is_local(&self) -> bool {
        self.claim().is_some()
    }

    /// Publishes `snap` if it is a newer version of the job than the channel holds.
    pub fn publish_if_newer(&self, snap: Snapshot) -> bool {
        self.tx.send_if_modified(|cur| {
            let newer = snap.rec.version > cur.rec.version
                || (snap.rec.version == cur.rec.version && snap.rec.status != cur.rec.status);
            if newer {
                *cur = snap;
            }
            newer
        })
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

    /// A worker of this replica claimed the job (`snap`, claimed under `token`): its entry,
    /// adopting a follower's so that streams already open keep reading it.
    pub fn start(&self, snap: Snapshot, token: Uuid) -> Arc<LiveJob> {
        let mut jobs = self.lock();
        let id = snap.rec.id;
        if let Some(job) = jobs.get(&id)
            && !job.is_local()
            && job.stop_reason() == StopReason::None
        {
            *job.claim.lock().unwrap_or_else(|e| e.into_inner()) = Some(token);
            job.tx.send_replace(snap);
            return job.clone();
        }
        let job = LiveJob::new(snap, Some(token));
        jobs.insert(id, job.clone());
        job
    }

    /// The entry an event stream reads: the job's, or a new follower's starting from `snap`
    /// (then `true`: the caller starts the follower).
    pub fn follow(&self, snap: Snapshot) -> (Arc<LiveJob>, bool) {
        let mut jobs = self.lock();
        if let Some(job) = jobs.get(&snap.rec.id) {
            return (job.clone(), false);
        }
        let job = LiveJob::new(snap, None);
        jobs.insert(job.snapshot().rec.id, job.clone());
        (job, true)
    }

    pub fn get(&self, id: Uuid) -> Option<Arc<LiveJob>> {
        self.lock().get(&id).cloned()
    }

    /// The job's entry if a worker of this replica runs it.
    pub fn local(&self, id: Uuid) -> Option<Arc<LiveJob>> {
        self.get(id).filter(|j| j.is_local())
    }

    pub fn remove(&self, id: Uuid) -> Option<Arc<LiveJob>> {
        self.lock().remove(&id)
    }

    /// Removes `job`'s entry, unless it has been replaced by another.
    pub fn remove_entry(&self, id: Uuid, job: &Arc<LiveJob>) -> bool {
        let mut jobs = self.lock();
        if jobs.get(&id).is_some_and(|j| Arc::ptr_eq(j, job)) {
            jobs.remove(&id);
            return true;
        }
        false
    }

    /// Removes a follower's entry (never one a worker here has adopted); with `if_idle`,
    /// only if nobody reads it any more (checked under the lock, so no stream can subscribe
    /// in between). True if the entry is gone (or was replaced).
    pub fn remove_follower(&self, id: Uuid, job: &Arc<LiveJob>, if_idle: bool) -> bool {
        let mut jobs = self.lock();
        match jobs.get(&id) {
            Some(j) if Arc::ptr_eq(j, job) => {
                if job.is_local() || (if_idle && job.tx.receiver_count() > 0) {
                    return false;
                }
                jobs.remove(&id);
                true
            }
            _ => true,
        }
    }

    /// Every job running here (for the lease keeper and shutdown).
    pub fn running(&self) -> Vec<Arc<LiveJob>> {
        self.lock().values().filter(|j| j.is_local()).cloned().collect()
    }
}
