//! `/studies`: submit, poll, follow, cancel a study and read its results (issue 20;
//! `docs/service.md`, "Studies"). The jobs are the store's and the planning is
//! `study_driver`'s; these handlers only read and change the store.
//!
//! A study's status uses the jobs' vocabulary: `accepted` (no job of it has started),
//! `running`, `successful` (its table written), `failed` (the point whose job failed, and
//! why), `dismissed` (by `DELETE`). Its results are files of `studies/{id}/`, served through
//! `stored_file` once it is successful: `study.csv` and `study.json` (the same rows),
//! `fit.json` for a fit, `figures/study.svg|png`.

use super::stored_file::{Served, serve};
use crate::server::accept::{self, Offer};
use crate::server::error::ApiError;
use crate::server::model::{JobStatus, STUDY_PROCESS_ID, now, rfc3339};
use crate::server::state::AppState;
use crate::server::store::{StudyJob, StudyRecord};
use crate::server::study_driver;
use crate::study::{JobKey, Study};
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};
use std::convert::Infallible;
use std::time::Duration;
use uuid::Uuid;

/// How often a study's event stream looks at the store.
const EVENTS_EVERY: Duration = Duration::from_millis(500);

fn parse_study_id(s: &str) -> Result<Uuid, ApiError> {
    Uuid::parse_str(s).map_err(|_| ApiError::NoSuchStudy)
}

/// The study and its jobs, the running ones with their live progress if they run here.
async fn load(st: &AppState, id: Uuid) -> Result<(StudyRecord, Vec<StudyJob>), ApiError> {
    let Some((rec, _)) = st.store.study(id).await? else {
        return Err(ApiError::NoSuchStudy);
    };
    let mut jobs = st.store.study_jobs(id).await?;
    for j in &mut jobs {
        if j.snap.rec.status == JobStatus::Running
            && let Some(live) = st.hub.local(j.snap.rec.id)
        {
            let snap = live.snapshot();
            if snap.rec.version >= j.snap.rec.version {
                j.snap = snap;
            }
        }
    }
    Ok((rec, jobs))
}

/// The status document of a study: its status, its progress over all its jobs stored so
/// far (a grid stores them all at once; a fit one evaluation at a time), the count of its
/// jobs by status, and links to its jobs (each with its status and progress, for the
/// page's table of points) and results.
///
/// An accepted study one of whose jobs has started is shown `running` at once (the planner
/// stores that within [`crate::server::study_driver::PLAN_EVERY`]).
fn status_doc(rec: &StudyRecord, jobs: &[StudyJob]) -> Value {
    let base = format!("/studies/{}", rec.id);
    let status = if rec.status == JobStatus::Accepted
        && jobs.iter().any(|j| j.snap.rec.status != JobStatus::Accepted)
    {
        JobStatus::Running
    } else {
        rec.status
    };
    let progress = if rec.status == JobStatus::Successful {
        100
    } else if jobs.is_empty() {
        0
    } else {
        let sum: u64 = jobs.iter().map(|j| u64::from(j.snap.progress())).sum();
        (sum / jobs.len() as u64).min(99)
    };
    let mut counts = serde_json::Map::new();
    for s in JobStatus::ALL {
        let n = jobs.iter().filter(|j| j.snap.rec.status == s).count();
        counts.insert(s.as_str().into(), json!(n));
    }
    let mut links = vec![
        json!({"href": base, "rel": "self", "type": "application/json", "title": "this study"}),
        json!({"href": format!("{base}/events"), "rel": "events", "type": "text/event-stream",
               "title": "status events"}),
        json!({"href": format!("{base}/results"), "rel": "results", "type": "application/json",
               "title": "results"}),
    ];
    for j in jobs {
        let title = match serde_json::from_str::<JobKey>(&j.key) {
            Ok(k) => format!("point {}, seed {} of it", k.point, k.seed_index),
            Err(_) => j.key.clone(),
        };
        links.push(json!({"href": format!("/jobs/{}", j.snap.rec.id), "rel": "item",
                          "type": "application/json", "title": title,
                          "status": j.snap.rec.status.as_str(),
                          "progress": j.snap.progress()}));
    }
    let message = rec.message.clone().unwrap_or_else(|| {
        match status {
            JobStatus::Accepted => "queued",
            JobStatus::Running => "running its jobs",
            JobStatus::Successful => "finished: the table is ready",
            JobStatus::Failed => "failed",
            JobStatus::Dismissed => "dismissed",
        }
        .into()
    });
    json!({
        "studyID": rec.id.to_string(),
        "processID": STUDY_PROCESS_ID,
        "type": "study",
        "status": status.as_str(),
        "message": message,
        "progress": progress,
        "jobs": counts,
        "created": rfc3339(rec.created),
        "updated": rfc3339(rec.updated),
        "links": links,
    })
}

fn status_response(doc: Value, code: StatusCode, terminal: bool) -> Response {
    let mut resp = (code, axum::Json(doc)).into_response();
    let h = resp.headers_mut();
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    if !terminal {
        h.insert(header::RETRY_AFTER, HeaderValue::from(2));
    }
    resp
}

/// `POST /studies`: the study as JSON. Every point is admitted as a job before anything is
/// stored (422 naming the pointer of each problem); then the study and its first jobs.
pub async fn create(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = super::jobs::checked_body(&st, &headers, body)?;
    submit(&st, &body).await
}

/// `POST /processes/study/execution`: the OGC API - Processes execute request, the study as
/// its `inputs` (`{"inputs": STUDY}`; other members, such as OWSLib's `"response":
/// "document"`, are ignored). Answered as `POST /studies` is (201, `Location:
/// /studies/{id}`, the study's status), the problems located under `/inputs`.
pub async fn execute(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = super::jobs::checked_body(&st, &headers, body)?;
    let inputs =
        super::jobs::execute_inputs(&body, "an execute request carries the study as `inputs`")
            .map_err(|e| match e {
                ApiError::Invalid(errs) => ApiError::InvalidStudy(errs),
                e => e,
            })?;
    submit(&st, &inputs).await.map_err(|e| match e {
        ApiError::InvalidStudy(errs) => ApiError::InvalidStudy(super::jobs::under_inputs(errs)),
        e => e,
    })
}

/// Admits and stores the study `body` (its JSON) and answers its status (201).
async fn submit(st: &AppState, body: &[u8]) -> Result<Response, ApiError> {
    let limits = st.settings.study_limits(&st.workers.limits);
    let study = Study::from_json(body, &limits, crate::rng::fresh_seed).map_err(|e| match e {
        crate::jobspec::SpecError::Invalid(v) => ApiError::InvalidStudy(v.0),
        e => ApiError::from(e),
    })?;
    // Refused before it runs, as a job is: every job's results must fit, above the floor.
    let need = crate::study::disk_bytes(&study, &limits.job);
    if let Some(why) = st.workers.disk.refuse_for(need, "the study's jobs'") {
        metrics::counter!("powderbed_studies_rejected_total", "reason" => "disk").increment(1);
        tracing::warn!(reason = %why, "study refused: insufficient storage");
        return Err(ApiError::InsufficientStorage(why));
    }
    let t = now();
    let rec = StudyRecord {
        id: Uuid::now_v7(),
        status: JobStatus::Accepted,
        message: None,
        created: t,
        updated: t,
    };
    let id = rec.id;
    if let Err(why) = study_driver::submit(&st.workers, rec, &study, &limits).await? {
        tracing::warn!(study = %id, reason = %why, "study failed at submission");
    }
    tracing::info!(study = %id, jobs_at_most = study.max_jobs(), "study accepted");
    let (rec, jobs) = load(st, id).await?;
    let mut resp =
        status_response(status_doc(&rec, &jobs), StatusCode::CREATED, rec.status.is_terminal());
    if let Ok(v) = HeaderValue::from_str(&format!("/studies/{id}")) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    Ok(resp)
}

/// `GET /studies/{id}`.
pub async fn get(State(st): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let (rec, jobs) = load(&st, parse_study_id(&id)?).await?;
    Ok(status_response(status_doc(&rec, &jobs), StatusCode::OK, rec.status.is_terminal()))
}

/// `GET /studies/{id}/events`: a `status` event with the whole document first and whenever
/// it changes (looked at every [`EVENTS_EVERY`]), then the terminal event (`successful`,
/// `failed`, `dismissed`) and the end of the stream; `id:` counts the events.
pub async fn events(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_study_id(&id)?;
    let (rec, jobs) = load(&st, id).await?;
    let (tx, out) = tokio::sync::mpsc::channel::<Result<Event, Infallible>>(16);
    tokio::spawn(async move {
        let mut doc = status_doc(&rec, &jobs);
        let mut n = 0u64;
        let mut sent: Option<Value> = None;
        loop {
            if sent.as_ref() != Some(&doc) {
                n += 1;
                let ev = Event::default().event("status").id(n.to_string()).data(doc.to_string());
                if tx.send(Ok(ev)).await.is_err() {
                    return;
                }
                let status = doc["status"].as_str().unwrap_or("").to_string();
                if JobStatus::parse(&status).is_some_and(|s| s.is_terminal()) {
                    let ev = Event::default().event(status).id(n.to_string()).data(doc.to_string());
                    let _ = tx.send(Ok(ev)).await;
                    return;
                }
                sent = Some(doc.clone());
            }
            tokio::select! {
                () = tokio::time::sleep(EVENTS_EVERY) => {}
                () = st.shutdown.cancelled() => return,
                () = tx.closed() => return,
            }
            match load(&st, id).await {
                Ok((rec, jobs)) => doc = status_doc(&rec, &jobs),
                Err(_) => return,
            }
        }
    });
    let sse = Sse::new(tokio_stream::wrappers::ReceiverStream::new(out))
        .keep_alive(KeepAlive::new().interval(Duration::from_secs(15)));
    let mut resp = sse.into_response();
    let h = resp.headers_mut();
    h.insert("x-accel-buffering", HeaderValue::from_static("no"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache, no-transform"));
    Ok(resp)
}

/// `DELETE /studies/{id}`: an unfinished study is dismissed with every unfinished job of it
/// (as `DELETE /jobs/{id}` dismisses one); a finished one is removed with every job of it
/// and all their results.
pub async fn dismiss(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_study_id(&id)?;
    let (rec, _) = load(&st, id).await?;
    if !rec.status.is_terminal()
        && st
            .store
            .set_study_status(id, JobStatus::Dismissed, Some("dismissed by request".into()), now())
            .await?
    {
        // Read after the status changed: a planner that inserts jobs after this read finds
        // the study finished and dismisses them itself (`study_driver`).
        let jobs = st.store.study_jobs(id).await?;
        study_driver::dismiss_jobs(&st.workers, &jobs).await?;
        tracing::info!(study = %id, jobs = jobs.len(), "study dismissed");
        let (rec, jobs) = load(&st, id).await?;
        return Ok(status_response(status_doc(&rec, &jobs), StatusCode::OK, true));
    }
    // Finished (or finished meanwhile): removed with its jobs and every result.
    let jobs = st.store.study_jobs(id).await?;
    study_driver::dismiss_jobs(&st.workers, &jobs).await?;
    for j in &jobs {
        st.data
            .remove_off_runtime(j.snap.rec.id)
            .await
            .map_err(|e| ApiError::StoreUnavailable(format!("removing results: {e}")))?;
        st.store.delete(j.snap.rec.id).await?;
    }
    let dir = st.data.study_dir(id);
    tokio::task::spawn_blocking(move || match std::fs::remove_dir_all(&dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    })
    .await
    .map_err(|e| ApiError::Internal(e.to_string()))?
    .map_err(|e| ApiError::StoreUnavailable(format!("removing the study's results: {e}")))?;
    st.store.delete_study(id).await?;
    tracing::info!(study = %id, jobs = jobs.len(), "study removed with its jobs and results");
    let mut gone = rec;
    gone.status = JobStatus::Dismissed;
    gone.message = Some("removed with its jobs and results".into());
    gone.updated = now();
    Ok(status_response(status_doc(&gone, &[]), StatusCode::OK, true))
}

/// The study's results may be served, else why not (the jobs' problems).
async fn ready(st: &AppState, id: Uuid) -> Result<(), ApiError> {
    let Some((rec, _)) = st.store.study(id).await? else {
        return Err(ApiError::NoSuchStudy);
    };
    match rec.status {
        JobStatus::Successful => Ok(()),
        JobStatus::Failed => Err(ApiError::JobFailed(rec.message.unwrap_or_default())),
        JobStatus::Dismissed => Err(ApiError::JobDismissed),
        JobStatus::Accepted | JobStatus::Running => Err(ApiError::ResultNotReady),
    }
}

/// The files of a successful study's results: `(path under its directory, media type)`.
const FILES: [(&str, &str); 5] = [
    ("study.csv", "text/csv"),
    ("study.json", "application/json"),
    ("fit.json", "application/json"),
    ("figures/study.svg", "image/svg+xml"),
    ("figures/study.png", "image/png"),
];

async fn serve_file(
    st: &AppState,
    id: Uuid,
    name: &str,
    headers: &HeaderMap,
) -> Result<Response, ApiError> {
    ready(st, id).await?;
    let Some((_, media_type)) = FILES.iter().find(|(f, _)| *f == name) else {
        return Err(ApiError::NotFound);
    };
    let path = st.data.study_dir(id).join(name);
    if !path.exists() {
        // `fit.json` of a grid.
        return Err(ApiError::NotFound);
    }
    let file = name.rsplit('/').next().unwrap_or(name);
    let served = Served {
        path,
        tag_name: format!("study/{name}"),
        media_type,
        disposition: format!("inline; filename=\"study-{}-{file}\"", id.simple()),
    };
    serve(id, served, headers).await
}

/// `GET /studies/{id}/results`: links to its files.
pub async fn index(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_study_id(&id)?;
    ready(&st, id).await?;
    let dir = st.data.study_dir(id);
    let links: Vec<Value> = FILES
        .iter()
        .filter(|(f, _)| dir.join(f).exists())
        .map(|(f, ty)| {
            json!({"href": format!("/studies/{id}/results/{f}"), "rel": "item", "type": ty,
                   "title": *f})
        })
        .collect();
    Ok(axum::Json(json!({"studyID": id.to_string(), "links": links})).into_response())
}

/// `GET /studies/{id}/results/study?f=json|csv`: the table, by `?f=` then `Accept`
/// (`accept::preferred`; JSON first).
pub async fn table(
    State(st): State<AppState>,
    Path(id): Path<String>,
    uri: Uri,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_study_id(&id)?;
    let offers = [Offer::new("json", "application/json"), Offer::new("csv", "text/csv")];
    let f = accept::format_param(uri.query());
    let chosen = accept::preferred(&headers, f.as_deref(), &offers)?;
    let name = if chosen.name == "csv" { "study.csv" } else { "study.json" };
    serve_file(&st, id, name, &headers).await
}

/// `GET /studies/{id}/results/{file}` (`study.csv`, `study.json`, `fit.json`).
pub async fn file(
    State(st): State<AppState>,
    Path((id, file)): Path<(String, String)>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    serve_file(&st, parse_study_id(&id)?, &file, &headers).await
}

/// `GET /studies/{id}/results/figures/{file}` (`study.svg`, `study.png`).
pub async fn figure(
    State(st): State<AppState>,
    Path((id, file)): Path<(String, String)>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_study_id(&id)?;
    if file != "study.svg" && file != "study.png" {
        return Err(ApiError::NoSuchFigure(format!(
            "`{file}`: a study has study.svg and study.png"
        )));
    }
    serve_file(&st, id, &format!("figures/{file}"), &headers).await
}
