//! Followers: the live channel of a job that an event stream watches here but that no worker
//! of this replica runs (it waits in the queue, or runs on another replica). A follower task
//! reads the job from the store once a second ([`FOLLOW_EVERY`]: the running replica saves
//! progress with every lease renewal, also once a second) and publishes what is newer. It
//! ends when the job ends, when a worker here claims the job (the worker feeds the channel
//! from then on), when the last stream closes, or at shutdown.
//!
//! Polling, not `LISTEN/NOTIFY`: it needs nothing from the database but reads, survives a
//! database restart or a pooler in transaction mode without re-subscribing, and costs one
//! indexed read per second per followed job (not per stream: streams share a follower).

use crate::server::hub::{Hub, LiveJob};
use crate::server::store::JobStore;
use std::sync::Arc;
use std::time::Duration;
use tokio_util::sync::CancellationToken;

/// How often a follower reads its job from the store.
pub const FOLLOW_EVERY: Duration = Duration::from_secs(1);

/// Starts the follower of `job` (a new, not local, hub entry).
pub fn spawn_follower(
    store: Arc<dyn JobStore>,
    hub: Arc<Hub>,
    job: Arc<LiveJob>,
    shutdown: CancellationToken,
) {
    tokio::spawn(async move {
        let id = job.snapshot().rec.id;
        loop {
            if job.is_local() {
                return;
            }
            match store.snapshot(id).await {
                Ok(Some(s)) => {
                    let ended = s.rec.status.is_terminal();
                    job.publish_if_newer(s);
                    if ended {
                        hub.remove_follower(id, &job, false);
                        return;
                    }
                }
                Ok(None) => {
                    // Removed: the streams see their channel close and ask the store.
                    hub.remove_follower(id, &job, false);
                    return;
                }
                Err(e) => tracing::debug!(job = %id, error = %e, "follower: store unavailable"),
            }
            tokio::select! {
                () = tokio::time::sleep(FOLLOW_EVERY) => {}
                () = shutdown.cancelled() => {
                    hub.remove_follower(id, &job, false);
                    return;
                }
            }
            if hub.remove_follower(id, &job, true) {
                return;
            }
        }
    });
}
