//! `/jobs/{id}/results...`: the stored files of a finished job, streamed from disk
//! (`stored_file`: tags, `If-None-Match`, headers), in the representation `?f=` or `Accept`
//! asks for (`accept::preferred`; CSV or JSON, the packing's other formats by `f` only).
//!
//! The viewer formats of the packing (`?f=vtp|lammps|xyz|f32`) and the figures
//! (`figures.rs`) are made on first request (`on_request`) and cached in the job's
//! directory; from then on they are stored files like the others.

use super::on_request::made;
use super::stored_file::{Served, missing, ready, serve};
use crate::export::PACKING_FORMATS;
use crate::server::accept::{self, Offer};
use crate::server::error::ApiError;
use crate::server::files::ResultFile;
use crate::server::state::{AppState, parse_id};
use axum::extract::{Path, Query, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};
use uuid::Uuid;

/// Query of the result endpoints.
#[derive(Debug, Default, Deserialize)]
pub struct ResultQuery {
    /// `csv` or `json` (packing also `vtp`, `lammps`, `xyz`, `f32`); overrides `Accept`.
    f: Option<String>,
    /// `z` or `x` (porosity CSV only).
    axis: Option<String>,
    /// Most spheres of a `f=f32` packing: a larger bed comes as every k-th sphere.
    max: Option<String>,
}

/// The file of the representation asked for (`accept::preferred`, by `?f=` then `Accept`)
/// among `files`, each offered as its `Offer`; the first is the default.
fn choose(
    q: &ResultQuery,
    headers: &HeaderMap,
    files: &[(Offer, ResultFile)],
) -> Result<ResultFile, ApiError> {
    let offers: Vec<Offer> = files.iter().map(|(o, _)| *o).collect();
    let chosen = accept::preferred(headers, q.f.as_deref(), &offers)?;
    files
        .iter()
        .find(|(o, _)| *o == chosen)
        .map(|(_, f)| *f)
        .ok_or_else(|| ApiError::Internal("negotiation chose no offer".into()))
}

/// A result file offered as CSV or JSON (by its media type).
fn table(f: ResultFile) -> (Offer, ResultFile) {
    let ty = media(f);
    (Offer::new(if ty == "text/csv" { "csv" } else { "json" }, ty), f)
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

/// `GET /jobs/{id}/results/packing` (CSV, JSON, VTK XML, LAMMPS dump, extended XYZ or
/// float32 records; `Accept` chooses between CSV, the default, and JSON).
pub async fn packing(
    State(st): State<AppState>,
    Path(id): Path<String>,
    Query(q): Query<ResultQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let formats = PACKING_FORMATS.map(|f| {
        let name = f.format_name().unwrap_or_default();
        let offer = if on_request(f) { Offer::format } else { Offer::new };
        (offer(name, media(f)), f)
    });
    let file = choose(&q, &headers, &formats)?;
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
        made(&st, id, &target, &target, &args).await?;
    }
    if let Some(max) = max
        && let Some(resp) = super::subset::serve_f32_subset(&st, id, max, &headers).await?
    {
        return Ok(resp);
    }
    serve_file(&st, id, file, &headers).await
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
    let csv = match q.axis.as_deref().unwrap_or("z") {
        "z" => ResultFile::PorosityZ,
        "x" => ResultFile::PorosityX,
        a => return Err(ApiError::BadRequest(format!("axis must be z or x, not `{a}`"))),
    };
    let file = choose(&q, &headers, &[table(ResultFile::PorosityJson), table(csv)])?;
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
    let offers = [table(ResultFile::LayersJson), table(ResultFile::LayersCsv)];
    let file = choose(&q, &headers, &offers)?;
    ready(&st, id).await?;
    if !tokio::fs::try_exists(st.data.file(id, file)).await.map_err(|e| missing(id, e))? {
        return Err(ApiError::NoLayers);
    }
    serve_file(&st, id, file, &headers).await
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
    serve(id, served, headers).await
}
