//! Runs the studies (issue 20): each point-seed of a study is an ordinary job of the store
//! (so the queue, the leases, the replicas, the limits and the child processes apply as
//! they are), linked to its study under the planner's [`JobKey`]; this task only decides
//! which jobs a study needs next and when it is finished.
//!
//! Every replica runs [`spawn`]'s loop: every [`PLAN_EVERY`] it re-plans each unfinished
//! study from the store alone ([`advance`]): the measures of its successful jobs (their
//! `summary.json`) go into the pure planner ([`crate::study::next_step`]), whose jobs not
//! yet stored are inserted, or whose finished table is written into the study's results
//! directory (`studies/{id}/`, [`crate::export::write_atomic`]) before the study is marked
//! successful. Nothing is kept but caches (the parsed study, the measures of a finished
//! job), so a restart, or another replica, continues from the store: a job planned twice at
//! once is stored once (the store's unique `(study_id, study_key)`), a table written twice
//! has the same bytes, and a study's status changes only while it is unfinished.
//!
//! A point whose job fails (or is dismissed by itself) fails the study with that job's
//! error, naming the point; the study's other unfinished jobs are then dismissed. A
//! successful job whose results are gone (retention) fails the study too.

use crate::server::files::{DataDir, ResultFile};
use crate::server::library;
use crate::server::model::{JobRecord, JobStatus, now};
use crate::server::store::{NewJob, StoreResult, StudyJob};
use crate::server::worker::{VERSION_GAP, WorkerCtx};
use crate::study::{JobKey, Measured, PointJob, Results, Step, Study, StudyLimits};
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;
use tokio_util::sync::CancellationToken;
use uuid::Uuid;

/// How often every replica re-plans the unfinished studies.
pub const PLAN_EVERY: Duration = Duration::from_millis(500);

/// What a planner remembers between rounds (only caches: the store is the truth).
#[derive(Default)]
pub struct Memo {
    studies: HashMap<Uuid, Arc<Study>>,
    /// The measures of a successful job (its summary never changes).
    measured: HashMap<Uuid, Measured>,
}

impl Memo {
    fn forget(&mut self, study: Uuid, jobs: &[StudyJob]) {
        self.studies.remove(&study);
        for j in jobs {
            self.measured.remove(&j.snap.rec.id);
        }
    }
}

/// `point 3 (/adhesion/gap_nm = 0.4, seed 7)` for a grid, `evaluation 3 (seed 7)` for a fit.
fn describe(study: &Study, key: JobKey) -> String {
    let seed = study.seed(key.point as usize, key.seed_index);
    match &study.kind {
        crate::study::StudyKind::Grid(g) if (key.point as usize) < g.points() => {
            let at: Vec<String> = study
                .fields()
                .iter()
                .zip(g.point(key.point as usize))
                .map(|(f, x)| format!("{} = {}", f.pointer, crate::math::Brief(x)))
                .collect();
            format!("point {} ({}, seed {seed})", key.point, at.join(", "))
        }
        _ => format!("evaluation {} (seed {seed})", key.point),
    }
}

/// The job of point-seed `job`, ready to insert (admitted as a job is); Err: why not.
pub fn new_job(job: &PointJob, limits: &StudyLimits) -> Result<NewJob, String> {
    let bytes = serde_json::to_vec(&job.job).map_err(|e| e.to_string())?;
    let spec = library::parse_job(&bytes, &limits.job).map_err(|e| e.to_string())?;
    let (total, total_is_estimate) = library::planned_total(&spec);
    Ok(NewJob {
        rec: JobRecord::accepted(Uuid::now_v7(), job.seed, total, total_is_estimate, now()),
        spec: bytes,
        idempotency_key: None,
        max_queued: usize::MAX,
    })
}

/// Inserts the jobs of `batch` not in `stored`; the number inserted, or the first point
/// that could not be admitted (a fit's interior point over the limits).
async fn insert_batch(
    ctx: &WorkerCtx,
    id: Uuid,
    study: &Study,
    limits: &StudyLimits,
    batch: &[PointJob],
    stored: &HashMap<JobKey, Uuid>,
) -> StoreResult<Result<usize, String>> {
    let mut n = 0;
    for pj in batch.iter().filter(|pj| !stored.contains_key(&pj.key)) {
        let job = match new_job(pj, limits) {
            Ok(j) => j,
            Err(e) => return Ok(Err(format!("{}: {e}", describe(study, pj.key)))),
        };
        let key = serde_json::to_string(&pj.key).unwrap_or_default();
        if ctx.store.insert_study_job(job, id, key).await? {
            n += 1;
        }
    }
    if n > 0 {
        // Dismissed (or failed by another replica) while these were inserted: the DELETE
        // read the jobs before them, so they are dismissed here.
        if let Some((rec, _)) = ctx.store.study(id).await?
            && rec.status.is_terminal()
        {
            dismiss_jobs(ctx, &ctx.store.study_jobs(id).await?).await?;
            return Ok(Ok(n));
        }
        ctx.wake.ring();
    }
    Ok(Ok(n))
}

/// Stores `study` and its first jobs (`POST /studies`).
pub async fn submit(
    ctx: &WorkerCtx,
    rec: crate::server::store::StudyRecord,
    study: &Study,
    limits: &StudyLimits,
) -> StoreResult<Result<(), String>> {
    let request = serde_json::to_vec(&study.request).unwrap_or_default();
    let id = rec.id;
    ctx.store.insert_study(rec, request).await?;
    if let Step::Run(batch) = crate::study::next_step(study, &Results::new())
        && let Err(why) = insert_batch(ctx, id, study, limits, &batch, &HashMap::new()).await?
    {
        fail(ctx, id, &[], why.clone()).await?;
        return Ok(Err(why));
    }
    Ok(Ok(()))
}

/// Fails study `id` with `why` and dismisses its unfinished jobs.
async fn fail(ctx: &WorkerCtx, id: Uuid, jobs: &[StudyJob], why: String) -> StoreResult<()> {
    if ctx.store.set_study_status(id, JobStatus::Failed, Some(why.clone()), now()).await? {
        tracing::warn!(study = %id, reason = %why, "study failed");
    }
    dismiss_jobs(ctx, jobs).await
}

/// Dismisses the unfinished jobs among `jobs` (stopping those running here at once; another
/// replica's lease keeper stops its own within a second).
pub async fn dismiss_jobs(ctx: &WorkerCtx, jobs: &[StudyJob]) -> StoreResult<()> {
    for j in jobs.iter().filter(|j| !j.snap.rec.status.is_terminal()) {
        let id = j.snap.rec.id;
        let seen = match ctx.hub.local(id) {
            Some(l) => l.snapshot().rec.version,
            None => j.snap.rec.version + VERSION_GAP,
        };
        if let Some(d) = ctx.store.dismiss(id, now(), seen).await?
            && let Some(live) = ctx.hub.remove(id)
        {
            live.request_stop(crate::server::hub::StopReason::Dismissed);
            live.tx.send_replace(crate::server::model::Snapshot::of(d));
        }
    }
    Ok(())
}

/// The measures in the summary of job `id`.
fn read_measures(data: &DataDir, id: Uuid, study: &Study) -> Result<Measured, String> {
    let path = data.file(id, ResultFile::Summary);
    let bytes = std::fs::read(&path).map_err(|e| format!("its summary is unreadable: {e}"))?;
    let summary: crate::export::Summary =
        serde_json::from_slice(&bytes).map_err(|e| format!("its summary does not read: {e}"))?;
    Ok(Measured::of(&summary, &study.measures))
}

/// One planning round of study `id` (module doc).
pub async fn advance(
    ctx: &WorkerCtx,
    limits: &StudyLimits,
    id: Uuid,
    memo: &mut Memo,
) -> StoreResult<()> {
    let Some((rec, request)) = ctx.store.study(id).await? else {
        memo.forget(id, &[]);
        return Ok(());
    };
    let jobs = ctx.store.study_jobs(id).await?;
    if rec.status.is_terminal() {
        memo.forget(id, &jobs);
        return Ok(());
    }
    let study = match memo.studies.get(&id) {
        Some(s) => s.clone(),
        None => match Study::from_json(&request, limits, crate::rng::fresh_seed) {
            Ok(s) => {
                let s = Arc::new(s);
                memo.studies.insert(id, s.clone());
                s
            }
            Err(e) => {
                return fail(ctx, id, &jobs, format!("the stored study no longer reads: {e}"))
                    .await;
            }
        },
    };
    let mut results = Results::new();
    let mut stored: HashMap<JobKey, Uuid> = HashMap::new();
    let mut started = false;
    for j in &jobs {
        let Ok(key) = serde_json::from_str::<JobKey>(&j.key) else { continue };
        let r = &j.snap.rec;
        stored.insert(key, r.id);
        match r.status {
            JobStatus::Accepted => {}
            JobStatus::Running => started = true,
            JobStatus::Failed | JobStatus::Dismissed => {
                let what = if r.status == JobStatus::Failed { "failed" } else { "was dismissed" };
                let msg = r.message.clone().unwrap_or_default();
                let why = format!("{}: job {} {what}: {msg}", describe(&study, key), r.id);
                return fail(ctx, id, &jobs, why).await;
            }
            JobStatus::Successful => {
                started = true;
                let m = match memo.measured.get(&r.id) {
                    Some(m) => m.clone(),
                    None => match read_measures(&ctx.data, r.id, &study) {
                        Ok(m) => {
                            memo.measured.insert(r.id, m.clone());
                            m
                        }
                        Err(e) => {
                            let why = format!("{}: job {}: {e}", describe(&study, key), r.id);
                            return fail(ctx, id, &jobs, why).await;
                        }
                    },
                };
                results.insert(key, m);
            }
        }
    }
    match crate::study::next_step(&study, &results) {
        Step::Run(batch) => {
            if let Err(why) = insert_batch(ctx, id, &study, limits, &batch, &stored).await? {
                return fail(ctx, id, &jobs, why).await;
            }
            if started && rec.status == JobStatus::Accepted {
                ctx.store.set_study_status(id, JobStatus::Running, None, now()).await?;
            }
        }
        Step::Done { mut table, fit } => {
            let names: HashMap<String, String> =
                stored.iter().map(|(k, j)| (study.point_name(*k), j.to_string())).collect();
            for row in &mut table.rows {
                for j in &mut row.jobs {
                    if let Some(id) = names.get(j) {
                        *j = id.clone();
                    }
                }
            }
            let dir = ctx.data.study_dir(id);
            let s = study.clone();
            let written = tokio::task::spawn_blocking(move || {
                crate::study::write_results(&dir, &s, &table, fit.as_ref())
            })
            .await
            .map_err(|e| e.to_string())
            .and_then(|r| r);
            match written {
                Ok(()) => {
                    if ctx.store.set_study_status(id, JobStatus::Successful, None, now()).await? {
                        tracing::info!(study = %id, jobs = jobs.len(), "study successful");
                    }
                    memo.forget(id, &jobs);
                }
                Err(e) => {
                    return fail(ctx, id, &jobs, format!("could not write its results: {e}")).await;
                }
            }
        }
    }
    Ok(())
}

/// Every replica's planning loop (module doc), until `stop`.
pub fn spawn(
    ctx: Arc<WorkerCtx>,
    limits: StudyLimits,
    stop: CancellationToken,
) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        let mut memo = Memo::default();
        loop {
            match ctx.store.unfinished_studies().await {
                Ok(ids) => {
                    for id in ids {
                        if let Err(e) = advance(&ctx, &limits, id, &mut memo).await {
                            tracing::warn!(study = %id, error = %e, "could not plan the study; retrying");
                        }
                    }
                }
                Err(e) => tracing::warn!(error = %e, "could not list the studies; retrying"),
            }
            tokio::select! {
                () = tokio::time::sleep(PLAN_EVERY) => {}
                () = stop.cancelled() => return,
            }
        }
    })
}
