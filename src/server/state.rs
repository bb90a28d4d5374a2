//! What every handler shares.

use crate::server::error::ApiError;
use crate::server::files::DataDir;
use crate::server::hub::Hub;
use crate::server::model::Snapshot;
use crate::server::queue::JobQueue;
use crate::server::settings::Settings;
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
    pub store: Arc<dyn JobStore>,
    pub hub: Arc<Hub>,
    pub queue: Arc<JobQueue>,
    pub data: DataDir,
    pub workers: Arc<WorkerCtx>,
    pub worker_count: usize,
    pub metrics: PrometheusHandle,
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

    /// The job's current snapshot: live if it is queued or running, else from the store.
    pub async fn snapshot(&self, id: Uuid) -> Result<Snapshot, ApiError> {
        if let Some(live) = self.hub.get(id) {
            return Ok(live.snapshot());
        }
        match self.store.get(id).await? {
            Some(rec) => Ok(Snapshot::of(rec)),
            None => Err(ApiError::NoSuchJob),
        }
    }
}

/// Parses a job id from a path segment; anything that is not a UUID is an unknown job.
pub fn parse_id(s: &str) -> Result<Uuid, ApiError> {
    Uuid::parse_str(s).map_err(|_| ApiError::NoSuchJob)
}
