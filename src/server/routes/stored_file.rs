//! Serving a stored file of a finished job: whether the job's results may be served
//! ([`ready`]), the file's tag ([`file_tag`]), conditional requests ([`none_match`]) and the
//! response with its headers ([`respond`], [`serve`]). `results.rs`, `figures.rs` and
//! `subset.rs` serve through here; it imports none of them.
//!
//! Every body is a file of the job's results directory (or, for `subset.rs`, a fixed
//! selection of one), so each has a `Content-Length` and an `ETag` that hashes the job id,
//! the file's name, size and modification time (the files never change once published) and
//! whatever else selects the body. When the client accepts gzip the body may be compressed
//! on the fly, so the tag is sent weak: a strong tag must not label two byte streams. No
//! `Range` support: clients fetch whole files (the largest, a packing, streams in chunks).

use crate::server::error::ApiError;
use crate::server::model::{JobStatus, rfc3339};
use crate::server::state::AppState;
use axum::body::Body;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use std::path::PathBuf;
use tokio_util::io::ReaderStream;
use uuid::Uuid;

/// Read size of a streamed file.
const CHUNK: usize = 64 * 1024;

/// The job's results may be served, else the error that says why not.
pub(super) async fn ready(st: &AppState, id: Uuid) -> Result<(), ApiError> {
    let snap = st.snapshot(id).await?;
    match snap.rec.status {
        JobStatus::Successful => match snap.rec.expired {
            Some(at) => Err(ApiError::ResultsExpired {
                at: rfc3339(at),
                why: snap.rec.expired_reason.unwrap_or_else(|| "the retention policy".into()),
            }),
            None => Ok(()),
        },
        JobStatus::Failed => Err(ApiError::JobFailed(snap.rec.message.unwrap_or_default())),
        JobStatus::Dismissed => Err(ApiError::JobDismissed),
        JobStatus::Accepted | JobStatus::Running => Err(ApiError::ResultNotReady),
    }
}

/// A result file of a job the store calls successful could not be read.
pub(super) fn missing(id: Uuid, e: std::io::Error) -> ApiError {
    // The store says successful but the file is gone: someone removed the data directory.
    ApiError::Internal(format!("results of {id} unreadable: {e}"))
}

/// A stored file to serve: where it is, the name its tag hashes, its media type and
/// `Content-Disposition`.
pub(super) struct Served {
    pub path: PathBuf,
    pub tag_name: String,
    pub media_type: &'static str,
    pub disposition: String,
}

/// Streams one stored file of job `id`, answering `If-None-Match`.
pub(super) async fn serve(
    id: Uuid,
    served: Served,
    headers: &HeaderMap,
) -> Result<Response, ApiError> {
    let f = tokio::fs::File::open(&served.path).await.map_err(|e| missing(id, e))?;
    let meta = f.metadata().await.map_err(|e| missing(id, e))?;
    let tag = file_tag(id, &served.tag_name, &meta, &[], headers);
    Ok(respond(headers, &tag, served.media_type, &served.disposition, || {
        (Body::from_stream(ReaderStream::with_capacity(f, CHUNK)), meta.len())
    }))
}

/// The response for a stored body tagged `tag`: `304 Not Modified` when `If-None-Match`
/// matches it, else `body()` (the body and its length) as `media_type`. Either way with the
/// tag, `disposition` and the caching headers of every stored file.
pub(super) fn respond(
    headers: &HeaderMap,
    tag: &str,
    media_type: &'static str,
    disposition: &str,
    body: impl FnOnce() -> (Body, u64),
) -> Response {
    let mut resp = if none_match(headers, tag) {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        let (body, len) = body();
        let mut r = Response::new(body);
        r.headers_mut().insert(header::CONTENT_LENGTH, HeaderValue::from(len));
        r.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(media_type));
        r
    };
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(tag) {
        h.insert(header::ETAG, v);
    }
    if let Ok(v) = HeaderValue::from_str(disposition) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    h.insert(header::VARY, HeaderValue::from_static("accept, accept-encoding"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("private, max-age=0"));
    resp
}

/// The `ETag` of a stored file of job `id` named `name`: a hash of the job, the name, the
/// file's size and modification time (nanoseconds) and `more` (whatever else selects the
/// body). Weak when the body may be gzipped on the fly (`Accept-Encoding: gzip`).
pub(super) fn file_tag(
    id: Uuid,
    name: &str,
    meta: &std::fs::Metadata,
    more: &[&[u8]],
    headers: &HeaderMap,
) -> String {
    let mtime = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let (len, mtime) = (meta.len().to_le_bytes(), mtime.to_le_bytes());
    let mut parts: Vec<&[u8]> = vec![id.as_bytes(), name.as_bytes(), &len, &mtime];
    parts.extend_from_slice(more);
    let hash = crate::digest::stable_hash(&parts);
    let gzip_ok = headers
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.contains("gzip"));
    format!("{}\"{hash:016x}\"", if gzip_ok { "W/" } else { "" })
}

/// `If-None-Match` matches `tag` (weak comparison, RFC 9110 13.1.2; `*` matches any).
/// Also the status documents' and the page assets' check.
pub(super) fn none_match(headers: &HeaderMap, tag: &str) -> bool {
    let strip = |t: &str| t.trim().trim_start_matches("W/").to_string();
    let ours = strip(tag);
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|t| t.trim() == "*" || strip(t) == ours)
}

#[cfg(test)]
mod tests {
    use super::none_match;
    use axum::http::{HeaderMap, HeaderValue, header};

    fn inm(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::IF_NONE_MATCH, HeaderValue::from_str(v).unwrap());
        h
    }

    #[test]
    fn if_none_match_compares_weakly() {
        assert!(none_match(&inm("\"ab\""), "\"ab\""));
        assert!(none_match(&inm("W/\"ab\""), "\"ab\""));
        assert!(none_match(&inm("\"x\", W/\"ab\""), "W/\"ab\""));
        assert!(none_match(&inm("*"), "\"ab\""));
        assert!(!none_match(&inm("\"abc\""), "\"ab\""));
        assert!(!none_match(&HeaderMap::new(), "\"ab\""));
    }
}
