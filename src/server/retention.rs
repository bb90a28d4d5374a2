//! Retention: how long a finished job's result files stay (`retention_hours`) and how much
//! they may take in all (`max_results_mb`).
//!
//! An expired job keeps its record, so its status document (status, figures, `expired`)
//! still answers; its result URLs answer 410 (`routes::stored_file::ready`). The store decides
//! which jobs expire ([`JobStore::expire`]: one statement per rule, under an advisory lock
//! on PostgreSQL, so replicas sweeping at once never both decide) and hands each one to a
//! single caller, which removes its directory. The rules are enforced:
//! - by age, by a sweep every [`Policy::sweep_every`] (at most a minute) in every replica;
//! - by the quota, as each job finishes (by its worker), as a viewer format or figure is
//!   added to a job's directory (measured again, [`grown`]), and at start-up ([`startup`]).
//!
//! The quota counts the size of each job's directory as recorded in the store
//! (`results_bytes`), never walking the disk but at start-up for jobs finished before the
//! store kept sizes. A replica killed between marking a job and removing its files leaves
//! them on disk (the job answers 410 all the same); nothing else removes them.

use crate::server::disk::dir_bytes;
use crate::server::files::DataDir;
use crate::server::model::now;
use crate::server::store::{Expiry, JobStore, StoreResult};
use crate::server::worker::WorkerCtx;
use std::sync::Arc;
use std::time::Duration;
use tokio_util::sync::CancellationToken;
use uuid::Uuid;

/// The longest pause between two sweeps by age.
pub const SWEEP_AT_MOST_EVERY: Duration = Duration::from_secs(60);

/// The retention settings, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Policy {
    /// `retention_hours`; `None`: kept until deleted.
    pub keep_for: Option<Duration>,
    /// `retention_hours` as given, for the reason shown.
    pub hours: f64,
    /// `max_results_mb` in bytes; `None`: no quota.
    pub max_bytes: Option<u64>,
    pub max_mb: u64,
}

impl Policy {
    /// From the settings; Err names the setting that is not valid.
    pub fn of(s: &crate::server::settings::Settings) -> Result<Self, String> {
        Ok(Policy {
            keep_for: s.retention()?,
            hours: s.retention_hours,
            max_bytes: s.max_results_bytes(),
            max_mb: s.max_results_mb,
        })
    }

    /// Nothing is ever removed.
    pub fn is_off(&self) -> bool {
        self.keep_for.is_none() && self.max_bytes.is_none()
    }

    /// How often the sweep looks: a quarter of the retention time, within 1 s and a minute.
    pub fn sweep_every(&self) -> Duration {
        self.keep_for.map_or(SWEEP_AT_MOST_EVERY, |k| {
            (k / 4).clamp(Duration::from_secs(1), SWEEP_AT_MOST_EVERY)
        })
    }

    /// What the store should expire now.
    fn expiry(&self) -> Expiry {
        let at = now();
        Expiry {
            finished_before: self.keep_for.and_then(|k| {
                let k = time::Duration::try_from(k).ok()?;
                at.checked_sub(k)
            }),
            age_reason: format!(
                "retention_hours = {}: results are kept that long after their job finished",
                self.hours
            ),
            max_bytes: self.max_bytes,
            quota_reason: format!(
                "max_results_mb = {}: the oldest jobs' results are removed to keep the total \
                 within it",
                self.max_mb
            ),
            at,
        }
    }
}

/// Applies the policy now: marks the jobs it removes in the store and removes their files;
/// how many.
pub async fn enforce(store: &dyn JobStore, data: &DataDir, policy: &Policy) -> StoreResult<usize> {
    if policy.is_off() {
        return Ok(0);
    }
    let ids = store.expire(policy.expiry()).await?;
    for id in &ids {
        metrics::counter!("powderbed_results_expired_total").increment(1);
        match data.remove_off_runtime(*id).await {
            Ok(()) => tracing::info!(job = %*id, "results expired and removed"),
            Err(e) => {
                tracing::warn!(job = %*id, error = %e, "results expired but could not be removed")
            }
        }
    }
    Ok(ids.len())
}

/// At start-up: records the size of every job whose size the store lacks (finished before
/// it kept them), then enforces the policy.
pub async fn startup(store: &dyn JobStore, data: &DataDir, policy: &Policy) -> StoreResult<usize> {
    if policy.max_bytes.is_some() {
        for id in store.unmeasured().await? {
            if let Some(n) = measure(data, id).await {
                store.set_results_bytes(id, n).await?;
            }
        }
    }
    enforce(store, data, policy).await
}

/// The size of a job's results directory now (in a blocking thread: it walks the files).
async fn measure(data: &DataDir, id: Uuid) -> Option<u64> {
    let dir = data.job_dir(id);
    tokio::task::spawn_blocking(move || dir_bytes(&dir)).await.ok()?.ok()
}

/// A file was added to a job's results directory (a viewer format, a figure): its size is
/// recorded again and the quota enforced. Failures are logged: the file is served anyway.
pub async fn grown(ctx: &WorkerCtx, id: Uuid) {
    if ctx.retention.max_bytes.is_none() {
        return;
    }
    let Some(n) = measure(&ctx.data, id).await else { return };
    let done = async {
        ctx.store.set_results_bytes(id, n).await?;
        enforce(ctx.store.as_ref(), &ctx.data, &ctx.retention).await
    };
    if let Err(e) = done.await {
        tracing::warn!(job = %id, error = %e, "could not apply max_results_mb after a render");
    }
}

/// The sweep: enforces the policy every [`Policy::sweep_every`] until `stop`.
pub fn spawn(ctx: Arc<WorkerCtx>, stop: CancellationToken) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        if ctx.retention.is_off() {
            return;
        }
        let every = ctx.retention.sweep_every();
        loop {
            tokio::select! {
                () = tokio::time::sleep(every) => {}
                () = stop.cancelled() => return,
            }
            if let Err(e) = enforce(ctx.store.as_ref(), &ctx.data, &ctx.retention).await {
                tracing::warn!(error = %e, "could not apply the retention policy; retrying");
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_runs_at_least_once_a_minute_and_names_the_settings() {
        let mut s = crate::server::settings::Settings::defaults();
        let p = Policy::of(&s).unwrap();
        assert!(p.is_off());
        s.retention_hours = 0.0003;
        s.max_results_mb = 5;
        let p = Policy::of(&s).unwrap();
        assert_eq!(p.sweep_every(), Duration::from_secs(1));
        let e = p.expiry();
        let age = e.at - e.finished_before.unwrap();
        assert!((age.as_seconds_f64() - 1.08).abs() < 1e-6, "{age}");
        assert!(e.age_reason.contains("retention_hours = 0.0003"), "{}", e.age_reason);
        assert!(e.quota_reason.contains("max_results_mb = 5"), "{}", e.quota_reason);
        assert_eq!(e.max_bytes, Some(5_000_000));
        s.retention_hours = 48.0;
        assert_eq!(Policy::of(&s).unwrap().sweep_every(), SWEEP_AT_MOST_EVERY);
    }
}
