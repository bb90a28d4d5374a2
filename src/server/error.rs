//! Every error the API returns, mapped to its status and RFC 9457 problem document in one
//! `match`. 5xx bodies are opaque; their cause is logged here.

use crate::jobspec::FieldError;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::json;

const OGC: &str = "http://www.opengis.net/def/exceptions/ogcapi-processes-1/1.0/";
const OURS: &str = "urn:powderbed:problem:";

/// An API error.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
    #[error("{0}")]
    BadRequest(String),
    #[error("authentication required")]
    Unauthorized,
    #[error("no such job")]
    NoSuchJob,
    #[error("no such resource")]
    NotFound,
    /// A figure name in the path that names no figure; the detail lists the names there are.
    #[error("no such figure: {0}")]
    NoSuchFigure(String),
    /// A path under `/assets/` that names no asset of this build (the detail says where
    /// they are).
    #[error("no such asset: {0}")]
    NoSuchAsset(String),
    /// A viewer format or figure could not be made.
    #[error("render failed: {0}")]
    RenderFailed(String),
    #[error("method not allowed")]
    MethodNotAllowed,
    /// `Accept` names none of the media types the resource has (listed).
    #[error("not acceptable")]
    NotAcceptable(String),
    /// A request the framework refused before a handler ran (a query string or path
    /// parameter that does not parse, a body it could not read), with its status and why.
    #[error("rejected ({status}): {detail}")]
    Rejected { status: StatusCode, detail: String },
    #[error("results not ready")]
    ResultNotReady,
    /// `results/layers` of a job that poured its bed rather than spreading layers.
    #[error("this job spreads no layers")]
    NoLayers,
    #[error("job failed: {0}")]
    JobFailed(String),
    #[error("job dismissed")]
    JobDismissed,
    /// The job's result files were removed by the retention policy: when (RFC 3339), why.
    #[error("results expired at {at}: {why}")]
    ResultsExpired { at: String, why: String },
    /// The results volume is short of space (why: its free space and the floor or estimate).
    #[error("insufficient storage: {0}")]
    InsufficientStorage(String),
    #[error("body over the limit")]
    PayloadTooLarge(usize),
    #[error("unsupported media type")]
    UnsupportedMediaType,
    #[error("invalid job specification")]
    Invalid(Vec<FieldError>),
    #[error("idempotency key reused with a different request")]
    IdempotencyKeyReused,
    #[error("queue full")]
    QueueFull,
    #[error("shutting down")]
    ShuttingDown,
    #[error("not ready: {0}")]
    NotReady(String),
    #[error("store unavailable: {0}")]
    StoreUnavailable(String),
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<crate::jobspec::SpecError> for ApiError {
    fn from(e: crate::jobspec::SpecError) -> Self {
        match e {
            e @ crate::jobspec::SpecError::Malformed { .. } => {
                ApiError::MalformedJson(e.to_string())
            }
            crate::jobspec::SpecError::Invalid(v) => ApiError::Invalid(v.0),
        }
    }
}

impl From<crate::server::store::StoreError> for ApiError {
    fn from(e: crate::server::store::StoreError) -> Self {
        ApiError::StoreUnavailable(e.0)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        use ApiError::*;
        // (status, type, title, detail, extra members, Retry-After seconds)
        let (status, ty, title, detail, errors, retry) = match &self {
            MalformedJson(m) => (
                StatusCode::BAD_REQUEST,
                format!("{OURS}malformed-json"),
                "Malformed JSON",
                m.clone(),
                None,
                None,
            ),
            BadRequest(m) => (
                StatusCode::BAD_REQUEST,
                format!("{OURS}bad-request"),
                "Bad request",
                m.clone(),
                None,
                None,
            ),
            Unauthorized => (
                StatusCode::UNAUTHORIZED,
                format!("{OURS}unauthorized"),
                "Unauthorized",
                "send `Authorization: Bearer <token>`".into(),
                None,
                None,
            ),
            NoSuchJob => (
                StatusCode::NOT_FOUND,
                format!("{OGC}no-such-job"),
                "No such job",
                "no job has this id".into(),
                None,
                None,
            ),
            NotFound => (
                StatusCode::NOT_FOUND,
                format!("{OURS}not-found"),
                "Not found",
                "no such resource".into(),
                None,
                None,
            ),
            NoSuchFigure(m) => (
                StatusCode::NOT_FOUND,
                format!("{OURS}no-such-figure"),
                "No such figure",
                m.clone(),
                None,
                None,
            ),
            NoSuchAsset(m) => (
                StatusCode::NOT_FOUND,
                format!("{OURS}no-such-asset"),
                "No such asset",
                m.clone(),
                None,
                None,
            ),
            RenderFailed(m) => {
                tracing::warn!(cause = %m, "render failed");
                (
                    StatusCode::SERVICE_UNAVAILABLE,
                    format!("{OURS}render-failed"),
                    "Rendering failed",
                    m.clone(),
                    None,
                    Some(10),
                )
            }
            MethodNotAllowed => (
                StatusCode::METHOD_NOT_ALLOWED,
                format!("{OURS}method-not-allowed"),
                "Method not allowed",
                "this resource does not support this method".into(),
                None,
                None,
            ),
            NotAcceptable(offer) => (
                StatusCode::NOT_ACCEPTABLE,
                format!("{OURS}not-acceptable"),
                "Not acceptable",
                format!("available: {offer}"),
                None,
                None,
            ),
            Rejected { status, detail } => {
                let (ty, title) = match *status {
                    StatusCode::NOT_FOUND => ("not-found", "Not found"),
                    StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", "Method not allowed"),
                    StatusCode::NOT_ACCEPTABLE => ("not-acceptable", "Not acceptable"),
                    StatusCode::PAYLOAD_TOO_LARGE => ("payload-too-large", "Payload too large"),
                    StatusCode::UNSUPPORTED_MEDIA_TYPE => {
                        ("unsupported-media-type", "Unsupported media type")
                    }
                    StatusCode::UNPROCESSABLE_ENTITY => ("unprocessable", "Unprocessable request"),
                    s if s.is_server_error() => ("internal", "Internal error"),
                    _ => ("bad-request", "Bad request"),
                };
                let detail = if status.is_server_error() {
                    tracing::error!(cause = %detail, status = %status, "request failed");
                    "an internal error occurred; it has been logged".to_string()
                } else {
                    detail.clone()
                };
                (*status, format!("{OURS}{ty}"), title, detail, None, None)
            }
            ResultNotReady => (
                StatusCode::NOT_FOUND,
                format!("{OGC}result-not-ready"),
                "Result not ready",
                "the job has not finished; poll its status or watch its events".into(),
                None,
                Some(2),
            ),
            NoLayers => (
                StatusCode::NOT_FOUND,
                format!("{OURS}no-layers"),
                "No layers",
                "this job spreads no layers (its job has no `spread`)".into(),
                None,
                None,
            ),
            JobFailed(m) => (
                StatusCode::CONFLICT,
                format!("{OURS}job-failed"),
                "Job failed",
                m.clone(),
                None,
                None,
            ),
            JobDismissed => (
                StatusCode::GONE,
                format!("{OURS}job-dismissed"),
                "Job dismissed",
                "the job was dismissed; it has no results".into(),
                None,
                None,
            ),
            ResultsExpired { at, why } => (
                StatusCode::GONE,
                format!("{OURS}results-expired"),
                "Results expired",
                format!(
                    "the job's result files were removed at {at}: {why}; its status document \
                     stays"
                ),
                None,
                None,
            ),
            InsufficientStorage(why) => (
                StatusCode::INSUFFICIENT_STORAGE,
                format!("{OURS}insufficient-storage"),
                "Insufficient storage",
                format!("{why}; the job was not stored, retry once space is freed"),
                None,
                Some(60),
            ),
            PayloadTooLarge(limit) => (
                StatusCode::PAYLOAD_TOO_LARGE,
                format!("{OURS}payload-too-large"),
                "Payload too large",
                format!("the request body is over the limit of {limit} bytes"),
                None,
                None,
            ),
            UnsupportedMediaType => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                format!("{OURS}unsupported-media-type"),
                "Unsupported media type",
                "send the job as `Content-Type: application/json` (to `POST /jobs` also \
                 `multipart/form-data`: the part `job`, and its drops as the CSV part `drops`)"
                    .into(),
                None,
                None,
            ),
            Invalid(errs) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("{OURS}invalid-job"),
                "Invalid job specification",
                format!("{} problem(s) in the job", errs.len()),
                Some(errs.clone()),
                None,
            ),
            IdempotencyKeyReused => (
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("{OURS}idempotency-key-reused"),
                "Idempotency key reused",
                "this Idempotency-Key was used with a different request body".into(),
                None,
                None,
            ),
            QueueFull => (
                StatusCode::SERVICE_UNAVAILABLE,
                format!("{OURS}queue-full"),
                "Queue full",
                "too many jobs are waiting; retry later".into(),
                None,
                Some(10),
            ),
            ShuttingDown => (
                StatusCode::SERVICE_UNAVAILABLE,
                format!("{OURS}shutting-down"),
                "Shutting down",
                "the service is stopping; retry shortly".into(),
                None,
                Some(5),
            ),
            NotReady(m) => (
                StatusCode::SERVICE_UNAVAILABLE,
                format!("{OURS}not-ready"),
                "Not ready",
                m.clone(),
                None,
                Some(5),
            ),
            StoreUnavailable(cause) => {
                tracing::error!(cause = %cause, "job store unavailable");
                (
                    StatusCode::SERVICE_UNAVAILABLE,
                    format!("{OURS}store-unavailable"),
                    "Store unavailable",
                    "the job store cannot be reached or written (disk full or unwritable?)".into(),
                    None,
                    Some(30),
                )
            }
            Internal(cause) => {
                tracing::error!(cause = %cause, "internal error");
                (
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("{OURS}internal"),
                    "Internal error",
                    "an internal error occurred; it has been logged".into(),
                    None,
                    None,
                )
            }
        };
        let mut body = json!({
            "type": ty,
            "title": title,
            "status": status.as_u16(),
            "detail": detail,
        });
        if let Some(errs) = errors {
            body["errors"] = serde_json::to_value(errs).unwrap_or_default();
        }
        let mut resp = (status, body.to_string()).into_response();
        let h = resp.headers_mut();
        h.insert(header::CONTENT_TYPE, HeaderValue::from_static("application/problem+json"));
        if let Some(s) = retry {
            h.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if matches!(self, Unauthorized) {
            h.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        resp
    }
}

/// Middleware: every error response is a problem document. The handlers' errors already are
/// (`ApiError`); what the framework answers by itself before a handler runs (axum's plain-text
/// rejections of a query string, a path parameter or a body, a status from a layer) is turned
/// into one here, its text kept as the `detail`.
pub async fn problem_for_every_error(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let resp = next.run(req).await;
    let status = resp.status();
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/problem+json"));
    if status.as_u16() < 400 || is_problem {
        return resp;
    }
    let (parts, body) = resp.into_parts();
    let text = axum::body::to_bytes(body, 4096).await.unwrap_or_default();
    let detail = String::from_utf8_lossy(&text).trim().to_string();
    let detail = if detail.is_empty() {
        status.canonical_reason().unwrap_or("error").to_lowercase()
    } else {
        detail
    };
    let mut problem = ApiError::Rejected { status, detail }.into_response();
    // Keep what the framework said besides the body (`Allow` of a 405, for one).
    for (name, value) in &parts.headers {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            problem.headers_mut().entry(name).or_insert(value.clone());
        }
    }
    problem
}
