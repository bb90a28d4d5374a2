//! Operations: liveness, readiness, Prometheus metrics, the API definition.

use crate::server::error::ApiError;
use crate::server::model::JobStatus;
use crate::server::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};
use std::sync::atomic::Ordering;

/// The API definition, served as is.
pub const OPENAPI_YAML: &str = include_str!("../../../openapi.yaml");

/// `GET /health`: the process answers.
pub async fn health() -> Json<Value> {
    Json(json!({"status": "ok"}))
}

/// `GET /ready`: the store (the database) answers and every worker thread is alive.
pub async fn ready(State(st): State<AppState>) -> Result<Json<Value>, ApiError> {
    if st.is_shutting_down() {
        return Err(ApiError::ShuttingDown);
    }
    st.store.ping().await?;
    // The service cannot take jobs: submissions are 507 and the queue does not move.
    if let Some(why) = st.workers.disk.short() {
        return Err(ApiError::NotReady(why));
    }
    let alive = st.workers.alive.load(Ordering::SeqCst);
    if alive < st.worker_count {
        return Err(ApiError::NotReady(format!("{alive} of {} workers alive", st.worker_count)));
    }
    Ok(Json(json!({
        "status": "ready",
        "workers": alive,
        "busy": st.workers.busy.load(Ordering::SeqCst),
        "queued": queued(&st).await?,
        "database": st.store.kind(),
        "replica": st.workers.replica,
        "limits": {
            "max_job_memory_bytes": st.memory.max_job_memory_bytes,
            "job_address_space_bytes": st.memory.address_space_bytes,
            "inherited_address_space_bytes": st.memory.inherited_address_space_bytes,
            "lowered_by_inherited_limit": st.memory.lowered,
        },
    })))
}

/// Jobs waiting in the queue (of every replica, with a shared store).
async fn queued(st: &AppState) -> Result<u64, ApiError> {
    let counts = st.store.count_by_status().await?;
    Ok(counts.iter().find(|(s, _)| *s == JobStatus::Accepted).map_or(0, |(_, n)| *n))
}

/// `GET /metrics`: Prometheus text format.
pub async fn metrics(State(st): State<AppState>) -> Result<Response, ApiError> {
    let counts = st.store.count_by_status().await?;
    for s in JobStatus::ALL {
        let n = counts.iter().find(|(k, _)| *k == s).map_or(0, |(_, n)| *n);
        metrics::gauge!("powderbed_jobs", "status" => s.as_str()).set(n as f64);
    }
    let waiting = counts.iter().find(|(s, _)| *s == JobStatus::Accepted).map_or(0, |(_, n)| *n);
    metrics::gauge!("powderbed_queue_depth").set(waiting as f64);
    metrics::gauge!("powderbed_workers_busy").set(st.workers.busy.load(Ordering::SeqCst) as f64);
    let mut resp = st.metrics.render().into_response();
    resp.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    Ok(resp)
}

/// `GET /openapi.yaml`.
pub async fn openapi() -> Response {
    let mut resp = OPENAPI_YAML.into_response();
    resp.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static("application/yaml"));
    resp
}
