//! `POST /processes/deposition/preview`: a job's problems, size curves and estimate before
//! it is submitted (`crate::preview`), for the web page's form as the user types. The body
//! is the job, as for `POST /jobs`; nothing is stored. Every problem a submission would be
//! refused for (a 422's `errors`, or a 400's one pointer for JSON of the wrong shape) comes
//! back in a 200 as `problems`; only a body that is not JSON at all is a 400.

use crate::server::error::ApiError;
use crate::server::library;
use crate::server::state::AppState;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

/// `POST /processes/deposition/preview`.
pub async fn preview(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let ct = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("");
    let essence = ct.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    if essence != "application/json" && !essence.ends_with("+json") {
        return Err(ApiError::UnsupportedMediaType);
    }
    let body = body.map_err(|r| {
        if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::PayloadTooLarge(st.settings.body_limit_bytes)
        } else {
            ApiError::BadRequest(r.body_text())
        }
    })?;
    let limits = st.workers.limits;
    // Tabulating a distribution is a millisecond of CPU: off the async runtime.
    let p = tokio::task::spawn_blocking(move || library::preview(&body, &limits))
        .await
        .map_err(|e| ApiError::Internal(format!("preview task: {e}")))??;
    let mut resp = axum::Json(p).into_response();
    resp.headers_mut().insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    Ok(resp)
}
