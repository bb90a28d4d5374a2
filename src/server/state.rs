//! What every handler shares.

use crate::server::error::ApiError;
use crate::server::files::DataDir;
use crate::server::follow;
use crate::server::hub::{Hub, LiveJob};
use crate::server::memory::JobMemory;
use crate::server::model::{JobStatus, Snapshot};
use crate::server::settings::Settings;
use crate::server::shedding::ShedLog;
use crate::server::store::JobStore;
use crate::server::worker::WorkerCtx;
use metrics_exporter_prometheus::PrometheusHandle;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tokio_util::sync::CancellationToken;
use uuid::Uuid;

/// Shared service state (cheap to clone).
#[derive(Clone)]
pub struct AppState(pub Arc<Inner>);

pub struct Inner {
    pub settings: Settings,
    /// The job memory admitted, the inherited address-space limit applied.
    pub memory: JobMemory,
    pub store: Arc<dyn JobStore>,
    pub hub: Arc<Hub>,
    pub data: DataDir,
    pub workers: Arc<WorkerCtx>,
    pub worker_count: usize,
    pub metrics: PrometheusHandle,
    /// Counts the jobs refused with a full queue, for their rate-limited WARN lines.
    pub shed: Arc<ShedLog>,
    /// Cancelled when shutdown begins: event streams end, the listener stops.
    pub shutdown: CancellationToken,
    pub shutting_down: AtomicBool,
}

impl std::ops::Deref for AppState {
    type Target = Inner;
    fn deref(&self) -> &Inner {
        &self.0
    }
}

impl AppState {
    pub fn is_shutting_down(&self) -> bool {
        self.shutting_down.load(Ordering::SeqCst)
    }

    /// The job's current snapshot: live if it runs here, else from the store.
    ///
    /// With a store only this process uses, a job running here is answered from memory.
    /// With a shared one the store is read first, since another replica may have dismissed
    /// the job a moment ago; the live snapshot (ahead of the store by less than a second of
    /// progress) is shown while the store still says it runs.
    pub async fn snapshot(&self, id: Uuid) -> Result<Snapshot, ApiError> {
        let local = self.hub.local(id);
        if let Some(live) = &local
            && !self.store.is_shared()
        {
            return Ok(live.snapshot());
        }
        let Some(stored) = self.store.snapshot(id).await? else {
            return Err(ApiError::NoSuchJob);
        };
        match local {
            Some(live) if stored.rec.status == JobStatus::Running => {
                let snap = live.snapshot();
                Ok(if snap.rec.version >= stored.rec.version { snap } else { stored })
            }
            _ => Ok(stored),
        }
    }

    /// The live channel an event stream reads for job `snap`: the job's entry here, or a new
    /// follower of the store.
    pub fn follow(&self, snap: Snapshot) -> Arc<LiveJob> {
        let (job, new) = self.hub.follow(snap);
        if new {
            follow::spawn_follower(
                self.store.clone(),
                self.hub.clone(),
                job.clone(),
                self.shutdown.clone(),
            );
        }
        job
    }
}

/// Parses a job id from a path segment; anything that is not a UUID is an unknown job.
pub fn parse_id(s: &str) -> Result<Uuid, ApiError> {
    Uuid::parse_str(s).map_err(|_| ApiError::NoSuchJob)
}
