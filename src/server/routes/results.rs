//! `/jobs/{id}/results...`: the stored files of a finished job, streamed from disk.
//!
//! Every body is a file of the job's results directory, so each has a `Content-Length` and a
//! strong `ETag` (job id, file name, size, modification time: the files never change once
//! published). When the client accepts gzip the body may be compressed on the fly, so the tag
//! is sent weak: a strong tag must not label two different byte streams.

use crate::server::error::ApiError;
use crate::server::files::ResultFile;
use crate::server::model::JobStatus;
use crate::server::routes::jobs::none_match;
use crate::server::state::{AppState, parse_id};
use axum::body::Body;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};
use std::hash::{Hash, Hasher};
use tokio_util::io::ReaderStream;
use uuid::Uuid;

/// Read size of a streamed file.
const CHUNK: usize = 64 * 1024;

/// Query of the result endpoints.
#[derive(Debug, Default, Deserialize)]
pub struct ResultQuery {
    /// `csv` or `json`; overrides `Accept`.
    f: Option<String>,
    /// `z` or `x` (porosity CSV only).
    axis: Option<String>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Csv,
    Json,
}

/// The job's results may be served, else the error that says why not.
async fn ready(st: &AppState, id: Uuid) -> Result<(), ApiError> {
    let snap = st.snapshot(id).await?;
    match snap.rec.status {
        JobStatus::Successful => Ok(()),
        JobStatus::Failed => Err(ApiError::JobFailed(snap.rec.message.unwrap_or_default())),
        JobStatus::Dismissed => Err(ApiError::JobDismissed),
        JobStatus::Accepted | JobStatus::Running => Err(ApiError::ResultNotReady),
    }
}

/// The format asked for: `?f=` first, then `Accept`, else `default`.
fn negotiate(q: &ResultQuery, headers: &HeaderMap, default: Format) -> Result<Format, ApiError> {
    if let Some(f) = &q.f {
        return match f.as_str() {
            "csv" => Ok(Format::Csv),
            "json" => Ok(Format::Json),
            _ => Err(ApiError::BadRequest(format!("f must be csv or json, not `{f}`"))),
        };
    }
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return Ok(default);
    };
    // First listed type we serve, ignoring q-values (clients here list one type).
    for t in accept.split(',') {
        let t = t.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
        match t.as_str() {
            "text/csv" => return Ok(Format::Csv),
            "application/json" => return Ok(Format::Json),
            "*/*" | "text/*" | "application/*" | "" => return Ok(default),
            _ => {}
        }
    }
    Err(ApiError::NotAcceptable("text/csv, application/json"))
}

/// `GET /jobs/{id}/results`: the summary inline plus links to every result.
pub async fn index(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    ready(&st, id).await?;
    let path = st.data.file(id, ResultFile::Summary);
    let bytes = tokio::fs::read(&path).await.map_err(|e| missing(id, e))?;
    let summary: Value = serde_json::from_slice(&bytes)
        .map_err(|e| ApiError::Internal(format!("summary.json of {id}: {e}")))?;
    let base = format!("/jobs/{id}/results");
    let link = |href: String, ty: &str, title: &str| json!({"href": href, "rel": "item", "type": ty, "title": title});
    let links = vec![
        json!({"href": base, "rel": "self", "type": "application/json"}),
        json!({"href": format!("/jobs/{id}"), "rel": "up", "type": "application/json"}),
        link(format!("{base}/packing?f=csv"), "text/csv", "packing (CSV)"),
        link(format!("{base}/packing?f=json"), "application/json", "packing (JSON)"),
        link(format!("{base}/porosity"), "application/json", "porosity profiles (JSON)"),
        link(format!("{base}/porosity?f=csv&axis=z"), "text/csv", "porosity along z (CSV)"),
        link(format!("{base}/porosity?f=csv&axis=x"), "text/csv", "porosity along x (CSV)"),
    ];
    Ok(axum::Json(json!({"jobID": id.to_string(), "summary": summary, "links": links}))
        .into_response())
}

/// `GET /jobs/{id}/results/packing` (CSV or JSON).
pub async fn packing(
    State(st): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<ResultQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let file = match negotiate(&q, &headers, Format::Csv)? {
        Format::Csv => ResultFile::PackingCsv,
        Format::Json => ResultFile::PackingJson,
    };
    ready(&st, id).await?;
    serve_file(&st, id, file, &headers).await
}

/// `GET /jobs/{id}/results/porosity` (JSON, or CSV along `axis`).
pub async fn porosity(
    State(st): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<ResultQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let file = match negotiate(&q, &headers, Format::Json)? {
        Format::Json => ResultFile::PorosityJson,
        Format::Csv => match q.axis.as_deref().unwrap_or("z") {
            "z" => ResultFile::PorosityZ,
            "x" => ResultFile::PorosityX,
            a => {
                return Err(ApiError::BadRequest(format!("axis must be z or x, not `{a}`")));
            }
        },
    };
    ready(&st, id).await?;
    serve_file(&st, id, file, &headers).await
}

fn missing(id: Uuid, e: std::io::Error) -> ApiError {
    // The store says successful but the file is gone: someone removed the data directory.
    ApiError::Internal(format!("results of {id} unreadable: {e}"))
}

/// Streams one stored file with `Content-Length` and an `ETag`, answering `If-None-Match`.
async fn serve_file(
    st: &AppState,
    id: Uuid,
    file: ResultFile,
    headers: &HeaderMap,
) -> Result<Response, ApiError> {
    let path = st.data.file(id, file);
    let f = tokio::fs::File::open(&path).await.map_err(|e| missing(id, e))?;
    let meta = f.metadata().await.map_err(|e| missing(id, e))?;
    let mtime = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (id, file.name(), meta.len(), mtime).hash(&mut h);
    let gzip_ok = headers
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.contains("gzip"));
    let tag = format!("{}\"{:016x}\"", if gzip_ok { "W/" } else { "" }, h.finish());
    let mut resp = if none_match(headers, &tag) {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        let body = Body::from_stream(ReaderStream::with_capacity(f, CHUNK));
        let mut r = Response::new(body);
        r.headers_mut().insert(header::CONTENT_LENGTH, HeaderValue::from(meta.len()));
        r.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(file.media_type()));
        r
    };
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&tag) {
        h.insert(header::ETAG, v);
    }
    if let Ok(v) = HeaderValue::from_str(&format!("inline; filename=\"{}\"", file.name())) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    h.insert(header::VARY, HeaderValue::from_static("accept, accept-encoding"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("private, max-age=0"));
    Ok(resp)
}
