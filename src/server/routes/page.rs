//! The web page: one resource, two representations. `GET /`, `/jobs`, `/jobs/{id}` and
//! `/studies/{id}` answer the page to a browser and JSON to everyone else; the page is a static HTML shell
//! whose ES modules then read the very JSON documents the API serves (with the user's token,
//! if tokens are configured), so there is no second API.
//!
//! Negotiation (`negotiate`, a middleware on those paths, by `accept::preferred`):
//! `?f=html` or `?f=json` decide; any other `f` is a 400. Otherwise the page only when
//! `Accept` names `text/html` (or `application/xhtml+xml`) with a higher weight than it
//! gives `application/json`: browsers list `text/html` first; `*/*` or `text/*` (curl,
//! OWSLib, reqwest), `application/json`, no `Accept`, or a tie all get JSON. Both representations carry `Vary: Accept`, and the
//! same status: the page of an unknown job is a 404, of a bad query a 400 (the shell, which
//! then shows the problem).
//!
//! The shell and the assets (`/assets/{VERSION}/...`, see `server::assets`) hold no data,
//! only code, and are the same bytes for everyone, so they are served without a token: the
//! page must load before it can ask for one. Everything the page shows comes from the API,
//! which keeps its bearer tokens.

use crate::server::accept::{self, Offer, Refusal};
use crate::server::assets::{self, THREE_VERSION};
use crate::server::error::ApiError;
use askama::Template;
use axum::extract::{Path, Request};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::sync::OnceLock;

/// The HTML shell (`web/index.html`): the asset base and the import map of `three`.
#[derive(Template)]
#[template(path = "index.html")]
struct Shell<'a> {
    /// `/assets/{VERSION}`.
    base: &'a str,
    three: &'a str,
}

/// What a page path is asked for.
#[derive(Debug, PartialEq, Eq)]
enum Want {
    Html,
    Json,
}

/// `/`, `/jobs`, `/jobs/{id}` or `/studies/{id}`: the paths with a page.
fn is_page(path: &str) -> bool {
    let one_segment = |id: &str| !id.is_empty() && !id.contains('/');
    path == "/"
        || path == "/jobs"
        || path.strip_prefix("/jobs/").is_some_and(one_segment)
        || path.strip_prefix("/studies/").is_some_and(one_segment)
}

/// The page's representations: JSON first (a tie, `*/*` or no `Accept` is the API's),
/// the shell only for an `Accept` that names it.
const OFFERS: [Offer; 3] = [
    Offer::new("json", "application/json"),
    Offer::named("html", "text/html"),
    Offer::named("html", "application/xhtml+xml"),
];

/// The representation asked for, by `?f=` then `Accept` (`query`: the raw query string).
/// An `Accept` that admits neither is the API's to answer (with a 406).
fn wants(query: Option<&str>, headers: &HeaderMap) -> Result<Want, ApiError> {
    match accept::preferred(headers, accept::format_param(query).as_deref(), &OFFERS) {
        Ok(o) if o.name == "html" => Ok(Want::Html),
        Ok(_) | Err(Refusal::NotAcceptable(_)) => Ok(Want::Json),
        Err(e) => Err(e.into()),
    }
}

/// Middleware: the page for a browser on a page path, else the API's JSON.
pub async fn negotiate(mut req: Request, next: Next) -> Response {
    if !matches!(*req.method(), Method::GET | Method::HEAD) || !is_page(req.uri().path()) {
        return next.run(req).await;
    }
    let mut resp = match wants(req.uri().query(), req.headers()) {
        Err(e) => e.into_response(),
        Ok(Want::Html) => {
            // The page's URL means what the API's does: the request is answered as JSON
            // first, and a client error (an unknown or dismissed job, a query that does
            // not parse) gives the page its status; the shell still renders and shows the
            // problem when it reads the document. A missing token (401) does not: the page
            // has to load to ask for one.
            let (mut parts, body) = req.into_parts();
            parts.headers.remove(header::IF_NONE_MATCH);
            parts.headers.insert(header::ACCEPT, HeaderValue::from_static("application/json"));
            if let Some(uri) = accept::without_format_param(&parts.uri) {
                parts.uri = uri;
            }
            let status = next.run(Request::from_parts(parts, body)).await.status();
            let mut page = shell().await;
            if status.is_client_error() && status != StatusCode::UNAUTHORIZED {
                *page.status_mut() = status;
            }
            page
        }
        Ok(Want::Json) => {
            if let Some(uri) = accept::without_format_param(req.uri()) {
                *req.uri_mut() = uri;
            }
            next.run(req).await
        }
    };
    resp.headers_mut().append(header::VARY, HeaderValue::from_static("accept"));
    resp
}

/// The rendered shell (the same bytes for every page path and every user).
async fn shell() -> Response {
    static HTML: OnceLock<Result<String, String>> = OnceLock::new();
    let a = assets::assets_async().await;
    let html = HTML.get_or_init(|| {
        let base = format!("/assets/{}", a.version);
        Shell { base: &base, three: THREE_VERSION }.render().map_err(|e| e.to_string())
    });
    match html {
        Ok(h) => {
            let mut resp = h.clone().into_response();
            let hd = resp.headers_mut();
            hd.insert(header::CONTENT_TYPE, HeaderValue::from_static("text/html; charset=utf-8"));
            // The shell names the current asset version: always revalidated.
            hd.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
            hd.insert("x-content-type-options", HeaderValue::from_static("nosniff"));
            resp
        }
        Err(e) => ApiError::Internal(format!("rendering the page shell: {e}")).into_response(),
    }
}

/// `GET /assets/{version}/{path}`: one embedded file, cached for a year.
pub async fn asset(
    Path((version, path)): Path<(String, String)>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let a = assets::assets_async().await;
    let here = || format!("the assets of this build are under /assets/{}/", a.version);
    if version != a.version {
        return Err(ApiError::NoSuchAsset(format!("no asset version `{version}`: {}", here())));
    }
    let Some(file) = a.files.get(path.as_str()) else {
        return Err(ApiError::NoSuchAsset(format!("no asset `{path}`: {}", here())));
    };
    let gzip_ok = headers
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|e| e.split(';').next().unwrap_or("").trim() == "gzip"));
    let (body, tag, gz) = match &file.gzip {
        Some(g) if gzip_ok => (g, format!("{}-gz\"", file.etag.trim_end_matches('"')), true),
        _ => (&file.bytes, file.etag.clone(), false),
    };
    let matched = super::stored_file::none_match(&headers, &tag);
    let mut resp = if matched {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        let mut r = body.clone().into_response();
        r.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(file.media_type));
        r
    };
    let h = resp.headers_mut();
    if gz {
        // Already compressed: the compression layer leaves it alone.
        h.insert(header::CONTENT_ENCODING, HeaderValue::from_static("gzip"));
    }
    if let Ok(v) = HeaderValue::from_str(&tag) {
        h.insert(header::ETAG, v);
    }
    h.insert(
        header::CACHE_CONTROL,
        HeaderValue::from_static("public, max-age=31536000, immutable"),
    );
    h.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    h.insert("x-content-type-options", HeaderValue::from_static("nosniff"));
    Ok(resp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::Uri;

    fn accept(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_str(v).unwrap());
        h
    }

    #[test]
    fn browsers_get_the_page_and_api_clients_json() {
        let chromium = "text/html,application/xhtml+xml,application/xml;q=0.9,image/avif,\
                        image/webp,image/apng,*/*;q=0.8,application/signed-exchange;v=b3;q=0.7";
        let firefox = "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8";
        for a in [chromium, firefox, "text/html"] {
            assert_eq!(wants(None, &accept(a)).unwrap(), Want::Html, "{a}");
        }
        for a in ["*/*", "application/json", "application/json, text/html", "text/*", ""] {
            assert_eq!(wants(None, &accept(a)).unwrap(), Want::Json, "{a}");
        }
        assert_eq!(wants(None, &HeaderMap::new()).unwrap(), Want::Json);
        assert_eq!(wants(None, &accept("text/html;q=0.5, application/json")).unwrap(), Want::Json);
        assert_eq!(wants(None, &accept("text/html, application/json;q=0.9")).unwrap(), Want::Html);
        assert_eq!(wants(None, &accept("text/html;q=0")).unwrap(), Want::Json);
        assert_eq!(wants(Some("f=html"), &accept("*/*")).unwrap(), Want::Html);
        assert_eq!(wants(Some("limit=3&f=json"), &accept(firefox)).unwrap(), Want::Json);
        assert!(wants(Some("f=xml"), &HeaderMap::new()).is_err());
    }

    #[test]
    fn page_paths_and_the_query_without_f() {
        let ids = ["/jobs/0193a000-0000-7000-8000-000000000000", "/jobs/x", "/studies/x"];
        for p in ["/", "/jobs"].into_iter().chain(ids) {
            assert!(is_page(p), "{p}");
        }
        let not = ["/jobs/", "/jobs/x/events", "/studies", "/studies/", "/studies/x/results"];
        for p in not.into_iter().chain(["/processes", "/assets/v/app.js", "/health"]) {
            assert!(!is_page(p), "{p}");
        }
        let uri: Uri = "/jobs?f=json&status=running".parse().unwrap();
        assert_eq!(accept::without_format_param(&uri).unwrap(), "/jobs?status=running");
        let uri: Uri = "/jobs/abc?f=json".parse().unwrap();
        assert_eq!(accept::without_format_param(&uri).unwrap(), "/jobs/abc");
    }
}
