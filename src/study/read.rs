//! A study request's parts read one at a time (`spec::parse_study` puts them together):
//! each reader returns the part or `None`, and pushes every problem it finds, at its JSON
//! pointer, onto one [`Problems`], so a request's problems are all reported at once.

use super::axis::{Axis, Scale};
use super::field::Field;
use super::fit::FitSpec;
use super::measure::{DEFAULT_MEASURES, Measure};
use super::spec::DEFAULT_MAX_FIT_EVALUATIONS;
use crate::jobspec::{FieldError, check_shape};
use serde_json::{Map, Value};

/// Problems found so far, at pointers.
#[derive(Default)]
pub(super) struct Problems(pub(super) Vec<FieldError>);

impl Problems {
    pub(super) fn push(&mut self, pointer: impl Into<String>, detail: impl Into<String>) {
        self.0.push(FieldError { pointer: pointer.into(), detail: detail.into() });
    }
}

/// Reads the members of an object that `allowed` names, reporting the others.
pub(super) fn object<'a>(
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

pub(super) fn count(
    v: Option<&Value>,
    at: &str,
    default: u64,
    min: u64,
    p: &mut Problems,
) -> Option<u64> {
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
pub(super) fn axis(
    v: &Value,
    at: &str,
    base: &Value,
    max_steps: u64,
    p: &mut Problems,
) -> Option<Axis> {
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

pub(super) fn measures(v: Option<&Value>, p: &mut Problems) -> Option<Vec<Measure>> {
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

pub(super) fn fit(v: &Value, base: &Value, p: &mut Problems) -> Option<(FitSpec, u64)> {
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
