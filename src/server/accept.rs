//! Content negotiation, once for every route: which representation a request asks for
//! ([`preferred`]: `?f=` first, then `Accept`), and a middleware ([`check_accept`]) that no
//! route can forget.
//!
//! `Accept` (RFC 9110 12.5.1) is a list of media ranges (`type/subtype`, `type/*`, `*/*`),
//! each with a weight `q` in 0..=1 (default 1). The weight a range list gives a media type is
//! that of the most specific range matching it (an exact type over `type/*` over `*/*`; the
//! first listed of equals), so `*/*, text/csv;q=0` refuses CSV. A weight of 0 refuses. Among
//! the representations a resource offers, the highest weight wins, a tie the first offered.
//! No `Accept` (or one that cannot be read, or an empty one) takes the first offered.
//!
//! `?f=NAME` (percent-decoded) overrides `Accept`: it names an offer, or is a 400 that lists
//! the names there are.
//!
//! The middleware: a safe request (`GET`, `HEAD`) runs and its successful response's
//! `Content-Type` is checked against `Accept` (a route that negotiates, such as the packing's
//! CSV or JSON, has chosen by then, with [`preferred`], so the two agree); a request that
//! changes something (`POST`, `DELETE`) is checked before it runs, against the JSON status
//! document those answer with, so a refused request has no effect. Errors (problem
//! documents) are sent whatever `Accept` says, as RFC 9110 allows. A request with `?f=`
//! is not checked: its route chose by `f`.

use crate::server::error::ApiError;
use axum::extract::Request;
use axum::http::{HeaderMap, Method, Uri, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// What a request that changes something answers with.
const STATUS_DOCUMENT: &str = "application/json";

/// How an offer may be chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Select {
    /// By `f=` or by any `Accept` range that matches it, wildcards included.
    Any,
    /// By `f=`, or by an `Accept` range that names its media type exactly: the web page,
    /// which `*/*` and `text/*` clients (curl, OWSLib) must not get instead of JSON.
    Named,
    /// By `f=` only (the viewer formats of the packing: `Accept` picks CSV or JSON there).
    Format,
}

/// One representation of a resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Offer {
    /// Its `f=` name (`csv`, `json`, `html`); several offers may share one (the page is
    /// `text/html` and `application/xhtml+xml`), `f=` then takes the first.
    pub name: &'static str,
    /// Its media type without parameters, lower case (`text/csv`).
    pub media_type: &'static str,
    pub select: Select,
}

impl Offer {
    pub const fn new(name: &'static str, media_type: &'static str) -> Self {
        Offer { name, media_type, select: Select::Any }
    }
    /// Chosen only by `f=` or by an `Accept` range naming `media_type`.
    pub const fn named(name: &'static str, media_type: &'static str) -> Self {
        Offer { name, media_type, select: Select::Named }
    }
    /// Chosen only by `f=`.
    pub const fn format(name: &'static str, media_type: &'static str) -> Self {
        Offer { name, media_type, select: Select::Format }
    }
}

/// Why no offer was chosen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// `f=` named no offer: what it said, and the names there are (`csv or json`, `one of
    /// csv, json, vtp`).
    UnknownFormat { given: String, names: String },
    /// `Accept` admits none of the offers: their media types, comma-separated.
    NotAcceptable(String),
}

impl From<Refusal> for ApiError {
    fn from(r: Refusal) -> Self {
        match r {
            Refusal::UnknownFormat { given, names } => {
                ApiError::BadRequest(format!("f must be {names}, not `{given}`"))
            }
            Refusal::NotAcceptable(types) => ApiError::NotAcceptable(types),
        }
    }
}

/// The offer a request asks for: the one `f` names (the decoded `?f=`, see
/// [`format_param`]), else the one `Accept` weighs highest (the first offered of a tie),
/// else (no `Accept`) the first offered that `Accept` may choose.
pub fn preferred(
    headers: &HeaderMap,
    f: Option<&str>,
    offered: &[Offer],
) -> Result<Offer, Refusal> {
    if let Some(f) = f {
        return offered.iter().find(|o| o.name == f).copied().ok_or_else(|| {
            Refusal::UnknownFormat { given: f.to_string(), names: format_names(offered) }
        });
    }
    let negotiable = || offered.iter().filter(|o| o.select != Select::Format);
    let accept = accept_header(headers);
    let ranges = accept.as_deref().map(ranges).unwrap_or_default();
    let chosen = if ranges.is_empty() {
        negotiable().next()
    } else {
        let mut best: Option<(&Offer, f32)> = None;
        for o in negotiable() {
            let Some(q) = weight(&ranges, o.media_type, o.select == Select::Named) else {
                continue;
            };
            if q > 0.0 && best.is_none_or(|(_, b)| q > b) {
                best = Some((o, q));
            }
        }
        best.map(|(o, _)| o)
    };
    chosen.copied().ok_or_else(|| {
        let mut types: Vec<&str> = Vec::new();
        for o in negotiable() {
            if !types.contains(&o.media_type) {
                types.push(o.media_type);
            }
        }
        Refusal::NotAcceptable(types.join(", "))
    })
}

/// Whether the `Accept` value `accept` admits the media type `ty` (`type/subtype`, lower
/// case): the most specific range that matches it has a weight above 0. An `Accept` with no
/// ranges admits everything.
pub fn accepts(accept: &str, ty: &str) -> bool {
    let ranges = ranges(accept);
    ranges.is_empty() || weight(&ranges, ty, false).is_some_and(|q| q > 0.0)
}

/// The decoded value of the first `f` parameter of a query string, if any.
pub fn format_param(query: Option<&str>) -> Option<String> {
    query?.split('&').find_map(|kv| {
        let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
        (percent_decoded(k) == "f").then(|| percent_decoded(v))
    })
}

/// `uri` without its `f` parameters (decoded names), the others kept as sent; `None` if it
/// has no query.
pub fn without_format_param(uri: &Uri) -> Option<Uri> {
    let q = uri.query()?;
    let kept: Vec<&str> = q
        .split('&')
        .filter(|kv| percent_decoded(kv.split_once('=').map_or(*kv, |(k, _)| k)) != "f")
        .collect();
    let pq = if kept.is_empty() {
        uri.path().to_string()
    } else {
        format!("{}?{}", uri.path(), kept.join("&"))
    };
    let mut parts = uri.clone().into_parts();
    parts.path_and_query = pq.parse().ok();
    Uri::from_parts(parts).ok()
}

/// A query component as `application/x-www-form-urlencoded` decodes it: `+` is a space,
/// `%XX` a byte; a `%` not followed by two hex digits stays as it is; bytes that are not
/// UTF-8 become U+FFFD.
fn percent_decoded(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        match b[i] {
            b'+' => out.push(b' '),
            b'%' if i + 2 < b.len() => match (hex(b[i + 1]), hex(b[i + 2])) {
                (Some(h), Some(l)) => {
                    out.push((h * 16 + l) as u8);
                    i += 2;
                }
                _ => out.push(b'%'),
            },
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Every `Accept` line of the request, joined; `None` without one (or one that is not
/// visible ASCII).
fn accept_header(headers: &HeaderMap) -> Option<String> {
    let lines: Vec<&str> =
        headers.get_all(header::ACCEPT).iter().filter_map(|v| v.to_str().ok()).collect();
    (!lines.is_empty()).then(|| lines.join(","))
}

/// One media range of `Accept`: `type/subtype` (lower case) and its weight.
#[derive(Debug)]
struct Range {
    ty: String,
    q: f32,
}

/// The ranges of an `Accept` value (empty ones skipped; a weight that does not parse is 1).
fn ranges(accept: &str) -> Vec<Range> {
    accept
        .split(',')
        .filter_map(|range| {
            let mut parts = range.split(';');
            let ty = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            if ty.is_empty() {
                return None;
            }
            let q = parts
                .filter_map(|p| p.split_once('='))
                .find(|(k, _)| k.trim().eq_ignore_ascii_case("q"))
                .and_then(|(_, v)| v.trim().parse::<f32>().ok())
                .unwrap_or(1.0);
            Some(Range { ty, q })
        })
        .collect()
}

/// The weight `ranges` give `ty`: that of the most specific range matching it (the first
/// of equals); `None` when none matches. `exact`: only a range naming `ty` counts.
fn weight(ranges: &[Range], ty: &str, exact: bool) -> Option<f32> {
    let major = ty.split_once('/').map_or(ty, |(m, _)| m);
    let mut best: Option<(u8, f32)> = None;
    for r in ranges {
        let specificity = if r.ty == ty {
            3
        } else if exact {
            continue;
        } else if r.ty.strip_suffix("/*") == Some(major) {
            2
        } else if r.ty == "*/*" || r.ty == "*" {
            1
        } else {
            continue;
        };
        if best.is_none_or(|(s, _)| specificity > s) {
            best = Some((specificity, r.q));
        }
    }
    best.map(|(_, q)| q)
}

/// The names of the offers for a message: `a or b`, or `one of a, b, c`.
fn format_names(offered: &[Offer]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for o in offered {
        if !names.contains(&o.name) {
            names.push(o.name);
        }
    }
    match names.as_slice() {
        [one] => one.to_string(),
        [a, b] => format!("{a} or {b}"),
        more => format!("one of {}", more.join(", ")),
    }
}

/// The middleware.
pub async fn check_accept(req: Request, next: Next) -> Response {
    let Some(accept) = accept_header(req.headers()) else {
        return next.run(req).await;
    };
    if format_param(req.uri().query()).is_some() {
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

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    const CSV: Offer = Offer::new("csv", "text/csv");
    const JSON: Offer = Offer::new("json", "application/json");

    fn accept(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_str(v).unwrap());
        h
    }

    fn pick(a: &str, offered: &[Offer]) -> Result<&'static str, Refusal> {
        preferred(&accept(a), None, offered).map(|o| o.name)
    }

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

    #[test]
    fn the_highest_weight_wins() {
        let both = [CSV, JSON];
        assert_eq!(pick("application/json", &both), Ok("json"));
        assert_eq!(pick("text/csv;q=0.5, application/json;q=0.9", &both), Ok("json"));
        assert_eq!(pick("text/csv;q=0.9, application/json;q=0.5", &both), Ok("csv"));
        // The regression: the first listed range used to win whatever its weight.
        assert_eq!(pick("text/csv;q=0, application/json", &both), Ok("json"));
        assert_eq!(pick("text/csv;q=0.1, application/json", &both), Ok("json"));
    }

    #[test]
    fn wildcards_match_and_the_most_specific_range_decides() {
        let both = [CSV, JSON];
        assert_eq!(pick("*/*", &both), Ok("csv"));
        assert_eq!(pick("*/*", &[JSON, CSV]), Ok("json"));
        assert_eq!(pick("text/*", &[JSON, CSV]), Ok("csv"));
        assert_eq!(pick("application/*", &both), Ok("json"));
        // `*/*` admits JSON at 0.5, `text/csv` names CSV at 1.
        assert_eq!(pick("*/*;q=0.5, text/csv", &[JSON, CSV]), Ok("csv"));
        // A named exclusion beats the wildcard that would admit it, in either order.
        assert_eq!(pick("*/*, text/csv;q=0", &both), Ok("json"));
        assert_eq!(pick("text/csv;q=0, */*", &both), Ok("json"));
        // And a type range beats `*/*`.
        assert_eq!(pick("text/*;q=0, */*;q=0.2", &both), Ok("json"));
        assert_eq!(pick("text/*;q=0.8, */*;q=0.2", &both), Ok("csv"));
    }

    #[test]
    fn zero_excludes_and_nothing_admitted_is_refused() {
        let both = [CSV, JSON];
        let refused = Err(Refusal::NotAcceptable("text/csv, application/json".into()));
        assert_eq!(pick("image/png", &both), refused);
        assert_eq!(pick("text/csv;q=0, application/json;q=0", &both), refused);
        assert_eq!(pick("*/*;q=0", &both), refused);
        assert_eq!(pick("image/png, text/*;q=0", &both), refused);
    }

    #[test]
    fn ties_and_no_accept_take_the_first_offered() {
        assert_eq!(pick("text/csv, application/json", &[JSON, CSV]), Ok("json"));
        assert_eq!(pick("application/json, text/csv", &[CSV, JSON]), Ok("csv"));
        assert_eq!(pick("text/csv;q=0.5, application/json;q=0.5", &[JSON, CSV]), Ok("json"));
        assert_eq!(preferred(&HeaderMap::new(), None, &[JSON, CSV]).unwrap(), JSON);
        assert_eq!(pick("", &[CSV, JSON]), Ok("csv"));
        assert_eq!(pick(" , ", &[CSV, JSON]), Ok("csv"));
    }

    #[test]
    fn named_offers_need_their_type_and_format_offers_need_f() {
        let page = [JSON, Offer::named("html", "text/html")];
        assert_eq!(pick("text/html", &page), Ok("html"));
        assert_eq!(
            pick("text/*", &page),
            Err(Refusal::NotAcceptable("application/json, text/html".into()))
        );
        assert_eq!(pick("*/*", &page), Ok("json"));
        let packing = [CSV, JSON, Offer::format("xyz", "chemical/x-xyz")];
        assert_eq!(
            pick("chemical/x-xyz", &packing).unwrap_err(),
            Refusal::NotAcceptable("text/csv, application/json".into())
        );
        let xyz = preferred(&accept("text/csv"), Some("xyz"), &packing).unwrap();
        assert_eq!(xyz.name, "xyz");
    }

    #[test]
    fn f_overrides_accept_and_an_unknown_f_lists_the_names() {
        let both = [CSV, JSON];
        assert_eq!(preferred(&accept("text/csv"), Some("json"), &both).unwrap(), JSON);
        assert_eq!(preferred(&accept("image/png"), Some("csv"), &both).unwrap(), CSV);
        let e = preferred(&HeaderMap::new(), Some("xml"), &both).unwrap_err();
        assert_eq!(e, Refusal::UnknownFormat { given: "xml".into(), names: "csv or json".into() });
        let three = [CSV, JSON, Offer::format("vtp", "model/vnd.vtk+xml")];
        let e = ApiError::from(preferred(&HeaderMap::new(), Some("x"), &three).unwrap_err());
        assert_eq!(e.to_string(), "f must be one of csv, json, vtp, not `x`");
    }

    #[test]
    fn the_format_parameter_is_percent_decoded() {
        let f = |u: &str| format_param(u.parse::<Uri>().unwrap().query());
        assert_eq!(f("/a?f=csv").as_deref(), Some("csv"));
        assert_eq!(f("/a?axis=x&f=c%73v").as_deref(), Some("csv"));
        assert_eq!(f("/a?%66=json").as_deref(), Some("json"));
        assert_eq!(f("/a?f").as_deref(), Some(""));
        assert_eq!(f("/a?f=a+b%2").as_deref(), Some("a b%2"));
        assert_eq!(f("/a?f=%zz").as_deref(), Some("%zz"));
        assert_eq!(f("/a?format=csv"), None);
        assert_eq!(f("/a"), None);
        let w = |u: &str| without_format_param(&u.parse().unwrap()).unwrap().to_string();
        assert_eq!(w("/jobs?f=json&status=running"), "/jobs?status=running");
        assert_eq!(w("/jobs/abc?%66=json"), "/jobs/abc");
        assert_eq!(w("/jobs?limit=1&f=html&after=x"), "/jobs?limit=1&after=x");
    }
}
