//! Every error the API returns ([`ApiError`]) and its RFC 9457 problem document.
//!
//! [`ApiError::problem`] is the table: one row per variant with its status, `type` (the
//! OGC API's URI for the errors it names, `urn:powderbed:problem:SLUG` for ours), title,
//! detail and whatever else the response carries (`Retry-After`, `WWW-Authenticate`, the
//! field `errors` of an invalid job). A [`Problem`] renders itself in a few lines. 5xx
//! bodies that are our fault are opaque; their cause is logged when they are answered.
//! [`problem_for_every_error`] turns what the framework answers by itself into the same
//! shape.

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
    #[error("no such study")]
    NoSuchStudy,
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
    /// A study (`POST /studies`) with problems, each at its pointer in the study.
    #[error("invalid study")]
    InvalidStudy(Vec<FieldError>),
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

/// One row of the problem table: everything an error's response says.
#[derive(Debug)]
pub struct Problem {
    pub status: StatusCode,
    /// The `type` URI: the OGC API's for the errors it names, else ours.
    pub ty: String,
    pub title: &'static str,
    /// What happened; opaque for a 5xx (the cause is in `log`).
    pub detail: String,
    /// The field errors of an invalid job (member `errors`).
    pub errors: Option<Vec<FieldError>>,
    /// `Retry-After`, in seconds.
    pub retry_after: Option<u32>,
    /// `WWW-Authenticate` (a 401's challenge).
    pub challenge: Option<&'static str>,
    /// What is logged when the error is answered: the level, the message and the cause.
    pub log: Option<(tracing::Level, &'static str, String)>,
}

impl Problem {
    fn new(status: StatusCode, ty: String, title: &'static str, detail: impl Into<String>) -> Self {
        let detail = detail.into();
        Problem {
            status,
            ty,
            title,
            detail,
            errors: None,
            retry_after: None,
            challenge: None,
            log: None,
        }
    }
    fn retry(mut self, secs: u32) -> Self {
        self.retry_after = Some(secs);
        self
    }
    /// An opaque detail; `cause` logged at `level` with `message`.
    fn logged(mut self, level: tracing::Level, message: &'static str, cause: &str) -> Self {
        self.log = Some((level, message, cause.to_string()));
        self
    }
}

fn ours(slug: &str) -> String {
    format!("{OURS}{slug}")
}

fn ogc(slug: &str) -> String {
    format!("{OGC}{slug}")
}

/// The opaque detail of every 5xx that is our fault.
const LOGGED: &str = "an internal error occurred; it has been logged";

impl ApiError {
    /// The error's row: status, type, title, detail and what else its response carries.
    #[rustfmt::skip] // a table: one row a variant
    pub fn problem(&self) -> Problem {
        use ApiError::*;
        use StatusCode as S;
        use tracing::Level;
        fn p(s: StatusCode, ty: String, title: &'static str, d: impl Into<String>) -> Problem {
            Problem::new(s, ty, title, d)
        }
        match self {
            MalformedJson(m) => p(S::BAD_REQUEST, ours("malformed-json"), "Malformed JSON", m),
            BadRequest(m) => p(S::BAD_REQUEST, ours("bad-request"), "Bad request", m),
            Unauthorized => Problem { challenge: Some("Bearer"), ..p(S::UNAUTHORIZED,
                ours("unauthorized"), "Unauthorized", "send `Authorization: Bearer <token>`") },
            NoSuchJob => p(S::NOT_FOUND, ogc("no-such-job"), "No such job", "no job has this id"),
            NoSuchStudy => p(S::NOT_FOUND, ours("no-such-study"), "No such study",
                "no study has this id"),
            NotFound => p(S::NOT_FOUND, ours("not-found"), "Not found", "no such resource"),
            NoSuchFigure(m) => p(S::NOT_FOUND, ours("no-such-figure"), "No such figure", m),
            NoSuchAsset(m) => p(S::NOT_FOUND, ours("no-such-asset"), "No such asset", m),
            RenderFailed(m) => p(S::SERVICE_UNAVAILABLE, ours("render-failed"), "Rendering failed",
                m).retry(10).logged(Level::WARN, "render failed", m),
            MethodNotAllowed => p(S::METHOD_NOT_ALLOWED, ours("method-not-allowed"),
                "Method not allowed", "this resource does not support this method"),
            NotAcceptable(offer) => p(S::NOT_ACCEPTABLE, ours("not-acceptable"), "Not acceptable",
                format!("available: {offer}")),
            Rejected { status, detail } => match rejected(*status) {
                (slug, title) if status.is_server_error() => p(*status, ours(slug), title, LOGGED)
                    .logged(Level::ERROR, "request failed", detail),
                (slug, title) => p(*status, ours(slug), title, detail),
            },
            ResultNotReady => p(S::NOT_FOUND, ogc("result-not-ready"), "Result not ready",
                "the job has not finished; poll its status or watch its events").retry(2),
            NoLayers => p(S::NOT_FOUND, ours("no-layers"), "No layers",
                "this job spreads no layers (its job has no `spread`)"),
            JobFailed(m) => p(S::CONFLICT, ours("job-failed"), "Job failed", m),
            JobDismissed => p(S::GONE, ours("job-dismissed"), "Job dismissed",
                "the job was dismissed; it has no results"),
            ResultsExpired { at, why } => p(S::GONE, ours("results-expired"), "Results expired",
                format!("the job's result files were removed at {at}: {why}; its status document \
                         stays")),
            InsufficientStorage(why) => p(S::INSUFFICIENT_STORAGE, ours("insufficient-storage"),
                "Insufficient storage",
                format!("{why}; the job was not stored, retry once space is freed")).retry(60),
            PayloadTooLarge(limit) => p(S::PAYLOAD_TOO_LARGE, ours("payload-too-large"),
                "Payload too large",
                format!("the request body is over the limit of {limit} bytes")),
            UnsupportedMediaType => p(S::UNSUPPORTED_MEDIA_TYPE, ours("unsupported-media-type"),
                "Unsupported media type",
                "send the job as `Content-Type: application/json` (to `POST /jobs` also \
                 `multipart/form-data`: the part `job`, and its drops as the CSV part `drops`)"),
            Invalid(errs) => Problem { errors: Some(errs.clone()), ..p(S::UNPROCESSABLE_ENTITY,
                ours("invalid-job"), "Invalid job specification",
                format!("{} problem(s) in the job", errs.len())) },
            InvalidStudy(errs) => Problem { errors: Some(errs.clone()), ..p(S::UNPROCESSABLE_ENTITY,
                ours("invalid-study"), "Invalid study",
                format!("{} problem(s) in the study", errs.len())) },
            IdempotencyKeyReused => p(S::UNPROCESSABLE_ENTITY, ours("idempotency-key-reused"),
                "Idempotency key reused",
                "this Idempotency-Key was used with a different request body"),
            QueueFull => p(S::SERVICE_UNAVAILABLE, ours("queue-full"), "Queue full",
                "too many jobs are waiting; retry later").retry(10),
            ShuttingDown => p(S::SERVICE_UNAVAILABLE, ours("shutting-down"), "Shutting down",
                "the service is stopping; retry shortly").retry(5),
            NotReady(m) => p(S::SERVICE_UNAVAILABLE, ours("not-ready"), "Not ready", m).retry(5),
            StoreUnavailable(cause) => p(S::SERVICE_UNAVAILABLE, ours("store-unavailable"),
                "Store unavailable",
                "the job store cannot be reached or written (disk full or unwritable?)")
                .retry(30).logged(Level::ERROR, "job store unavailable", cause),
            Internal(cause) => p(S::INTERNAL_SERVER_ERROR, ours("internal"), "Internal error",
                LOGGED).logged(Level::ERROR, "internal error", cause),
        }
    }
}

/// The slug and title of a status the framework answered by itself.
fn rejected(status: StatusCode) -> (&'static str, &'static str) {
    match status {
        StatusCode::NOT_FOUND => ("not-found", "Not found"),
        StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", "Method not allowed"),
        StatusCode::NOT_ACCEPTABLE => ("not-acceptable", "Not acceptable"),
        StatusCode::PAYLOAD_TOO_LARGE => ("payload-too-large", "Payload too large"),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => ("unsupported-media-type", "Unsupported media type"),
        StatusCode::UNPROCESSABLE_ENTITY => ("unprocessable", "Unprocessable request"),
        s if s.is_server_error() => ("internal", "Internal error"),
        _ => ("bad-request", "Bad request"),
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        self.problem().into_response()
    }
}

/// The problem document (`application/problem+json`) with its headers; the cause logged.
impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        match &self.log {
            Some((level, message, cause)) if *level == tracing::Level::WARN => {
                tracing::warn!(cause = %cause, status = %self.status, "{message}");
            }
            Some((_, message, cause)) => {
                tracing::error!(cause = %cause, status = %self.status, "{message}");
            }
            None => {}
        }
        let mut body = json!({
            "type": self.ty,
            "title": self.title,
            "status": self.status.as_u16(),
            "detail": self.detail,
        });
        if let Some(errs) = self.errors {
            body["errors"] = serde_json::to_value(errs).unwrap_or_default();
        }
        let mut resp = (self.status, body.to_string()).into_response();
        let h = resp.headers_mut();
        h.insert(header::CONTENT_TYPE, HeaderValue::from_static("application/problem+json"));
        if let Some(s) = self.retry_after {
            h.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if let Some(c) = self.challenge {
            h.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static(c));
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

#[cfg(test)]
mod tests {
    use super::*;

    /// One of every variant.
    fn every_error() -> Vec<ApiError> {
        use ApiError::*;
        let m = || "secret cause".to_string();
        let field =
            FieldError { pointer: "/particles".into(), detail: "must be at least 1".into() };
        vec![
            MalformedJson(m()),
            BadRequest(m()),
            Unauthorized,
            NoSuchJob,
            NoSuchStudy,
            NotFound,
            NoSuchFigure(m()),
            NoSuchAsset(m()),
            RenderFailed(m()),
            MethodNotAllowed,
            NotAcceptable("text/csv".into()),
            Rejected { status: StatusCode::BAD_GATEWAY, detail: m() },
            Rejected { status: StatusCode::NOT_FOUND, detail: m() },
            ResultNotReady,
            NoLayers,
            JobFailed(m()),
            JobDismissed,
            ResultsExpired { at: "2026-01-01T00:00:00Z".into(), why: m() },
            InsufficientStorage(m()),
            PayloadTooLarge(65536),
            UnsupportedMediaType,
            Invalid(vec![field.clone()]),
            InvalidStudy(vec![field]),
            IdempotencyKeyReused,
            QueueFull,
            ShuttingDown,
            NotReady(m()),
            StoreUnavailable(m()),
            Internal(m()),
        ]
    }

    #[test]
    fn a_slug_has_one_title_and_status_and_the_framework_shares_them() {
        let mut seen: Vec<(String, &str, StatusCode)> = Vec::new();
        let mut rows: Vec<Problem> = every_error().iter().map(ApiError::problem).collect();
        for s in [404, 405, 406, 413, 415, 422, 500, 400] {
            let status = StatusCode::from_u16(s).unwrap();
            rows.push(ApiError::Rejected { status, detail: "x".into() }.problem());
        }
        for p in &rows {
            assert!(p.ty.starts_with(OURS) || p.ty.starts_with(OGC), "{}", p.ty);
            match seen.iter().find(|(ty, _, _)| *ty == p.ty) {
                // A framework 404 is a not-found, a 502 an internal error like a 500.
                Some((_, title, status)) => {
                    assert_eq!(*title, p.title, "{}", p.ty);
                    assert!(*status == p.status || p.status.is_server_error(), "{}", p.ty);
                }
                None => seen.push((p.ty.clone(), p.title, p.status)),
            }
        }
        assert_eq!(ApiError::NotFound.problem().ty, format!("{OURS}not-found"));
        assert_eq!(ApiError::NoSuchJob.problem().ty, format!("{OGC}no-such-job"));
    }

    #[test]
    fn our_faults_are_opaque_and_logged_and_the_rest_say_why() {
        for e in every_error() {
            let p = e.problem();
            let ours = matches!(
                e,
                ApiError::Internal(_)
                    | ApiError::StoreUnavailable(_)
                    | ApiError::Rejected { status: StatusCode::BAD_GATEWAY, .. }
            );
            assert_eq!(ours, p.detail.find("secret").is_none() && p.log.is_some(), "{e:?}");
            if ours {
                assert!(p.log.as_ref().is_some_and(|(_, _, c)| c == "secret cause"), "{e:?}");
            }
        }
    }

    #[test]
    fn the_renderer_writes_the_row() {
        let resp = ApiError::QueueFull.into_response();
        assert_eq!(resp.status(), StatusCode::SERVICE_UNAVAILABLE);
        let h = resp.headers();
        assert_eq!(h[header::CONTENT_TYPE], "application/problem+json");
        assert_eq!(h[header::RETRY_AFTER], "10");
        assert!(!h.contains_key(header::WWW_AUTHENTICATE));
        let resp = ApiError::Unauthorized.into_response();
        assert_eq!(resp.headers()[header::WWW_AUTHENTICATE], "Bearer");
        let p = ApiError::Invalid(vec![]).problem();
        assert_eq!((p.status.as_u16(), p.title), (422, "Invalid job specification"));
        assert_eq!(p.errors.map(|e| e.len()), Some(0));
    }
}
