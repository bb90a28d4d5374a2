//! `/jobs/{id}/results/figures[/NAME.svg|png]`: the list of figures, and one figure drawn on
//! first request (a child `powderbed figures DIR --only NAME [options]`, see `on_request`),
//! stored in the job's `figures/` directory and then served like every result file. A spread
//! job (its results hold `layers.json`) has every figure; a poured job all but `layers`.

use super::on_request::made;
use super::stored_file::{Served, missing, ready, serve};
use crate::figures::{Figure, Options, ViewColor};
use crate::server::error::ApiError;
use crate::server::files::ResultFile;
use crate::server::state::{AppState, parse_id};
use axum::extract::{Path, Query, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};

/// Whether job `id`'s results are a spread run's (they hold `layers.json`).
pub(super) async fn is_spread(st: &AppState, id: uuid::Uuid) -> bool {
    tokio::fs::try_exists(st.data.file(id, ResultFile::LayersJson)).await.unwrap_or(false)
}

/// The SVG and PNG links of every figure of a spread (`spread`) or poured bed under `base`
/// (`/jobs/{id}/results`).
pub(super) fn figure_links(base: &str, spread: bool) -> Vec<Value> {
    Figure::of_bed(spread)
        .iter()
        .flat_map(|f| {
            [("svg", "image/svg+xml"), ("png", "image/png")].map(|(ext, ty)| {
                json!({"href": format!("{base}/figures/{}.{ext}", f.name()), "rel": "item",
                       "type": ty, "title": format!("{} ({})", f.describe(), ext.to_uppercase())})
            })
        })
        .collect()
}

/// `GET /jobs/{id}/results/figures`: every figure, its options and links.
pub async fn list(
    State(st): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    ready(&st, id).await?;
    let spread = is_spread(&st, id).await;
    let base = format!("/jobs/{id}/results");
    let list: Vec<Value> = Figure::of_bed(spread)
        .iter()
        .map(|f| {
            let links: Vec<Value> = figure_links(&base, spread)
                .into_iter()
                .filter(|l| {
                    l["href"].as_str().is_some_and(|h| {
                        h.rsplit('/').next().and_then(|n| n.rsplit_once('.')).map(|(s, _)| s)
                            == Some(f.name())
                    })
                })
                .collect();
            json!({"name": f.name(), "title": f.describe(), "options": f.options(), "links": links})
        })
        .collect();
    let links = vec![
        json!({"href": format!("{base}/figures"), "rel": "self", "type": "application/json"}),
        json!({"href": base, "rel": "up", "type": "application/json"}),
    ];
    Ok(axum::Json(json!({"jobID": id.to_string(), "figures": list, "links": links}))
        .into_response())
}

/// Query of a figure: the options of `view` and `section` (ignored by the others).
#[derive(Debug, Default, Deserialize)]
pub struct FigureQuery {
    color: Option<String>,
    azimuth: Option<String>,
    elevation: Option<String>,
    y: Option<String>,
}

fn number(name: &str, v: &Option<String>) -> Result<Option<f64>, ApiError> {
    v.as_deref()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| ApiError::BadRequest(format!("{name} must be a number, not `{t}`")))
        })
        .transpose()
}

/// `GET /jobs/{id}/results/figures/{NAME}.{svg|png}`: one figure, drawn on first request.
pub async fn get(
    State(st): State<AppState>,
    Path((id, file)): Path<(String, String)>,
    Query(q): Query<FigureQuery>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let unknown = || {
        ApiError::NoSuchFigure(format!(
            "no figure `{file}`: figures are NAME.svg or NAME.png, NAME one of {}",
            Figure::names()
        ))
    };
    let (name, ext) = file.rsplit_once('.').ok_or_else(unknown)?;
    let fig = Figure::from_name(name).ok_or_else(unknown)?;
    let media_type = match ext {
        "svg" => "image/svg+xml",
        "png" => "image/png",
        _ => return Err(unknown()),
    };
    let d = Options::default();
    let color = match q.color.as_deref() {
        None => d.color,
        Some(c) => ViewColor::from_name(c).ok_or_else(|| {
            ApiError::BadRequest(format!("color must be diameter, rest or height, not `{c}`"))
        })?,
    };
    let opts = Options {
        color,
        azimuth_deg: number("azimuth", &q.azimuth)?.unwrap_or(d.azimuth_deg),
        elevation_deg: number("elevation", &q.elevation)?.unwrap_or(d.elevation_deg),
        section_y_um: number("y", &q.y)?,
    };
    // Everything but the plane can be checked before the job is known to have finished.
    opts.validate(f64::INFINITY).map_err(ApiError::BadRequest)?;
    ready(&st, id).await?;
    let ly = if opts.section_y_um.is_some() {
        let bytes = tokio::fs::read(st.data.file(id, ResultFile::Summary))
            .await
            .map_err(|e| missing(id, e))?;
        let s: crate::export::Summary = serde_json::from_slice(&bytes)
            .map_err(|e| ApiError::Internal(format!("summary.json of {id}: {e}")))?;
        s.box_um.y
    } else {
        f64::INFINITY
    };
    opts.validate(ly).map_err(ApiError::BadRequest)?;
    if fig.spread_only() && !is_spread(&st, id).await {
        return Err(ApiError::NoSuchFigure(format!(
            "`{}` is drawn for spread jobs only, and job {id} was poured; its figures: {}",
            fig.name(),
            Figure::of_bed(false).iter().map(|f| f.name()).collect::<Vec<_>>().join(", ")
        )));
    }
    let dir = st.data.job_dir(id);
    let stem = opts.file_stem(fig);
    let key = dir.join("figures").join(&stem);
    let target = dir.join("figures").join(format!("{stem}.{ext}"));
    let mut args = vec![
        "figures".to_string(),
        dir.to_string_lossy().into_owned(),
        "--only".to_string(),
        fig.name().to_string(),
        format!("--color={}", opts.color.name()),
        format!("--azimuth={}", opts.azimuth_deg),
        format!("--elevation={}", opts.elevation_deg),
    ];
    if let Some(y) = opts.section_y_um {
        args.push(format!("--section-y={y}"));
    }
    made(&st, id, &key, &target, &args).await?;
    let served = Served {
        tag_name: format!("figures/{stem}.{ext}"),
        media_type,
        disposition: format!("inline; filename=\"{id}-{stem}.{ext}\""),
        path: target,
    };
    serve(id, served, &headers).await
}
