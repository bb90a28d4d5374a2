//! The router: every route, its middleware, and the table of routes that the OpenAPI test
//! checks against `openapi.yaml`.
//!
//! The route files depend on each other one way only: `results` and `figures` (and
//! `subset`, under `results`) serve through `stored_file` and make files through
//! `on_request`; `results` lists `figures`' links; `jobs` and `page` take `stored_file`'s
//! `If-None-Match` check. `stored_file` imports no route file, `on_request` only
//! `stored_file`.

mod events;
mod figures;
mod jobs;
mod ogc;
mod on_request;
mod ops;
mod page;
mod preview;
mod results;
mod stored_file;
mod studies;
mod subset;
mod upload;

use crate::server::error::ApiError;
use crate::server::state::AppState;
use axum::Router;
use axum::extract::{DefaultBodyLimit, MatchedPath, Request, State};
use axum::http::StatusCode;
use axum::http::{HeaderName, HeaderValue, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use std::time::{Duration, Instant};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::classify::ServerErrorsFailureClass;
use tower_http::compression::CompressionLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::TraceLayer;

/// Every (method, path) the router serves, in OpenAPI's path syntax.
pub const ROUTES: &[(&str, &str)] = &[
    ("get", "/"),
    ("get", "/conformance"),
    ("get", "/processes"),
    ("get", "/processes/deposition"),
    ("post", "/processes/deposition/execution"),
    ("get", "/processes/study"),
    ("post", "/processes/study/execution"),
    ("get", "/jobs"),
    ("post", "/jobs"),
    ("get", "/jobs/{jobId}"),
    ("delete", "/jobs/{jobId}"),
    ("get", "/jobs/{jobId}/events"),
    ("get", "/jobs/{jobId}/results"),
    ("get", "/jobs/{jobId}/results/packing"),
    ("get", "/jobs/{jobId}/results/porosity"),
    ("get", "/jobs/{jobId}/results/figures"),
    ("get", "/jobs/{jobId}/results/figures/{file}"),
    ("get", "/health"),
    ("get", "/ready"),
    ("get", "/metrics"),
    ("get", "/openapi.yaml"),
    ("post", "/processes/deposition/preview"),
    ("get", "/assets/{version}/{path}"),
    ("get", "/jobs/{jobId}/results/job"),
    ("get", "/jobs/{jobId}/results/layers"),
    ("post", "/studies"),
    ("get", "/studies/{studyId}"),
    ("delete", "/studies/{studyId}"),
    ("get", "/studies/{studyId}/events"),
    ("get", "/studies/{studyId}/results"),
    ("get", "/studies/{studyId}/results/study"),
    ("get", "/studies/{studyId}/results/{file}"),
    ("get", "/studies/{studyId}/results/figures/{file}"),
];

/// The service's router with all middleware.
pub fn router(st: AppState) -> Router {
    let request_id = HeaderName::from_static("x-request-id");
    Router::new()
        .route("/", get(ogc::landing))
        .route("/conformance", get(ogc::conformance))
        .route("/processes", get(ogc::processes))
        .route("/processes/deposition", get(ogc::process))
        .route("/processes/deposition/execution", axum::routing::post(jobs::execute))
        .route("/processes/deposition/preview", axum::routing::post(preview::preview))
        .route("/processes/study", get(ogc::study_process))
        .route("/processes/study/execution", axum::routing::post(studies::execute))
        .route("/jobs", get(jobs::list).post(jobs::create))
        .route("/jobs/{id}", get(jobs::get).delete(jobs::dismiss))
        .route("/jobs/{id}/events", get(events::events))
        .route("/jobs/{id}/results", get(results::index))
        .route("/jobs/{id}/results/packing", get(results::packing))
        .route("/jobs/{id}/results/porosity", get(results::porosity))
        .route("/jobs/{id}/results/job", get(results::job))
        .route("/jobs/{id}/results/layers", get(results::layers))
        .route("/jobs/{id}/results/figures", get(figures::list))
        .route("/jobs/{id}/results/figures/{file}", get(figures::get))
        .route("/studies", axum::routing::post(studies::create))
        .route("/studies/{id}", get(studies::get).delete(studies::dismiss))
        .route("/studies/{id}/events", get(studies::events))
        .route("/studies/{id}/results", get(studies::index))
        .route("/studies/{id}/results/study", get(studies::table))
        .route("/studies/{id}/results/{file}", get(studies::file))
        .route("/studies/{id}/results/figures/{file}", get(studies::figure))
        .route("/health", get(ops::health))
        .route("/ready", get(ops::ready))
        .route("/metrics", get(ops::metrics))
        .route("/openapi.yaml", get(ops::openapi))
        .fallback(|| async { ApiError::NotFound })
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed })
        .layer(DefaultBodyLimit::max(st.settings.body_limit_bytes))
        .layer(middleware::from_fn(crate::server::accept::check_accept))
        .layer(middleware::from_fn(crate::server::error::problem_for_every_error))
        .layer(middleware::from_fn_with_state(st.clone(), auth))
        // The web page (routes/page.rs): its assets and, by negotiation, its shell need no
        // token (they hold no data; the page asks for one before it reads the API).
        .route("/assets/{version}/{*path}", get(page::asset))
        .layer(middleware::from_fn(page::negotiate))
        .layer(middleware::from_fn(record_latency))
        // Event streams are never compressed (the default predicate skips them). The fastest
        // level: a million-sphere CSV compresses 2.4:1 either way, and the default level
        // holds a core for seconds.
        .layer(CompressionLayer::new().quality(tower_http::CompressionLevel::Fastest))
        .layer(CatchPanicLayer::custom(|_| {
            ApiError::Internal("a request handler panicked".into()).into_response()
        }))
        .layer(TraceLayer::new_for_http().on_failure(log_failure))
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(SetRequestIdLayer::new(request_id, MakeRequestUuid))
        .with_state(st)
}

/// The trace layer's line for a failed response: ERROR, except for a 503, which is load
/// shed or a service stopping or not ready (expected; the full queue's are counted at WARN
/// by `shedding`, a store that fails is logged at ERROR with its cause by `error`).
fn log_failure(class: ServerErrorsFailureClass, latency: Duration, _span: &tracing::Span) {
    let latency_ms = latency.as_millis();
    match class {
        ServerErrorsFailureClass::StatusCode(s) if s == StatusCode::SERVICE_UNAVAILABLE => {
            tracing::debug!(%class, latency_ms, "response failed");
        }
        _ => tracing::error!(%class, latency_ms, "response failed"),
    }
}

/// Bearer-token check on everything but `/health`, when tokens are configured.
async fn auth(State(st): State<AppState>, req: Request, next: Next) -> Response {
    let tokens = &st.settings.auth_tokens;
    if tokens.is_empty() || req.uri().path() == "/health" {
        return next.run(req).await;
    }
    let given = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(str::trim);
    match given {
        Some(t) if tokens.iter().any(|k| constant_time_eq(k.as_bytes(), t.as_bytes())) => {
            next.run(req).await
        }
        _ => ApiError::Unauthorized.into_response(),
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Request latency histogram by route template, method and status.
async fn record_latency(req: Request, next: Next) -> Response {
    let t = Instant::now();
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string());
    let method = req.method().to_string();
    let mut resp = next.run(req).await;
    let status = resp.status().as_u16().to_string();
    metrics::histogram!("powderbed_http_request_duration_seconds",
        "method" => method, "route" => route, "status" => status)
    .record(t.elapsed().as_secs_f64());
    resp.headers_mut().entry("server").or_insert(HeaderValue::from_static("powderbed"));
    resp
}
