//! A point-seed's job: the base job with the varied fields set and the seed written, an
//! ordinary job JSON that the command line runs and a service stores as it stores any job.
//! Before anything runs, every point of a grid (and both ends of a fit's range) is admitted
//! as a job is (`job::admit_job`: shape, values, memory and work against the limits); the
//! seed changes neither, so each point is admitted once, with its first seed. A fit's
//! interior points lie between admitted ends and are admitted again when they are planned
//! (`plan`), as a service admits a stored job when it starts.

use super::spec::{Study, StudyKind};
use crate::jobspec::{FieldError, Limits, SpecError};
use crate::math::Brief;
use serde_json::Value;

/// The job of one point (`values`, one per varied field) with `seed`.
pub fn point_job(study: &Study, values: &[f64], seed: u64) -> Value {
    let mut job = study.base.clone();
    for (f, &x) in study.fields().into_iter().zip(values) {
        f.set(&mut job, x);
    }
    if let Some(m) = job.as_object_mut() {
        m.insert("seed".into(), Value::from(seed));
    }
    job
}

/// A point's job admitted as a job is (`job::admit_job`), with the first seed (the seed
/// changes neither its validity nor its budget).
fn admit(
    study: &Study,
    values: &[f64],
    limits: &Limits,
) -> Result<crate::jobspec::JobSpec, SpecError> {
    let job = point_job(study, values, study.seed(0, 0));
    crate::job::admit_job(&serde_json::to_vec(&job).unwrap_or_default(), limits)
}

/// The problems of a point's job, as `at: at FIELD = x: /inner/pointer: detail`; `at` is
/// `axis_at(i)` for the field whose pointer the inner problem names, else `fallback`.
fn admit_point(
    study: &Study,
    values: &[f64],
    limits: &Limits,
    axis_at: &dyn Fn(usize) -> String,
    fallback: &str,
) -> Vec<FieldError> {
    let problems = match admit(study, values, limits) {
        Ok(_) => return Vec::new(),
        Err(SpecError::Invalid(e)) => e.0,
        Err(SpecError::Malformed { pointer, message }) => {
            vec![FieldError { pointer, detail: message }]
        }
    };
    let fields = study.fields();
    let at_point: Vec<String> =
        fields.iter().zip(values).map(|(f, x)| format!("{} = {}", f.pointer, Brief(*x))).collect();
    problems
        .into_iter()
        .map(|e| {
            let axis = fields.iter().position(|f| {
                e.pointer == f.pointer || f.complement.as_deref() == Some(e.pointer.as_str())
            });
            let inner = if e.pointer.is_empty() {
                e.detail
            } else {
                format!("{}: {}", e.pointer, e.detail)
            };
            FieldError {
                pointer: axis.map_or_else(|| fallback.to_string(), axis_at),
                detail: format!("at {}: {inner}", at_point.join(", ")),
            }
        })
        .collect()
}

/// Every problem of the study's points (module doc), each once.
pub(crate) fn check_points(study: &Study, limits: &Limits) -> Vec<FieldError> {
    let mut out: Vec<FieldError> = Vec::new();
    fn add(out: &mut Vec<FieldError>, v: Vec<FieldError>) {
        for e in v {
            if !out.contains(&e) {
                out.push(e);
            }
        }
    }
    match &study.kind {
        StudyKind::Grid(g) => {
            for p in 0..g.points() {
                add(
                    &mut out,
                    admit_point(study, &g.point(p), limits, &|i| format!("/vary/{i}"), "/vary"),
                );
                if out.len() > crate::jobspec::MAX_REPORTED_PROBLEMS {
                    break;
                }
            }
        }
        StudyKind::Fit(f) => {
            for (i, x) in f.range.iter().enumerate() {
                let at = format!("/fit/range/{i}");
                add(&mut out, admit_point(study, &[*x], limits, &|_| at.clone(), &at));
            }
        }
    }
    out
}

/// An upper bound of the bytes the results of every job of the study may hold (each job's
/// `budget::Footprint::disk_bytes` with the files a service makes on request): a grid's
/// points times their seeds; a fit's `max_evaluations` times its seeds at the larger of its
/// two ends (its interior points lie between them). Points that are not valid jobs count
/// nothing: [`check_points`] has refused the study already.
pub fn disk_bytes(study: &Study, limits: &Limits) -> u64 {
    let at = |values: &[f64]| {
        admit(study, values, limits).map_or(0, |spec| {
            crate::budget::Footprint::of(&spec, spec.drops.as_deref()).disk_bytes(true)
        })
    };
    match &study.kind {
        StudyKind::Grid(g) => (0..g.points())
            .map(|p| at(&g.point(p)))
            .fold(0u64, u64::saturating_add)
            .saturating_mul(study.seeds),
        StudyKind::Fit(f) => at(&[f.range[0]])
            .max(at(&[f.range[1]]))
            .saturating_mul(f.max_evaluations)
            .saturating_mul(study.seeds),
    }
}
