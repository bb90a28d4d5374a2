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
use super::measure::{DEFAULT_MEASURES, Measure};
use crate::jobspec::{FieldError, JobSpec, Limits, SpecError, ValidationErrors, check_shape};
use serde_json::{Map, Value};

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

/// Problems found so far, at pointers.
#[derive(Default)]
struct Problems(Vec<FieldError>);

impl Problems {
    fn push(&mut self, pointer: impl Into<String>, detail: impl Into<String>) {
        self.0.push(FieldError { pointer: pointer.into(), detail: detail.into() });
    }
}

/// Reads the members of an object that `allowed` names, reporting the others.
fn object<'a>(
    v: &'a Value,
    at: &str,
    allowed: &[&str],
    p: &mut Problems,
) -> Option<&'a Map<String, Value>> {
    let Some(m) = v.as_object() else {
        p.push(at, "must be an object");
        return None;
    };
    for k in m.keys() {
        if !allowed.contains(&k.as_str()) {
            p.push(
                format!("{at}/{k}"),
                format!("unknown field; expected one of {}", allowed.join(", ")),
            );
        }
    }
    Some(m)
}

fn finite(v: Option<&Value>, at: &str, p: &mut Problems) -> Option<f64> {
    match v.map(|v| (v, v.as_f64())) {
        None => {
            p.push(at, "is required");
            None
        }
        Some((_, Some(x))) if x.is_finite() => Some(x),
        Some(_) => {
            p.push(at, "must be a finite number");
            None
        }
    }
}

fn count(v: Option<&Value>, at: &str, default: u64, min: u64, p: &mut Problems) -> Option<u64> {
    let Some(v) = v else { return Some(default) };
    match v.as_u64().or_else(|| {
        v.as_f64().filter(|f| f.fract() == 0.0 && *f >= 0.0 && *f < 1.8e19).map(|f| f as u64)
    }) {
        Some(n) if n >= min => Some(n),
        _ => {
            p.push(at, format!("must be an integer >= {min}"));
            None
        }
    }
}

fn scale(v: Option<&Value>, at: &str, p: &mut Problems) -> Option<Scale> {
    match v {
        None => Some(Scale::Linear),
        Some(s) => match s.as_str().and_then(Scale::from_name) {
            Some(sc) => Some(sc),
            None => {
                p.push(at, "must be \"linear\" or \"log\"");
                None
            }
        },
    }
}

/// Resolves a field pointer at `at` (`/vary/0/field`) against the base; `probe`, a value of
/// the field, asks the job's schema whether a number belongs there.
fn field(
    v: Option<&Value>,
    at: &str,
    base: &Value,
    probe: Option<f64>,
    p: &mut Problems,
) -> Option<Field> {
    let Some(ptr) = v.and_then(Value::as_str) else {
        p.push(at, "is required: a JSON pointer into the base job, e.g. \"/adhesion/gap_nm\"");
        return None;
    };
    let f = match Field::resolve(base, ptr) {
        Ok(f) => f,
        Err(e) => {
            p.push(at, e);
            return None;
        }
    };
    // A field the base omits: the schema says whether the job has a number there. A range
    // problem of the probe value is left to the points' admission, which names the value.
    let mut job = base.clone();
    f.set(&mut job, probe.unwrap_or(1.0));
    let not_numeric = |d: &str| {
        d.starts_with("is not a field")
            || (d.starts_with("must be a") && !d.starts_with("must be an integer"))
                && !d.starts_with("must be at")
    };
    if let Some(e) =
        check_shape(&job).into_iter().find(|e| e.pointer == ptr && not_numeric(&e.detail))
    {
        p.push(at, format!("`{ptr}` is not a numeric field of the job: it {}", e.detail));
        return None;
    }
    Some(f)
}

/// An axis at `at`; `max_steps` bounds a range's values before they are made (a study runs
/// at most `max_study_jobs` jobs, so no axis needs more values).
fn axis(v: &Value, at: &str, base: &Value, max_steps: u64, p: &mut Problems) -> Option<Axis> {
    let m = object(v, at, &["field", "values", "from", "to", "steps", "scale"], p)?;
    let sc = scale(m.get("scale"), &format!("{at}/scale"), p);
    let before = p.0.len();
    let values = match (
        m.get("values"),
        m.contains_key("from") || m.contains_key("to") || m.contains_key("steps"),
    ) {
        (Some(_), true) => {
            p.push(at, "give either `values` or `from`, `to` and `steps`, not both");
            None
        }
        (Some(vals), false) => match vals.as_array() {
            Some(a) if !a.is_empty() => {
                let xs: Vec<Option<f64>> = a
                    .iter()
                    .enumerate()
                    .map(|(i, x)| finite(Some(x), &format!("{at}/values/{i}"), p))
                    .collect();
                if let Some(Scale::Log) = sc {
                    for (i, x) in xs.iter().enumerate() {
                        if x.is_some_and(|x| x <= 0.0) {
                            p.push(format!("{at}/values/{i}"), "must be > 0 on a log scale");
                        }
                    }
                }
                xs.into_iter().collect::<Option<Vec<f64>>>()
            }
            _ => {
                p.push(format!("{at}/values"), "must be a non-empty array of numbers");
                None
            }
        },
        (None, true) => {
            let from = finite(m.get("from"), &format!("{at}/from"), p);
            let to = finite(m.get("to"), &format!("{at}/to"), p);
            let steps = match m.get("steps") {
                None => {
                    p.push(format!("{at}/steps"), "is required: the number of values, >= 2");
                    None
                }
                s => match count(s, &format!("{at}/steps"), 0, 2, p) {
                    Some(n) if n > max_steps => {
                        p.push(
                            format!("{at}/steps"),
                            format!("must be at most max_study_jobs = {max_steps}"),
                        );
                        None
                    }
                    n => n,
                },
            };
            if let (Some(Scale::Log), Some(a)) = (sc, from)
                && a <= 0.0
            {
                p.push(format!("{at}/from"), "must be > 0 on a log scale");
            }
            if let (Some(Scale::Log), Some(b)) = (sc, to)
                && b <= 0.0
            {
                p.push(format!("{at}/to"), "must be > 0 on a log scale");
            }
            match (from, to, steps, sc) {
                (Some(a), Some(b), Some(n), Some(s)) if p.0.len() == before => {
                    Some(s.spread(a, b, n as usize))
                }
                _ => None,
            }
        }
        (None, false) => {
            p.push(at, "give `values`, or `from`, `to` and `steps`");
            None
        }
    };
    let field = field(
        m.get("field"),
        &format!("{at}/field"),
        base,
        values.as_ref().and_then(|v| v.first().copied()),
        p,
    );
    Some(Axis { field: field?, values: values?, scale: sc? })
}

fn measures(v: Option<&Value>, p: &mut Problems) -> Option<Vec<Measure>> {
    let Some(v) = v else {
        return Some(DEFAULT_MEASURES.iter().filter_map(|n| Measure::named(n)).collect());
    };
    let Some(a) = v.as_array().filter(|a| !a.is_empty()) else {
        p.push("/measures", "must be a non-empty array of measure names");
        return None;
    };
    let mut out = Vec::new();
    for (i, n) in a.iter().enumerate() {
        let at = format!("/measures/{i}");
        match n.as_str().map(|s| (s, Measure::named(s))) {
            Some((_, Some(m))) if out.iter().any(|o: &Measure| o.name == m.name) => {
                p.push(at, format!("`{}` is listed twice", m.name));
            }
            Some((_, Some(m))) => out.push(m),
            Some((s, None)) => {
                p.push(at, format!("unknown measure `{s}`; expected one of {}", Measure::names()))
            }
            None => p.push(at, format!("must be a measure name, one of {}", Measure::names())),
        }
    }
    Some(out)
}

fn fit(v: &Value, base: &Value, p: &mut Problems) -> Option<(FitSpec, u64)> {
    let at = "/fit";
    let m = object(
        v,
        at,
        &["field", "range", "scale", "measure", "target", "tolerance", "seeds", "max_evaluations"],
        p,
    )?;
    let sc = scale(m.get("scale"), "/fit/scale", p);
    let range = match m.get("range").and_then(Value::as_array) {
        Some(r) if r.len() == 2 => {
            let a = finite(Some(&r[0]), "/fit/range/0", p);
            let b = finite(Some(&r[1]), "/fit/range/1", p);
            match (a, b) {
                (Some(a), Some(b)) if a == b => {
                    p.push("/fit/range", "must be two different values");
                    None
                }
                (Some(a), Some(b)) => {
                    if sc == Some(Scale::Log) && (a <= 0.0 || b <= 0.0) {
                        p.push("/fit/range", "must be > 0 at both ends on a log scale");
                    }
                    Some([a.min(b), a.max(b)])
                }
                _ => None,
            }
        }
        _ => {
            p.push("/fit/range", "is required: [from, to], two numbers");
            None
        }
    };
    let measure = match m.get("measure").and_then(Value::as_str) {
        Some(n) => match Measure::named(n) {
            Some(me) => Some(me),
            None => {
                p.push(
                    "/fit/measure",
                    format!("unknown measure `{n}`; expected one of {}", Measure::names()),
                );
                None
            }
        },
        None => {
            p.push("/fit/measure", format!("is required: one of {}", Measure::names()));
            None
        }
    };
    let target = finite(m.get("target"), "/fit/target", p);
    let tolerance = match finite(m.get("tolerance"), "/fit/tolerance", p) {
        Some(t) if t > 0.0 => Some(t),
        Some(_) => {
            p.push("/fit/tolerance", "must be > 0");
            None
        }
        None => None,
    };
    let seeds = count(m.get("seeds"), "/fit/seeds", 1, 1, p);
    let max_evaluations =
        count(m.get("max_evaluations"), "/fit/max_evaluations", DEFAULT_MAX_FIT_EVALUATIONS, 2, p);
    let field = field(m.get("field"), "/fit/field", base, range.map(|r| r[0]), p);
    Some((
        FitSpec {
            field: field?,
            range: range?,
            scale: sc?,
            measure: measure?.name,
            target: target?,
            tolerance: tolerance?,
            max_evaluations: max_evaluations?,
        },
        seeds?,
    ))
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
