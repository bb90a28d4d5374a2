//! A job's `mixture` size distribution: its problems at their pointers (the shape check's and
//! the values' alike), and its record reading back to the same distribution.

use crate::jobspec::{JobSpec, Limits, PsdRequest};
use crate::psd::NESTED_MIXTURE;
use serde_json::json;

/// The problems of a job whose `psd` is `psd`, as `pointer: detail`.
fn job_problems(psd: serde_json::Value) -> Vec<String> {
    let job = json!({"psd": psd, "box": {"x_um": 400, "y_um": 400}, "particles": 100});
    match JobSpec::from_value(&job, &Limits::default()) {
        Ok(_) => vec![],
        Err(e) => e.0.into_iter().map(|f| format!("{}: {}", f.pointer, f.detail)).collect(),
    }
}

#[test]
fn a_job_s_mixture_problems_are_at_their_pointers_all_at_once() {
    let ln = json!({"kind": "lognormal", "median_um": 8, "sigma": 0.5});
    let ok = json!({"kind": "mixture", "components": [{"fraction": 0.0, "psd": ln}, {"fraction": 1.0, "psd": ln}]});
    assert!(job_problems(ok).is_empty());
    // A bad inner distribution (with a fraction of 0: still checked), a bad fraction and a
    // bad sum together.
    let bad = json!({"kind": "mixture", "components": [
        {"fraction": 0.0, "psd": {"kind": "uniform", "min_um": 5, "max_um": 2}},
        {"fraction": -0.5, "psd": ln},
        {"fraction": 0.7, "psd": {"kind": "lognormal", "median_um": 8, "sigma": 0.5, "min_um": 0}}]});
    let p = job_problems(bad);
    let mut pointers: Vec<&str> = p.iter().map(|s| s.split(": ").next().unwrap()).collect();
    pointers.sort();
    assert_eq!(
        pointers,
        [
            "/psd/components",
            "/psd/components/0/psd/min_um",
            "/psd/components/1/fraction",
            "/psd/components/2/psd/min_um",
        ],
        "{p:?}"
    );
    // 0 - 0.5 + 0.7, as summed in binary.
    assert!(p.iter().any(|s| s.contains("fractions sum to 0.1999")), "{p:?}");
    // Empty, and nested.
    let p = job_problems(json!({"kind": "mixture", "components": []}));
    assert_eq!(p, ["/psd/components: must have at least 1 element (has 0)"]);
    let inner = json!({"kind": "mixture", "components": [{"fraction": 1.0, "psd": ln}]});
    let p =
        job_problems(json!({"kind": "mixture", "components": [{"fraction": 1.0, "psd": inner}]}));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].starts_with("/psd/components/0/psd/kind: must be one of"), "{p:?}");
    // The values alone (a caller that skips the shape check) refuse it by the same pointer.
    let req: PsdRequest = serde_json::from_value(
        json!({"kind": "mixture", "components": [{"fraction": 1.0, "psd": inner}]}),
    )
    .unwrap();
    let e = req.to_distribution().unwrap_err();
    assert_eq!(e.0.len(), 1);
    assert_eq!(e.0[0].pointer, "/psd/components/0/psd/kind");
    assert_eq!(e.0[0].detail, NESTED_MIXTURE);
}

#[test]
fn a_job_s_mixture_reads_back_from_its_record() {
    let psd = json!({"kind": "mixture", "basis": "volume", "components": [
        {"fraction": 0.3, "psd": {"kind": "monodisperse", "diameter_um": 10}},
        {"fraction": 0.7, "psd": {"kind": "cumulative", "points": [{"d_um": 40, "passing_pct": 0}, {"d_um": 80, "passing_pct": 100}]}}]});
    let job = json!({"psd": psd, "box": {"x_um": 600, "y_um": 600}, "particles": 100, "seed": 3});
    let spec = JobSpec::from_value(&job, &Limits::default()).unwrap();
    let back = serde_json::to_value(spec.to_request(3)).unwrap();
    let again = JobSpec::from_value(&back, &Limits::default()).unwrap();
    assert_eq!(again.psd, spec.psd);
    assert_eq!((spec.psd.d_min(), spec.psd.d_max()), (10.0, 80.0));
}
