//! `/jobs/{id}/results...`: the stored files of a finished job, streamed from disk.
//!
//! Every body is a file of the job's results directory, so each has a `Content-Length` and a
//! strong `ETag` (job id, file name, size, modification time: the files never change once
//! published). When the client accepts gzip the body may be compressed on the fly, so the tag
//! is sent weak: a strong tag must not label two different byte streams.
//!
//! The viewer formats of the packing (`?f=vtp|lammps|xyz`) and the figures (`figures.rs`)
//! are made on first request by `render` (a child `powderbed export` or `powderbed
//! figures`) and cached in the job's directory; from then on they are stored files like the
//! others.

use crate::server::error::ApiError;
use crate::server::files::ResultFile;
use crate::server::model::JobStatus;
use crate::server::render;
use crate::server::routes::jobs::none_match;
use crate::server::state::{AppState, parse_id};
use axum::body::Body;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};
use tokio_util::io::ReaderStream;
use uuid::Uuid;

/// Read size of a streamed file.
const CHUNK: usize = 64 * 1024;

/// Query of the result endpoints.
#[derive(Debug, Default, Deserialize)]
pub struct ResultQuery {
    /// `csv` or `json` (packing also `vtp`, `lammps`, `xyz`); overrides `Accept`.
    f: Option<String>,
    /// `z` or `x` (porosity CSV only).
    axis: Option<String>,
    /// Most spheres of a `f=f32` packing: a larger bed comes as every k-th sphere.
    max: Option<String>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Csv,
    Json,
}

/// The job's results may be served, else the error that says why not.
pub(super) async fn ready(st: &AppState, id: Uuid) -> Result<(), ApiError> {
    let snap = st.snapshot(id).await?;
    match snap.rec.status {
        JobStatus::Successful => match snap.rec.expired {
            Some(at) => Err(ApiError::ResultsExpired {
                at: crate::server::model::rfc3339(at),
                why: snap.rec.expired_reason.unwrap_or_else(|| "the retention policy".into()),
            }),
            None => Ok(()),
        },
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
    Err(ApiError::NotAcceptable("text/csv, application/json".into()))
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
    let mut links = vec![
        json!({"href": base, "rel": "self", "type": "application/json"}),
        json!({"href": format!("/jobs/{id}"), "rel": "up", "type": "application/json"}),
        link(format!("{base}/packing?f=csv"), "text/csv", "packing (CSV)"),
        link(format!("{base}/packing?f=json"), "application/json", "packing (JSON)"),
        link(
            format!("{base}/packing?f=vtp"),
            media(ResultFile::PackingVtp),
            "packing (VTK XML PolyData, for ParaView)",
        ),
        link(
            format!("{base}/packing?f=lammps"),
            media(ResultFile::PackingLammps),
            "packing (LAMMPS dump, SI units, for OVITO and LIGGGHTS)",
        ),
        link(
            format!("{base}/packing?f=xyz"),
            media(ResultFile::PackingXyz),
            "packing (extended XYZ, micrometres, for OVITO and ASE)",
        ),
        link(
            format!("{base}/packing?f=f32"),
            media(ResultFile::PackingF32),
            "packing (little-endian float32 records, for the web page's 3D viewer)",
        ),
        link(format!("{base}/porosity"), "application/json", "porosity profiles (JSON)"),
        link(format!("{base}/porosity?f=csv&axis=z"), "text/csv", "porosity along z (CSV)"),
        link(format!("{base}/porosity?f=csv&axis=x"), "text/csv", "porosity along x (CSV)"),
        link(format!("{base}/figures"), "application/json", "figures (list)"),
        link(format!("{base}/job"), "application/json", "the job as it ran, with its seed"),
    ];
    if summary.get("spread").is_some_and(|s| !s.is_null()) {
        links.push(link(format!("{base}/layers"), "application/json", "layers (JSON)"));
        links.push(link(format!("{base}/layers?f=csv"), "text/csv", "layers (CSV)"));
    }
    let spread = super::figures::is_spread(&st, id).await;
    links.extend(super::figures::figure_links(&base, spread));
    Ok(axum::Json(json!({"jobID": id.to_string(), "summary": summary, "links": links}))
        .into_response())
}

/// The media type of a result file (without parameters, for links).
fn media(f: ResultFile) -> &'static str {
    f.media_type().split(';').next().unwrap_or("")
}

/// Whether `f` is made on first request rather than with the job.
fn on_request(f: ResultFile) -> bool {
    matches!(
        f,
        ResultFile::PackingVtp
            | ResultFile::PackingLammps
            | ResultFile::PackingXyz
            | ResultFile::PackingF32
    )
}

/// `GET /jobs/{id}/results/packing` (CSV, JSON, VTK XML, LAMMPS dump or extended XYZ).
pub async fn packing(
    State(st): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<ResultQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let file = match q.f.as_deref() {
        Some(f) => ResultFile::packing_format(f).ok_or_else(|| {
            ApiError::BadRequest(format!(
                "f must be one of {}, not `{f}`",
                ResultFile::packing_format_names()
            ))
        })?,
        None => match negotiate(&q, &headers, Format::Csv)? {
            Format::Csv => ResultFile::PackingCsv,
            Format::Json => ResultFile::PackingJson,
        },
    };
    let max = match (&q.max, file) {
        (None, _) => None,
        (Some(m), ResultFile::PackingF32) => {
            Some(m.parse::<u64>().ok().filter(|n| *n >= 1).ok_or_else(|| {
                ApiError::BadRequest(format!("max must be a positive integer, not `{m}`"))
            })?)
        }
        (Some(_), _) => return Err(ApiError::BadRequest("max applies to f=f32 only".into())),
    };
    ready(&st, id).await?;
    if on_request(file) {
        let dir = st.data.job_dir(id);
        let target = st.data.file(id, file);
        let args = vec![
            "export".to_string(),
            dir.to_string_lossy().into_owned(),
            "--format".to_string(),
            file.format_name().unwrap_or_default().to_string(),
        ];
        let had = tokio::fs::metadata(&target).await.is_ok();
        render::ensure(&worker_exe(&st)?, &target, &target, &args).await?;
        if !had {
            crate::server::retention::grown(&st.workers, id).await;
            ready(&st, id).await?; // the quota may have taken this very job
        }
    }
    if let Some(max) = max
        && let Some(resp) = super::subset::serve_f32_subset(&st, id, max, &headers).await?
    {
        return Ok(resp);
    }
    serve_file(&st, id, file, &headers).await
}

pub(super) fn worker_exe(st: &AppState) -> Result<std::path::PathBuf, ApiError> {
    st.settings
        .worker_exe()
        .map_err(|e| ApiError::Internal(format!("no executable to render with: {e}")))
}

/// `GET /jobs/{id}/results/job`: the job as it ran, with its seed (`job.json`): posted back
/// to `/jobs`, it makes the same bed.
pub async fn job(
    State(st): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    ready(&st, id).await?;
    serve_file(&st, id, ResultFile::Job, &headers).await
}

/// `GET /jobs/{id}/results/porosity` (JSON, or CSV along `axis`).
pub async fn porosity(
    State(st): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<ResultQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    if let Some(a) = q.axis.as_deref().filter(|a| !matches!(*a, "z" | "x")) {
        return Err(ApiError::BadRequest(format!("axis must be z or x, not `{a}`")));
    }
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

/// `GET /jobs/{id}/results/layers`: a spread job's layers, one row a layer (`layers.json`,
/// or with `?f=csv` or `Accept: text/csv` `layers.csv`, the CLI's bytes); 404 for a poured
/// job, which has neither file.
pub async fn layers(
    State(st): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<ResultQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let file = match negotiate(&q, &headers, Format::Json)? {
        Format::Json => ResultFile::LayersJson,
        Format::Csv => ResultFile::LayersCsv,
    };
    ready(&st, id).await?;
    if !tokio::fs::try_exists(st.data.file(id, file)).await.map_err(|e| missing(id, e))? {
        return Err(ApiError::NoLayers);
    }
    serve_file(&st, id, file, &headers).await
}

pub(super) fn missing(id: Uuid, e: std::io::Error) -> ApiError {
    // The store says successful but the file is gone: someone removed the data directory.
    ApiError::Internal(format!("results of {id} unreadable: {e}"))
}

/// A stored file to serve: where it is, the name its tag hashes, its media type and
/// `Content-Disposition`.
pub(super) struct Served {
    pub path: std::path::PathBuf,
    pub tag_name: String,
    pub media_type: &'static str,
    pub disposition: String,
}

/// Streams one result file: the viewer formats as attachments named `<jobID>.<ext>`, the
/// others inline under their own name.
async fn serve_file(
    st: &AppState,
    id: Uuid,
    file: ResultFile,
    headers: &HeaderMap,
) -> Result<Response, ApiError> {
    let disposition = if on_request(file) {
        format!("attachment; filename=\"{id}.{}\"", file.extension())
    } else {
        format!("inline; filename=\"{}\"", file.name())
    };
    let served = Served {
        path: st.data.file(id, file),
        tag_name: file.name().to_string(),
        media_type: file.media_type(),
        disposition,
    };
    serve_path(id, served, headers).await
}

/// Streams one stored file with `Content-Length` and an `ETag`, answering `If-None-Match`.
pub(super) async fn serve_path(
    id: Uuid,
    served: Served,
    headers: &HeaderMap,
) -> Result<Response, ApiError> {
    let path = &served.path;
    let f = tokio::fs::File::open(path).await.map_err(|e| missing(id, e))?;
    let meta = f.metadata().await.map_err(|e| missing(id, e))?;
    let tag = file_tag(id, &served.tag_name, &meta, &[], headers);
    let mut resp = if none_match(headers, &tag) {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        let body = Body::from_stream(ReaderStream::with_capacity(f, CHUNK));
        let mut r = Response::new(body);
        r.headers_mut().insert(header::CONTENT_LENGTH, HeaderValue::from(meta.len()));
        r.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(served.media_type));
        r
    };
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&tag) {
        h.insert(header::ETAG, v);
    }
    if let Ok(v) = HeaderValue::from_str(&served.disposition) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    h.insert(header::VARY, HeaderValue::from_static("accept, accept-encoding"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("private, max-age=0"));
    Ok(resp)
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
