//! Leases: the two tasks that keep the queue honest when processes die.
//!
//! - The **keeper** renews, every [`HEARTBEAT_EVERY`], the lease of every job this replica
//!   runs, saving its progress in the same statement (that is what other replicas show).
//!   A renewal that finds the claim gone stops the job here within that second: it was
//!   dismissed (by a `DELETE` on any replica), removed, or its lease expired and another
//!   replica requeued it.
//! - The **reaper** looks, a few times per lease, for running jobs whose lease has expired
//!   (their replica was killed, hung, or lost the database for longer than the lease) and
//!   puts them back in the queue, or fails them once they have used `max_attempts`: an
//!   expired lease is a dead attempt. It removes the dead attempt's partial results.
//!
//! Both run in every replica (also on SQLite, where only a hung worker can miss a renewal).

use crate::server::hub::{LiveJob, StopReason};
use crate::server::model::{JobStatus, now};
use crate::server::store::Heartbeat;
use crate::server::worker::{VERSION_GAP, WorkerCtx};
use std::sync::Arc;
use std::time::Duration;
use tokio::task::JoinHandle;
use tokio_util::sync::CancellationToken;

/// How often the keeper renews the leases of the jobs running here (and saves their
/// progress): also how soon a dismissal on another replica stops a job here.
pub const HEARTBEAT_EVERY: Duration = Duration::from_secs(1);

/// How often the reaper looks for expired leases: a third of the lease, within 1 to 10 s.
pub fn reap_every(lease: Duration) -> Duration {
    (lease / 3).clamp(Duration::from_secs(1), Duration::from_secs(10))
}

/// Starts the keeper and the reaper; they stop when `stop` is cancelled.
pub fn spawn(ctx: Arc<WorkerCtx>, stop: CancellationToken) -> Vec<JoinHandle<()>> {
    vec![tokio::spawn(keep(ctx.clone(), stop.clone())), tokio::spawn(reap(ctx, stop))]
}

async fn keep(ctx: Arc<WorkerCtx>, stop: CancellationToken) {
    let mut tick = tokio::time::interval(HEARTBEAT_EVERY);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut failing = false;
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            () = stop.cancelled() => return,
        }
        for job in ctx.hub.running() {
            let (Some(token), snap) = (job.claim(), job.snapshot()) else { continue };
            if snap.rec.status != JobStatus::Running {
                continue; // ended here; its worker is recording that
            }
            let id = snap.rec.id;
            match ctx.store.heartbeat(Heartbeat { snap, token, lease: ctx.lease }).await {
                Ok(true) => {
                    metrics::counter!("powderbed_leases_renewed_total").increment(1);
                    if failing {
                        failing = false;
                        tracing::info!("lease renewals work again");
                    }
                }
                Ok(false) => claim_gone(&ctx, &job).await,
                Err(e) => {
                    if !failing {
                        tracing::warn!(job = %id, error = %e, lease_s = ctx.lease.as_secs(),
                            "could not renew a lease; the job keeps running, and is rerun \
                             elsewhere if the store stays away longer than the lease");
                    }
                    failing = true;
                }
            }
        }
    }
}

/// A renewal found the claim gone: stop the job here, saying why.
async fn claim_gone(ctx: &WorkerCtx, job: &LiveJob) {
    let id = job.snapshot().rec.id;
    match ctx.store.snapshot(id).await {
        Ok(Some(s)) if s.rec.status == JobStatus::Dismissed => {
            tracing::info!(job = %id, "job dismissed on another replica; stopping it");
            job.request_stop(StopReason::Dismissed);
            job.publish_if_newer(s);
        }
        // It ended under this claim between the snapshot and the renewal: nothing to stop.
        Ok(Some(s)) if s.rec.status.is_terminal() => {}
        other => {
            let now_status = match &other {
                Ok(Some(s)) => s.rec.status.as_str(),
                Ok(None) => "removed",
                Err(_) => "unknown",
            };
            tracing::warn!(job = %id, now = now_status, replica = %ctx.replica,
                "lost the lease of a running job (it expired: this replica stalled or lost \
                 the store); stopping it here, another attempt owns it");
            metrics::counter!("powderbed_leases_lost_total").increment(1);
            job.request_stop(StopReason::Lost);
        }
    }
}

async fn reap(ctx: Arc<WorkerCtx>, stop: CancellationToken) {
    let every = reap_every(ctx.lease);
    loop {
        tokio::select! {
            () = tokio::time::sleep(every) => {}
            () = stop.cancelled() => return,
        }
        match ctx.store.reap_expired(ctx.max_attempts, VERSION_GAP, now()).await {
            Ok(reaped) => {
                for r in &reaped {
                    metrics::counter!("powderbed_leases_expired_total").increment(1);
                    if r.failed {
                        metrics::counter!("powderbed_jobs_finished_total", "status" => "failed")
                            .increment(1);
                    } else {
                        metrics::counter!("powderbed_jobs_requeued_total", "reason" => "lease_expired")
                            .increment(1);
                    }
                    tracing::warn!(job = %r.id, replica = r.replica.as_deref().unwrap_or("?"),
                        failed = r.failed, "lease expired: the job's attempt is dead; {}",
                        if r.failed { "it has used max_attempts and is failed" } else { "requeued" });
                    if let Some(token) = r.token
                        && let Err(e) = ctx.data.remove_partial(r.id, token)
                    {
                        tracing::warn!(job = %r.id, error = %e, "could not remove a dead attempt's partial results");
                    }
                }
                if reaped.iter().any(|r| !r.failed) {
                    ctx.wake.ring();
                }
            }
            Err(e) => {
                tracing::warn!(error = %e, "could not look for expired leases");
                // Once the store is back, let the replicas renew their leases before reaping
                // any: a store outage shorter than the lease must not rerun live jobs.
                tokio::select! {
                    () = tokio::time::sleep(every) => {}
                    () = stop.cancelled() => return,
                }
            }
        }
    }
}
