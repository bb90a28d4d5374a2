//! A study request, validated into a [`Study`]: every problem at once, each at the JSON
//! pointer of its field in the request (`/vary/0/field`, `/fit/range/1`, `/base/box/x_um`),
//! in the job's error type ([`ValidationErrors`], or [`SpecError`] from bytes).
//!
//! ```json
//! {"base": JOB, "vary": [AXIS] or [AXIS, AXIS], "seeds": k, "seed_policy": "common",
//!  "measures": ["segments_mean_porosity"]}
//! {"base": JOB, "fit": {"field": POINTER, "range": [a, b], "scale": "linear",
//!  "measure": NAME, "target": t, "tolerance": e, "seeds": k, "max_evaluations": 12},
//!  "measures": [...]}
//! AXIS: {"field": POINTER, "values": [x, ...], "scale"?} or
//!       {"field": POINTER, "from": a, "to": b, "steps": n, "scale": "linear"|"log"}
//! ```
//!
//! Seeds: the base job's seed `s` (drawn when it names none, and written into the base: the
//! resolved request, [`Study::request`], reruns the same study) and `k` seeds a point
//! (default 1): with `seed_policy` `common` (the default) every point runs `s, s+1, ...,
//! s+k-1`, the same beds but for the field (common random numbers: differences between
//! points and a fit's bracketing are not blurred by seed noise); with `distinct`, point `p`
//! runs `s + p k + i`. Measures default to [`DEFAULT_MEASURES`]; a fit's measure comes
//! first (added when the list lacks it, moved to the front when it has it).

use super::axis::{Axis, Scale};
use super::expand::check_points;
use super::field::Field;
use super::fit::FitSpec;
use super::measure::Measure;
use super::read::{Problems, axis, count, fit, measures, object};
use crate::jobspec::{JobSpec, Limits, SpecError, ValidationErrors};
use serde_json::Value;

/// The default of [`StudyLimits::max_study_jobs`].
pub const DEFAULT_MAX_STUDY_JOBS: u64 = 1000;
/// A fit's default cap on evaluated points, both ends included.
pub const DEFAULT_MAX_FIT_EVALUATIONS: u64 = 12;
/// Most axes of a grid.
const MAX_AXES: usize = 2;

/// Limits on a study, from the deployment.
#[derive(Clone, Copy, Debug)]
pub struct StudyLimits {
    /// The limits every point-seed's job is admitted against, as a job's.
    pub job: Limits,
    /// Most jobs one study may run (point-seeds; a fit counts `max_evaluations x seeds`).
    pub max_study_jobs: u64,
}

impl Default for StudyLimits {
    fn default() -> Self {
        StudyLimits { job: Limits::default(), max_study_jobs: DEFAULT_MAX_STUDY_JOBS }
    }
}

/// Which seeds each point runs (module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SeedPolicy {
    #[default]
    /// Every point runs the same seeds (the base seed plus `0..k`): differences between points are not seed noise.
    Common,
    /// Each point runs its own seeds.
    Distinct,
}

/// A grid: every combination of the axes' values, the first axis outermost.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// One or two axes, on different fields.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// The number of points.
    pub fn points(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// The values of point `p` (`p < points()`), one per axis.
    pub fn point(&self, p: usize) -> Vec<f64> {
        let mut rest = p;
        let mut out = vec![0.0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            out[i] = a.values[rest % a.values.len()];
            rest /= a.values.len();
        }
        out
    }
}

/// What a study does.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyKind {
    /// A grid over one or two axes.
    Grid(Grid),
    /// A search of one field for a measure's target.
    Fit(FitSpec),
}

/// A validated study.
#[derive(Clone, Debug)]
pub struct Study {
    /// The base job, its seed written in.
    pub base: Value,
    /// The base job's seed.
    pub base_seed: u64,
    /// Seeds a point, `k >= 1`.
    pub seeds: u64,
    /// How the seeds are chosen.
    pub seed_policy: SeedPolicy,
    /// The measures of the table, in its column order (a fit's first).
    pub measures: Vec<Measure>,
    /// A grid or a fit.
    pub kind: StudyKind,
    /// The request as validated, the base's seed written in: what a service stores, and
    /// what reruns this very study.
    pub request: Value,
}

impl Study {
    /// Reads a study from its bytes (`SpecError::Malformed` when not JSON).
    pub fn from_json(
        bytes: &[u8],
        limits: &StudyLimits,
        draw_seed: impl FnOnce() -> u64,
    ) -> Result<Study, SpecError> {
        let v = crate::jobspec::parse_json(bytes)?;
        parse_study(&v, limits, draw_seed).map_err(SpecError::Invalid)
    }

    /// The varied fields, in column order.
    pub fn fields(&self) -> Vec<&Field> {
        match &self.kind {
            StudyKind::Grid(g) => g.axes.iter().map(|a| &a.field).collect(),
            StudyKind::Fit(f) => vec![&f.field],
        }
    }

    /// The scale of the first (plotted) axis.
    pub fn scale(&self) -> Scale {
        match &self.kind {
            StudyKind::Grid(g) => g.axes[0].scale,
            StudyKind::Fit(f) => f.scale,
        }
    }

    /// The seed of the `i`-th run of point `p`.
    pub fn seed(&self, p: usize, i: u64) -> u64 {
        match self.seed_policy {
            SeedPolicy::Common => self.base_seed.wrapping_add(i),
            SeedPolicy::Distinct => {
                self.base_seed.wrapping_add((p as u64).wrapping_mul(self.seeds)).wrapping_add(i)
            }
        }
    }

    /// The most jobs the study runs: a grid's points times seeds; a fit's cap on evaluations
    /// times seeds.
    pub fn max_jobs(&self) -> u64 {
        let points = match &self.kind {
            StudyKind::Grid(g) => g.points() as u64,
            StudyKind::Fit(f) => f.max_evaluations,
        };
        points.saturating_mul(self.seeds)
    }
}

/// Validates a parsed study request (module doc). `draw_seed` gives the base's seed when
/// the base job names none.
pub fn parse_study(
    v: &Value,
    limits: &StudyLimits,
    draw_seed: impl FnOnce() -> u64,
) -> Result<Study, ValidationErrors> {
    let mut p = Problems::default();
    let Some(top) =
        object(v, "", &["base", "vary", "seeds", "seed_policy", "measures", "fit"], &mut p)
    else {
        return Err(ValidationErrors(p.0));
    };
    let base_ok = match top.get("base") {
        None => {
            p.push("/base", "is required: the job every point starts from");
            false
        }
        Some(b) => match JobSpec::from_value(b, &limits.job) {
            Ok(_) => true,
            Err(e) => {
                for f in e.0 {
                    p.push(format!("/base{}", f.pointer), f.detail);
                }
                false
            }
        },
    };
    let mut base = top.get("base").cloned().unwrap_or(Value::Null);
    // The job's `seed` is an integer, written `7` or `7.0` (its schema's `integer`).
    let named = base.get("seed").and_then(|v| {
        v.as_u64().or_else(|| {
            v.as_f64().filter(|f| f.fract() == 0.0 && *f >= 0.0 && *f < 1.8e19).map(|f| f as u64)
        })
    });
    let base_seed = match named {
        Some(s) => s,
        None => {
            let s = draw_seed();
            if let Some(m) = base.as_object_mut() {
                m.insert("seed".into(), Value::from(s));
            }
            s
        }
    };
    let policy = match top.get("seed_policy").map(|s| s.as_str()) {
        None | Some(Some("common")) => Some(SeedPolicy::Common),
        Some(Some("distinct")) => Some(SeedPolicy::Distinct),
        Some(_) => {
            p.push("/seed_policy", "must be \"common\" or \"distinct\"");
            None
        }
    };
    let mut ms = measures(top.get("measures"), &mut p);
    let (kind, seeds) = match (top.get("vary"), top.get("fit")) {
        (Some(_), Some(_)) => {
            p.push("", "give either `vary` (a grid) or `fit`, not both");
            (None, None)
        }
        (None, None) => {
            p.push("", "give `vary` (a grid of points) or `fit` (a value to find)");
            (None, None)
        }
        (Some(vary), None) => {
            let seeds = count(top.get("seeds"), "/seeds", 1, 1, &mut p);
            let axes = match vary.as_array() {
                Some(a) if (1..=MAX_AXES).contains(&a.len()) => {
                    let axes: Vec<Option<Axis>> = a
                        .iter()
                        .enumerate()
                        .map(|(i, x)| {
                            axis(x, &format!("/vary/{i}"), &base, limits.max_study_jobs, &mut p)
                        })
                        .collect();
                    axes.into_iter().collect::<Option<Vec<Axis>>>()
                }
                _ => {
                    p.push("/vary", "must be an array of one or two axes");
                    None
                }
            };
            if let Some(ax) = &axes
                && ax.len() == 2
            {
                let (a, b) = (&ax[0].field, &ax[1].field);
                let clash = a.pointer == b.pointer
                    || a.complement.as_deref() == Some(&b.pointer)
                    || b.complement.as_deref() == Some(&a.pointer);
                if clash {
                    p.push(
                        "/vary/1/field",
                        format!("`{}` is set by the first axis already", b.pointer),
                    );
                }
            }
            (axes.map(|axes| StudyKind::Grid(Grid { axes })), seeds)
        }
        (None, Some(f)) => {
            if top.contains_key("seeds") {
                p.push("/seeds", "a fit gives its seeds as /fit/seeds");
            }
            match fit(f, &base, &mut p) {
                Some((spec, seeds)) => {
                    if let Some(ms) = &mut ms
                        && let Some(me) = Measure::named(spec.measure)
                    {
                        ms.retain(|m| m.name != me.name);
                        ms.insert(0, me);
                    }
                    (Some(StudyKind::Fit(spec)), Some(seeds))
                }
                None => (None, None),
            }
        }
    };
    let mut request = v.clone();
    if let Some(m) = request.as_object_mut() {
        m.insert("base".into(), base.clone());
    }
    let (Some(kind), Some(seeds), Some(seed_policy), Some(measures)) = (kind, seeds, policy, ms)
    else {
        return Err(ValidationErrors::capped(p.0));
    };
    let study = Study { base, base_seed, seeds, seed_policy, measures, kind, request };
    let jobs = study.max_jobs();
    if jobs > limits.max_study_jobs {
        let (at, what) = match &study.kind {
            StudyKind::Grid(g) => {
                ("/vary", format!("{} points x {} seeds", g.points(), study.seeds))
            }
            StudyKind::Fit(f) => (
                "/fit/max_evaluations",
                format!("at most {} evaluations x {} seeds", f.max_evaluations, study.seeds),
            ),
        };
        p.push(
            at,
            format!(
                "the study needs {what} = {jobs} jobs, more than max_study_jobs = {}",
                limits.max_study_jobs
            ),
        );
    }
    if base_ok && p.0.is_empty() {
        p.0.extend(check_points(&study, &limits.job));
    }
    if p.0.is_empty() { Ok(study) } else { Err(ValidationErrors::capped(p.0)) }
}
