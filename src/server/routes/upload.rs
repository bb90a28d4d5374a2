//! `POST /jobs` as `multipart/form-data`: the job (part `job`, JSON) and its explicit drops
//! as a CSV file (part `drops`, the format of `powderbed run --drops`), as
//! `curl -F job=@job.json -F drops=@drops.csv` sends them.
//!
//! The upload is read as the command line reads its two files: the job first, on its own
//! (every problem at its pointer), then the CSV against it by `jobspec::read_drops_csv` (every
//! bad row at `/drops/ROW/FIELD`). The drops then join the job as its `drops` array, and that
//! JSON is what is stored and admitted like any other job, so a job's process only ever
//! receives JSON and a job with uploaded drops is the same job as one that carried them.

use crate::jobspec::{self, Limits, SpecError};
use crate::server::error::ApiError;
use axum::body::Bytes;

/// The job of a multipart body, with its drops: JSON bytes to submit.
pub async fn job_with_drops(
    body: &Bytes,
    boundary: String,
    limits: &Limits,
) -> Result<Vec<u8>, ApiError> {
    let (job, drops) = parts(body.clone(), boundary).await?;
    let mut value = jobspec::parse_json(&job)?;
    let Some(csv) = drops else {
        return serde_json::to_vec(&value).map_err(|e| ApiError::Internal(e.to_string()));
    };
    if value.get("drops").is_some() {
        return Err(ApiError::Invalid(vec![jobspec::FieldError {
            pointer: "/drops".into(),
            detail: "given twice: in the job and as the `drops` part; send one".into(),
        }]));
    }
    let spec = jobspec::job_for_drops(&value, limits).map_err(SpecError::Invalid)?;
    let drops = jobspec::read_drops_csv(&csv[..], &spec, limits).map_err(SpecError::Invalid)?;
    // The job is an object (it was read as a job).
    value["drops"] = serde_json::to_value(drops).map_err(|e| ApiError::Internal(e.to_string()))?;
    serde_json::to_vec(&value).map_err(|e| ApiError::Internal(e.to_string()))
}

/// The `job` part and the `drops` part, if any.
async fn parts(body: Bytes, boundary: String) -> Result<(Bytes, Option<Bytes>), ApiError> {
    let unreadable = |e: multer::Error| {
        ApiError::BadRequest(format!("the multipart/form-data body cannot be read: {e}"))
    };
    let stream = futures_util::stream::once(async move { Ok::<_, std::convert::Infallible>(body) });
    let mut mp = multer::Multipart::new(stream, boundary);
    let (mut job, mut drops) = (None, None);
    while let Some(field) = mp.next_field().await.map_err(unreadable)? {
        let name = field.name().unwrap_or("").to_string();
        let slot = match name.as_str() {
            "job" => &mut job,
            "drops" => &mut drops,
            other => {
                return Err(ApiError::BadRequest(format!(
                    "unknown part `{other}`: send `job` (the job, JSON) and, optionally, \
                     `drops` (CSV with the header `diameter_um,x_um,y_um`)"
                )));
            }
        };
        if slot.is_some() {
            return Err(ApiError::BadRequest(format!("the part `{name}` is given twice")));
        }
        *slot = Some(field.bytes().await.map_err(unreadable)?);
    }
    let job = job.ok_or_else(|| {
        ApiError::BadRequest("no part `job`: send the job (JSON) as the part `job`".into())
    })?;
    Ok((job, drops))
}
