//! The job specification fuzzed from a fixed seed: a few thousand random and mutated jobs
//! through the admission (shape, values and memory budget) and, when admitted, a run capped
//! by small limits. Nothing panics or aborts, every rejection names a field, and the shape
//! check agrees with an independent JSON Schema validator (the `jsonschema` crate) on every
//! job: the schema the service publishes is exactly what it enforces.

use crate::support::test_rng::TestRng;
use powderbed::engine::NoObserver;
use powderbed::job::{admit_job, run_job};
use powderbed::jobspec::{Limits, SpecError, check_shape, job_json_schema};
use serde_json::{Map, Value, json};
use std::panic::{AssertUnwindSafe, catch_unwind};

const KINDS: [&str; 7] =
    ["monodisperse", "uniform", "normal", "lognormal", "percentiles", "table", "cumulative"];

/// Valid jobs to start mutating from: every distribution kind, walls, adhesion, stops.
fn seeds() -> Vec<Value> {
    let b = json!({"x_um": 120, "y_um": 120});
    vec![
        json!({"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": b, "particles": 200, "seed": 1}),
        json!({"psd": {"kind": "uniform", "min_um": 5, "max_um": 15, "basis": "number"}, "box": b, "particles": 150, "boundary": "walls"}),
        json!({"psd": {"kind": "normal", "mean_um": 10, "std_um": 2, "min_um": 5, "max_um": 15}, "box": {"x_um": 100, "y_um": 100, "z_um": 20}, "adhesion": true}),
        json!({"psd": {"kind": "lognormal", "median_um": 8, "sigma": 0.4, "min_um": 2, "max_um": 20}, "box": {"x_um": 150, "y_um": 150}, "particles": 100,
               "adhesion": {"hamaker_j": 1e-19, "gap_nm": 50, "density_kg_m3": 8000, "bond_threshold": 0.5}}),
        json!({"psd": {"kind": "percentiles", "d10_um": 4, "d50_um": 8, "d90_um": 14}, "box": b, "particles": 120, "analysis": {"bin_um": 1, "segment_um": 20, "profile_y_um": 50}}),
        json!({"psd": {"kind": "table", "bins": [{"min_um": 4, "max_um": 8, "fraction": 0.5}, {"min_um": 8, "max_um": 12, "fraction": 0.5}]}, "box": b, "particles": 100}),
        json!({"psd": {"kind": "cumulative", "points": [{"d_um": 3, "passing_pct": 0}, {"d_um": 8, "passing_pct": 50}, {"d_um": 16, "passing_pct": 100}]}, "box": {"x_um": 100, "y_um": 100}, "particles": 80, "seed": 7}),
    ]
}

/// A number a careless or hostile client might send.
fn nasty_number(rng: &mut TestRng) -> Value {
    let specials = [
        json!(0),
        json!(-1),
        json!(-0.0),
        json!(1e-300),
        json!(1e300),
        json!(1e-9),
        json!(1e9),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(0.5),
        json!(3),
        json!(1e15),
        json!(4.0000001),
    ];
    match rng.below(4) {
        0 => rng.pick(&specials).clone(),
        // Far off: 10 scaled by 10^(-6..6).
        1 => json!(10.0 * 10f64.powf(12.0 * rng.unit() - 6.0)),
        // Near a sensible value: 3 to 30.
        _ => json!(3.0 * 10f64.powf(rng.unit())),
    }
}

fn other_type(rng: &mut TestRng) -> Value {
    rng.pick(&[json!("x"), json!(true), json!(null), json!([]), json!({}), json!([1, 2])]).clone()
}

/// Every path (object keys and array indices) in `v`.
fn paths(v: &Value, here: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                here.push(PathStep::Key(k.clone()));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                here.push(PathStep::Index(i));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum PathStep {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut Value, path: &[PathStep]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, s| match s {
        PathStep::Key(k) => v.get_mut(k.as_str()),
        PathStep::Index(i) => v.get_mut(*i),
    })
}

/// One mutation of `job` at a random place.
fn mutate(rng: &mut TestRng, job: &mut Value) {
    let mut all = Vec::new();
    paths(job, &mut Vec::new(), &mut all);
    let path = rng.pick(&all).clone();
    let (parent_path, last) = path.split_at(path.len() - 1);
    match rng.below(7) {
        0 | 1 => {
            if let Some(v) = at(job, &path) {
                *v = nasty_number(rng);
            }
        }
        2 => {
            if let Some(v) = at(job, &path) {
                *v = other_type(rng);
            }
        }
        3 => {
            // Remove the field or element.
            if let Some(parent) = at(job, parent_path) {
                match (&last[0], parent) {
                    (PathStep::Key(k), Value::Object(m)) => {
                        m.remove(k);
                    }
                    (PathStep::Index(i), Value::Array(a)) => {
                        a.remove(*i);
                    }
                    _ => {}
                }
            }
        }
        4 => {
            // An unknown field next to it.
            if let Some(Value::Object(m)) = at(job, parent_path) {
                m.insert("surprise".into(), json!(1));
            }
        }
        5 => {
            // Another distribution kind with the same fields.
            if let Some(psd) = job.get_mut("psd").and_then(Value::as_object_mut) {
                psd.insert("kind".into(), json!(rng.pick(&KINDS)));
            }
        }
        _ => {
            // Duplicate an array's element, or empty it.
            if let Some(Value::Array(a)) = at(job, parent_path) {
                if rng.below(2) == 0 {
                    a.clear();
                } else if let Some(x) = a.first().cloned() {
                    a.push(x);
                }
            }
        }
    }
}

/// A job built from nothing: random kind, random fields.
fn random_job(rng: &mut TestRng) -> Value {
    let mut psd = Map::new();
    psd.insert("kind".into(), json!(rng.pick(&KINDS)));
    for f in [
        "diameter_um",
        "min_um",
        "max_um",
        "mean_um",
        "std_um",
        "median_um",
        "sigma",
        "d10_um",
        "d50_um",
        "d90_um",
    ] {
        if rng.below(3) == 0 {
            psd.insert(f.into(), nasty_number(rng));
        }
    }
    let mut job =
        json!({"psd": psd, "box": {"x_um": nasty_number(rng), "y_um": nasty_number(rng)}});
    if rng.below(2) == 0 {
        job["particles"] = nasty_number(rng);
    }
    if rng.below(3) == 0 {
        job["box"]["z_um"] = nasty_number(rng);
    }
    if rng.below(3) == 0 {
        job["analysis"] = json!({"bin_um": nasty_number(rng), "segment_um": nasty_number(rng)});
    }
    if rng.below(4) == 0 {
        job["boundary"] = json!(rng.pick(&["walls", "periodic", "open"]));
    }
    job
}

#[test]
fn thousands_of_random_and_mutated_jobs_never_panic_and_every_rejection_names_a_field() {
    let limits = Limits {
        max_particles: 300,
        max_memory_bytes: 64_000_000,
        memory_setting: "max_job_memory_mb",
        figures: false,
    };
    let mut rng = TestRng::new(0x005E_ED0F_F022);
    let bases = seeds();
    let schema = jsonschema::validator_for(&job_json_schema()).expect("the job schema compiles");
    let (mut admitted, mut shape, mut values) = (0, 0, 0);
    for case in 0..3000 {
        let job = if case % 4 == 3 {
            random_job(&mut rng)
        } else {
            let mut j = rng.pick(&bases).clone();
            for _ in 0..[1, 1, 1, 2, 3][rng.below(5)] {
                mutate(&mut rng, &mut j);
            }
            j
        };
        let text = job.to_string();
        let shape_problems = check_shape(&job);
        assert_eq!(
            shape_problems.is_empty(),
            schema.is_valid(&job),
            "case {case}: the shape check ({shape_problems:?}) and jsonschema disagree: {text}"
        );
        let admitted_job = catch_unwind(AssertUnwindSafe(|| admit_job(text.as_bytes(), &limits)))
            .unwrap_or_else(|_| panic!("admission panicked on case {case}: {text}"));
        match admitted_job {
            Ok(spec) => {
                admitted += 1;
                assert!(shape_problems.is_empty(), "case {case}: admitted a misshapen job: {text}");
                let ran = catch_unwind(AssertUnwindSafe(|| {
                    run_job(&spec, case as u64, None, &mut NoObserver)
                        .map(|o| o.packing.spheres.len())
                }));
                match ran {
                    Ok(Ok(n)) => {
                        assert!(n > 0, "case {case}: an admitted job placed nothing: {text}")
                    }
                    Ok(Err(e)) => panic!("case {case}: an admitted job failed ({e}): {text}"),
                    Err(_) => panic!("case {case}: the run panicked: {text}"),
                }
            }
            Err(SpecError::Malformed { message, .. }) => {
                panic!("case {case}: JSON refused as not JSON ({message}): {text}")
            }
            Err(SpecError::Invalid(errs)) => {
                if shape_problems.is_empty() {
                    values += 1
                } else {
                    shape += 1
                }
                assert!(!errs.0.is_empty());
                for e in &shape_problems {
                    assert!(errs.0.contains(e), "case {case}: {e} not reported: {text}");
                }
                for e in &errs.0 {
                    assert!(
                        e.pointer.starts_with('/'),
                        "case {case}: `{}` names no field: {text}",
                        e.detail
                    );
                    assert!(!e.detail.is_empty());
                }
            }
        }
    }
    eprintln!(
        "fuzz: {admitted} admitted and run, {shape} refused for their shape, {values} for their values"
    );
    // The fuzzer reaches every outcome often (at least one case in twenty each): a change that
    // made it reach only one would test nothing.
    assert!(admitted > 150 && shape > 150 && values > 150, "{admitted} {shape} {values}");
}
