//! `/jobs`: submit, poll, list, dismiss.

use super::stored_file::none_match;
use crate::server::error::ApiError;
use crate::server::library;
use crate::server::model::{JobRecord, JobStatus, Snapshot, now};
use crate::server::state::{AppState, parse_id};
use crate::server::store::{Inserted, ListQuery, NewJob};
use crate::server::worker::VERSION_GAP;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};
use uuid::Uuid;

/// Longest accepted `Idempotency-Key`.
const MAX_KEY_LEN: usize = 255;

/// `POST /jobs`: the job as JSON, or `multipart/form-data` with the job (part `job`) and
/// its drops as CSV (part `drops`, `powderbed run --drops`'s file).
pub async fn create(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    if let Some(boundary) = multipart_boundary(&headers) {
        let body = readable_body(&st, body)?;
        let job = super::upload::job_with_drops(&body, boundary, &st.workers.limits).await?;
        return submit(&st, &headers, job).await;
    }
    let body = checked_body(&st, &headers, body)?;
    submit(&st, &headers, body.to_vec()).await
}

/// The boundary of a `multipart/form-data` body.
fn multipart_boundary(headers: &HeaderMap) -> Option<String> {
    let ct = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok())?;
    let essence = ct.split(';').next().unwrap_or("").trim();
    if !essence.eq_ignore_ascii_case("multipart/form-data") {
        return None;
    }
    multer::parse_boundary(ct).ok()
}

/// `POST /processes/deposition/execution` with `{"inputs": <job>}`.
pub async fn execute(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = checked_body(&st, &headers, body)?;
    let job = execute_inputs(&body, "an execute request carries the job as `inputs`")?;
    // The problems of the job, located in the request sent: under `/inputs`.
    submit(&st, &headers, job).await.map_err(|e| match e {
        ApiError::Invalid(errs) => ApiError::Invalid(under_inputs(errs)),
        e => e,
    })
}

/// The `inputs` of an OGC execute request `body`, as JSON bytes; `missing` is the problem
/// when it has none.
pub(super) fn execute_inputs(body: &[u8], missing: &str) -> Result<Vec<u8>, ApiError> {
    let v: Value =
        serde_json::from_slice(body).map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    let Some(inputs) = v.get("inputs") else {
        return Err(ApiError::Invalid(vec![crate::jobspec::FieldError {
            pointer: "/inputs".into(),
            detail: missing.into(),
        }]));
    };
    serde_json::to_vec(inputs).map_err(|e| ApiError::Internal(e.to_string()))
}

/// Problems of an execute request's `inputs`, located in the request sent (`/inputs/...`).
pub(super) fn under_inputs(
    errs: Vec<crate::jobspec::FieldError>,
) -> Vec<crate::jobspec::FieldError> {
    errs.into_iter()
        .map(|f| crate::jobspec::FieldError { pointer: format!("/inputs{}", f.pointer), ..f })
        .collect()
}

/// Content type and size checks shared by both submissions.
pub(super) fn checked_body(
    st: &AppState,
    headers: &HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Bytes, ApiError> {
    if st.is_shutting_down() {
        return Err(ApiError::ShuttingDown);
    }
    let ct = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("");
    let essence = ct.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    if essence != "application/json" && !essence.ends_with("+json") {
        return Err(ApiError::UnsupportedMediaType);
    }
    readable_body(st, body)
}

/// The body, or why it could not be read (over `body_limit_bytes`: 413).
fn readable_body(st: &AppState, body: Result<Bytes, BytesRejection>) -> Result<Bytes, ApiError> {
    if st.is_shutting_down() {
        return Err(ApiError::ShuttingDown);
    }
    body.map_err(|r| {
        if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::PayloadTooLarge(st.settings.body_limit_bytes)
        } else {
            ApiError::BadRequest(r.body_text())
        }
    })
}

async fn submit(st: &AppState, headers: &HeaderMap, body: Vec<u8>) -> Result<Response, ApiError> {
    let key = match headers.get("idempotency-key") {
        None => None,
        Some(v) => match v.to_str() {
            Ok(k) if !k.is_empty() && k.len() <= MAX_KEY_LEN => Some(k.to_string()),
            _ => {
                return Err(ApiError::BadRequest(format!(
                    "Idempotency-Key must be 1 to {MAX_KEY_LEN} visible ASCII characters"
                )));
            }
        },
    };
    // A retry is answered before anything else, even when the queue has filled since.
    if let Some(k) = &key
        && let Some((rec, spec)) = st.store.by_idempotency_key(k.clone()).await?
    {
        return replay(st, rec, &spec, &body).await;
    }
    let spec = library::parse_job(&body, &st.workers.limits)?;
    // Refused before it runs, not after: the results must fit, above the volume's floor.
    if let Some(why) = st.workers.disk.refuse(library::disk_bytes(&spec)) {
        metrics::counter!("powderbed_jobs_rejected_total", "reason" => "disk").increment(1);
        tracing::warn!(reason = %why, "job refused: insufficient storage");
        return Err(ApiError::InsufficientStorage(why));
    }
    let (total, total_is_estimate) = library::planned_total(&spec);
    let seed = spec.seed.unwrap_or_else(crate::rng::fresh_seed);
    let rec = JobRecord::accepted(Uuid::now_v7(), seed, total, total_is_estimate, now());
    // The store counts the waiting jobs (of every replica) and inserts in one step, so a
    // refused job (503) leaves no trace and an accepted one is queued.
    let job = NewJob {
        rec: rec.clone(),
        spec: body.clone(),
        idempotency_key: key,
        max_queued: st.settings.max_queued,
    };
    match st.store.insert(job).await? {
        Inserted::Created(rec) => {
            st.workers.wake.ring();
            metrics::counter!("powderbed_jobs_submitted_total").increment(1);
            tracing::info!(job = %rec.id, seed, total, "job accepted");
            Ok(created(Snapshot::of(rec)))
        }
        Inserted::Existing(rec, spec) => replay(st, rec, &spec, &body).await,
        Inserted::QueueFull => {
            metrics::counter!("powderbed_jobs_rejected_total", "reason" => "queue_full")
                .increment(1);
            st.shed.refused(st.settings.max_queued);
            Err(ApiError::QueueFull)
        }
    }
}

/// The answer to a retried POST: the same job, if the same request.
async fn replay(
    st: &AppState,
    rec: JobRecord,
    stored: &[u8],
    body: &[u8],
) -> Result<Response, ApiError> {
    if stored != body {
        return Err(ApiError::IdempotencyKeyReused);
    }
    let snap = st.snapshot(rec.id).await.unwrap_or_else(|_| Snapshot::of(rec));
    let mut resp = created(snap);
    resp.headers_mut().insert("idempotent-replayed", HeaderValue::from_static("true"));
    Ok(resp)
}

fn created(snap: Snapshot) -> Response {
    let loc = format!("/jobs/{}", snap.rec.id);
    let mut resp = status_response(&snap, StatusCode::CREATED);
    if let Ok(v) = HeaderValue::from_str(&loc) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    resp
}

/// A status document with its weak ETag and, until the job ends, `Retry-After`.
pub fn status_response(snap: &Snapshot, code: StatusCode) -> Response {
    let mut resp = (code, axum::Json(snap.status_doc())).into_response();
    status_headers(resp.headers_mut(), snap);
    resp
}

fn etag(snap: &Snapshot) -> String {
    format!("W/\"{}-{}\"", snap.rec.id.simple(), snap.rec.version)
}

fn status_headers(h: &mut HeaderMap, snap: &Snapshot) {
    if let Ok(v) = HeaderValue::from_str(&etag(snap)) {
        h.insert(header::ETAG, v);
    }
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    if !snap.rec.status.is_terminal() {
        let secs = if snap.rec.status == JobStatus::Running { 1 } else { 2 };
        h.insert(header::RETRY_AFTER, HeaderValue::from(secs));
    }
}

/// `GET /jobs/{id}`.
pub async fn get(
    State(st): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let snap = st.snapshot(parse_id(&id)?).await?;
    if none_match(&headers, &etag(&snap)) {
        let mut resp = StatusCode::NOT_MODIFIED.into_response();
        status_headers(resp.headers_mut(), &snap);
        return Ok(resp);
    }
    Ok(status_response(&snap, StatusCode::OK))
}

/// `GET /jobs?status=a,b&limit=N&after=ID`.
pub async fn list(
    State(st): State<AppState>,
    Query(params): Query<Vec<(String, String)>>,
) -> Result<Response, ApiError> {
    let mut q = ListQuery { statuses: Vec::new(), limit: 20, after: None };
    for (k, v) in &params {
        match k.as_str() {
            "status" => {
                for s in v.split(',').filter(|s| !s.is_empty()) {
                    q.statuses
                        .push(JobStatus::parse(s).ok_or_else(|| {
                            ApiError::BadRequest(format!("unknown status `{s}`"))
                        })?);
                }
            }
            "limit" => {
                q.limit = v
                    .parse()
                    .ok()
                    .filter(|n| (1..=1000).contains(n))
                    .ok_or_else(|| ApiError::BadRequest("limit must be 1 to 1000".into()))?;
            }
            "after" => {
                q.after = Some(
                    Uuid::parse_str(v)
                        .map_err(|_| ApiError::BadRequest("after must be a job id".into()))?,
                );
            }
            _ => {}
        }
    }
    let limit = q.limit as usize;
    let mut recs = st.store.list(ListQuery { limit: q.limit + 1, ..q.clone() }).await?;
    let more = recs.len() > limit;
    recs.truncate(limit);
    // A job running here shows its live progress (ahead of the store by under a second).
    let jobs: Vec<Value> = recs
        .into_iter()
        .map(|stored| match st.hub.local(stored.rec.id) {
            Some(live)
                if stored.rec.status == JobStatus::Running
                    && live.snapshot().rec.version >= stored.rec.version =>
            {
                live.snapshot().status_doc()
            }
            _ => stored.status_doc(),
        })
        .collect();
    let statuses: Vec<&str> = q.statuses.iter().map(|s| s.as_str()).collect();
    let mut query = format!("limit={limit}");
    if !statuses.is_empty() {
        query.push_str(&format!("&status={}", statuses.join(",")));
    }
    let mut self_q = query.clone();
    if let Some(a) = q.after {
        self_q.push_str(&format!("&after={a}"));
    }
    let mut links = vec![json!({"href": format!("/jobs?{self_q}"), "rel": "self",
                                "type": "application/json"})];
    if more && let Some(last) = jobs.last().and_then(|j| j["jobID"].as_str()) {
        links.push(json!({"href": format!("/jobs?{query}&after={last}"), "rel": "next",
                          "type": "application/json"}));
    }
    Ok(axum::Json(json!({"jobs": jobs, "links": links})).into_response())
}

/// `DELETE /jobs/{id}`: dismiss a queued or running job, remove a finished one.
pub async fn dismiss(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    // Two rounds at most: a job can finish between the read and the dismissal.
    for _ in 0..2 {
        let Some(rec) = st.store.get(id).await? else {
            return Err(ApiError::NoSuchJob);
        };
        if !rec.status.is_terminal() {
            // The new version must be above any the job has shown: the live one if it runs
            // here; if it runs elsewhere, its replica's live version runs ahead of the
            // store's by less than VERSION_GAP.
            let seen = match st.hub.local(id) {
                Some(l) => l.snapshot().rec.version,
                None if rec.status == JobStatus::Running => rec.version + VERSION_GAP,
                None => 0,
            };
            let Some(d) = st.store.dismiss(id, now(), seen).await? else {
                continue;
            };
            // Running here: stopped at once. Elsewhere: its replica's lease keeper finds the
            // claim gone within a second and stops it there.
            if let Some(live) = st.hub.remove(id) {
                live.request_stop(crate::server::hub::StopReason::Dismissed);
                live.tx.send_replace(Snapshot::of(d.clone()));
            }
            tracing::info!(job = %id, was = rec.status.as_str(), "job dismissed");
            return Ok(status_response(&Snapshot::of(d), StatusCode::OK));
        }
        st.data
            .remove_off_runtime(id)
            .await
            .map_err(|e| ApiError::StoreUnavailable(format!("removing results: {e}")))?;
        st.store.delete(id).await?;
        tracing::info!(job = %id, "job removed with its results");
        let mut gone = rec;
        gone.status = JobStatus::Dismissed;
        gone.message = Some("removed with its results".into());
        gone.version += 1;
        gone.updated = now();
        return Ok(status_response(&Snapshot::of(gone), StatusCode::OK));
    }
    Err(ApiError::Internal("job state changed twice during DELETE".into()))
}
