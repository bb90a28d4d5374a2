//! `Accept` for every route (RFC 9110 12.5.1): a request whose `Accept` admits none of the
//! media types a resource answers with gets `406 not-acceptable`, not a body it said it
//! cannot use.
//!
//! One middleware, so that no route can forget: a safe request (`GET`, `HEAD`) runs and its
//! successful response's `Content-Type` is checked against `Accept` (a route that negotiates,
//! such as the packing's CSV or JSON, has chosen by then); a request that changes something
//! (`POST`, `DELETE`) is checked before it runs, against the JSON status document those
//! answer with, so a refused request has no effect. Errors (problem documents) are sent
//! whatever `Accept` says, as RFC 9110 allows. A `?f=` query parameter overrides `Accept`
//! (the result routes' documented format switch).

use crate::server::error::ApiError;
use axum::extract::Request;
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// What a request that changes something answers with.
const STATUS_DOCUMENT: &str = "application/json";

/// The middleware.
pub async fn check_accept(req: Request, next: Next) -> Response {
    let Some(accept) =
        req.headers().get(header::ACCEPT).and_then(|v| v.to_str().ok()).map(str::to_string)
    else {
        return next.run(req).await;
    };
    let format_param =
        req.uri().query().is_some_and(|q| q.split('&').any(|kv| kv == "f" || kv.starts_with("f=")));
    if format_param {
        return next.run(req).await;
    }
    if !matches!(*req.method(), Method::GET | Method::HEAD) {
        if !accepts(&accept, STATUS_DOCUMENT) {
            return ApiError::NotAcceptable(STATUS_DOCUMENT.into()).into_response();
        }
        return next.run(req).await;
    }
    let resp = next.run(req).await;
    if !resp.status().is_success() {
        return resp;
    }
    let Some(ty) = resp.headers().get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()) else {
        return resp;
    };
    let essence = ty.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    if accepts(&accept, &essence) { resp } else { ApiError::NotAcceptable(essence).into_response() }
}

/// Whether the `Accept` value `accept` admits the media type `ty` (`type/subtype`, lower
/// case): some range that matches it (`*/*`, `type/*` or itself) has a weight above 0.
/// The most specific matching range decides, so `*/*, text/csv;q=0` refuses CSV. An
/// `Accept` that cannot be read admits everything.
pub fn accepts(accept: &str, ty: &str) -> bool {
    let (major, _) = ty.split_once('/').unwrap_or((ty, ""));
    let mut best: Option<(u8, f32)> = None;
    let mut any = false;
    for range in accept.split(',') {
        let mut parts = range.split(';');
        let r = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        if r.is_empty() {
            continue;
        }
        any = true;
        let q = parts
            .filter_map(|p| p.split_once('='))
            .find(|(k, _)| k.trim().eq_ignore_ascii_case("q"))
            .and_then(|(_, v)| v.trim().parse::<f32>().ok())
            .unwrap_or(1.0);
        let specificity = if r == ty {
            3
        } else if r.strip_suffix("/*") == Some(major) {
            2
        } else if r == "*/*" || r == "*" {
            1
        } else {
            continue;
        };
        if best.is_none_or(|(s, _)| specificity > s) {
            best = Some((specificity, q));
        }
    }
    match best {
        Some((_, q)) => q > 0.0,
        None => !any,
    }
}

#[cfg(test)]
mod tests {
    use super::accepts;

    #[test]
    fn media_ranges_and_weights() {
        assert!(accepts("application/json", "application/json"));
        assert!(accepts("*/*", "text/csv"));
        assert!(accepts("text/*", "text/csv"));
        assert!(accepts("text/html, application/xhtml+xml, */*;q=0.8", "application/json"));
        assert!(!accepts("text/html", "application/json"));
        assert!(!accepts("image/png, text/*", "application/json"));
        assert!(!accepts("application/json;q=0", "application/json"));
        assert!(!accepts("*/*, text/csv;q=0", "text/csv"));
        assert!(accepts("text/csv;q=0, */*", "application/json"));
        assert!(accepts("", "application/json"));
        assert!(accepts("Application/JSON", "application/json"));
    }
}
