//! The wire format end to end: parsing, defaults, every error's pointer, the estimate, and
//! inputs that must be refused without a panic.

use super::*;
use serde_json::{Value, json};

pub(super) const EXAMPLE: &str = r#"{
  "psd": {"kind": "lognormal", "median_um": 8.0, "sigma": 0.5, "min_um": 1.0, "max_um": 16.0, "basis": "volume"},
  "box": {"x_um": 250.0, "y_um": 250.0, "z_um": 80.0},
  "particles": 30000,
  "boundary": "periodic",
  "adhesion": {"enabled": true, "hamaker_j": 1e-19, "gap_nm": 20.0, "density_kg_m3": 8000.0, "bond_threshold": 1.0},
  "seed": 42,
  "analysis": {"bin_um": 2.0, "segment_um": 40.0, "profile_y_um": 100.0}
}"#;

fn parse(v: &Value) -> Result<JobSpec, SpecError> {
    JobSpec::from_json(v.to_string().as_bytes(), &Limits::default())
}

fn invalid(v: &Value) -> ValidationErrors {
    match parse(v) {
        Err(SpecError::Invalid(e)) => e,
        other => panic!("expected invalid, got {other:?}"),
    }
}

fn malformed(v: &str) -> (String, String) {
    match JobSpec::from_json(v.as_bytes(), &Limits::default()) {
        Err(SpecError::Malformed { pointer, message }) => (pointer, message),
        other => panic!("expected malformed, got {other:?}"),
    }
}

fn minimal() -> Value {
    json!({"psd": {"kind": "monodisperse", "diameter_um": 10.0}, "box": {"x_um": 100.0, "y_um": 100.0}, "particles": 10})
}

#[test]
fn example_job_parses() {
    let spec = JobSpec::from_json(EXAMPLE.as_bytes(), &Limits::default()).unwrap();
    assert_eq!((spec.lx_um, spec.ly_um, spec.layer_height_um), (250.0, 250.0, Some(80.0)));
    assert_eq!(spec.particles, Some(30000));
    assert_eq!(spec.boundary, Boundary::Periodic);
    assert_eq!(spec.seed, Some(42));
    let a = spec.adhesion.unwrap();
    assert_eq!(
        (a.hamaker_j, a.gap_nm, a.density_kg_m3, a.bond_threshold),
        (1e-19, 20.0, 8000.0, 1.0)
    );
    assert_eq!(spec.analysis.profile_y_um, Some(100.0));
    assert_eq!((spec.psd.d_min(), spec.psd.d_max()), (1.0, 16.0));
    // Echo: the request serialises back to the same JSON.
    let req: JobRequest = serde_json::from_str(EXAMPLE).unwrap();
    let back: Value = serde_json::to_value(&req).unwrap();
    assert_eq!(back, serde_json::from_str::<Value>(EXAMPLE).unwrap());
}

#[test]
fn defaults_are_applied() {
    let spec = parse(&minimal()).unwrap();
    assert_eq!(spec.boundary, Boundary::Periodic);
    assert_eq!(spec.adhesion, None);
    assert_eq!(spec.seed, None);
    assert_eq!(spec.layer_height_um, None);
    assert_eq!(spec.analysis, AnalysisParams::default());
    assert_eq!(spec.psd, crate::psd::SizeDistribution::monodisperse(10.0));
    // Basis defaults to volume: a uniform table by volume has most spheres in its small bin.
    let mut v = minimal();
    v["psd"] = json!({"kind": "uniform", "min_um": 1.0, "max_um": 10.0});
    let by_volume = parse(&v).unwrap().psd;
    v["psd"]["basis"] = json!("volume");
    assert_eq!(parse(&v).unwrap().psd, by_volume);
    v["psd"]["basis"] = json!("number");
    assert!((parse(&v).unwrap().psd.sample(0.5) - 5.5).abs() < 1e-9);
    assert!(by_volume.sample(0.5) < 2.0);
}

#[test]
fn adhesion_forms() {
    let with = |a: Value| {
        let mut v = minimal();
        v["adhesion"] = a;
        parse(&v).unwrap().adhesion
    };
    let defaults = Adhesion {
        hamaker_j: 1e-19,
        gap_nm: DEFAULT_GAP_NM,
        density_kg_m3: 8000.0,
        bond_threshold: 1.0,
    };
    assert_eq!(with(json!(false)), None);
    assert_eq!(with(Value::Null), None);
    assert_eq!(with(json!(true)), Some(defaults));
    assert_eq!(with(json!({})), Some(defaults));
    assert_eq!(with(json!({"enabled": false, "gap_nm": 5.0})), None);
    assert_eq!(with(json!({"gap_nm": 5.0})), Some(Adhesion { gap_nm: 5.0, ..defaults }));
    let mut v = minimal();
    v["adhesion"] = json!({"gap": 5.0});
    let (ptr, msg) = malformed(&v.to_string());
    assert_eq!(ptr, "/adhesion/gap", "{msg}");
    v["adhesion"] = json!("yes");
    let (ptr, msg) = malformed(&v.to_string());
    assert_eq!(ptr, "/adhesion", "{msg}");
}

#[test]
fn every_mistake_at_once() {
    let v = json!({
        "psd": {"kind": "lognormal", "median_um": 8.0, "sigma": 0.5, "min_um": 20.0, "max_um": 16.0},
        "box": {"x_um": -5.0, "y_um": 50.0, "z_um": 0.0},
        "particles": 0,
        "adhesion": {"hamaker_j": 0.0, "gap_nm": -1.0, "density_kg_m3": 0.0, "bond_threshold": -0.5},
        "analysis": {"bin_um": 0.0, "segment_um": -1.0, "profile_y_um": 60.0}
    });
    let e = invalid(&v);
    for p in [
        "/psd/min_um",
        "/box/x_um",
        "/box/z_um",
        "/particles",
        "/adhesion/hamaker_j",
        "/adhesion/gap_nm",
        "/adhesion/density_kg_m3",
        "/adhesion/bond_threshold",
        "/analysis/bin_um",
        "/analysis/segment_um",
        "/analysis/profile_y_um",
    ] {
        assert!(e.has(p), "{p} missing from {:?}", e.pointers());
    }
    assert_eq!(e.0.len(), 11, "{e}");
    // Display: one line per problem.
    assert_eq!(e.to_string().lines().count(), 11);
    assert!(e.to_string().lines().all(|l| l.starts_with('/')));
}

#[test]
fn box_against_d_max() {
    let mut v = json!({
        "psd": {"kind": "lognormal", "median_um": 8.0, "sigma": 0.5, "min_um": 1.0, "max_um": 16.0},
        "box": {"x_um": 64.0, "y_um": 100.0},
        "particles": 10
    });
    let e = invalid(&v);
    assert_eq!(e.pointers(), ["/box/x_um"]);
    assert_eq!(e.0[0].detail, "must exceed 4 d_max = 64 um for a periodic bed");
    v["boundary"] = json!("walls");
    assert!(parse(&v).is_ok());
    v["box"]["y_um"] = json!(16.0);
    let e = invalid(&v);
    assert_eq!(e.pointers(), ["/box/y_um"]);
    assert_eq!(e.0[0].detail, "must exceed d_max = 16 um for a walled bed");
}

#[test]
fn a_stopping_rule_is_required() {
    let mut v = minimal();
    v.as_object_mut().unwrap().remove("particles");
    assert_eq!(invalid(&v).pointers(), ["/particles"]);
    v["box"]["z_um"] = json!(50.0);
    assert!(parse(&v).is_ok());
}

#[test]
fn estimated_count_and_limit() {
    let mut v = minimal();
    v.as_object_mut().unwrap().remove("particles");
    v["box"]["z_um"] = json!(50.0);
    let spec = parse(&v).unwrap();
    // 0.6 * 100 * 100 * 50 / (pi/6 * 1000) = 572.96 -> 573.
    assert_eq!(spec.estimated_spheres(), 573);
    v["particles"] = json!(100);
    assert_eq!(parse(&v).unwrap().estimated_spheres(), 100);
    v["particles"] = json!(1000);
    assert_eq!(parse(&v).unwrap().estimated_spheres(), 573);
    let small = Limits { max_particles: 500, ..Limits::default() };
    let e = match JobSpec::from_json(v.to_string().as_bytes(), &small) {
        Err(SpecError::Invalid(e)) => e,
        other => panic!("{other:?}"),
    };
    assert_eq!(e.pointers(), ["/box/z_um"]);
    v.as_object_mut().unwrap().remove("box");
    v["box"] = json!({"x_um": 100.0, "y_um": 100.0});
    v["particles"] = json!(501);
    let e = match JobSpec::from_json(v.to_string().as_bytes(), &small) {
        Err(SpecError::Invalid(e)) => e,
        other => panic!("{other:?}"),
    };
    assert_eq!(e.pointers(), ["/particles"]);
    assert!(e.0[0].detail.contains("501"));
}

#[test]
fn psd_errors_carry_their_pointer() {
    let cases = [
        (
            json!({"kind": "table", "bins": [{"min_um": 1.0, "max_um": 2.0, "fraction": 0.5},
                                          {"min_um": 2.0, "max_um": 3.0, "fraction": 0.4}]}),
            "/psd/bins",
        ),
        (json!({"kind": "table", "bins": []}), "/psd/bins"),
        (
            json!({"kind": "cumulative", "points": [{"d_um": 5.0, "passing_pct": 100.0}]}),
            "/psd/points",
        ),
        (
            json!({"kind": "cumulative", "points": [{"d_um": 5.0, "passing_pct": 3.0}, {"d_um": 6.0, "passing_pct": 100.0}]}),
            "/psd/points/0/passing_pct",
        ),
        (json!({"kind": "lognormal", "median_um": 8.0, "sigma": -0.5}), "/psd/sigma"),
        (
            json!({"kind": "normal", "mean_um": 8.0, "std_um": 1.0, "min_um": 9.0, "max_um": 4.0}),
            "/psd/min_um",
        ),
        (json!({"kind": "monodisperse", "diameter_um": 0.0}), "/psd/diameter_um"),
        (
            json!({"kind": "percentiles", "d10_um": 3.0, "d50_um": 2.0, "d90_um": 9.0}),
            "/psd/d50_um",
        ),
    ];
    for (psd, ptr) in cases {
        let mut v = minimal();
        v["psd"] = psd;
        let e = invalid(&v);
        assert_eq!(e.pointers(), [ptr], "{e}");
    }
}

#[test]
fn wrong_shapes_are_malformed_with_a_pointer() {
    let mut v = minimal();
    v["psd"]["kind"] = json!("gamma");
    let (ptr, msg) = malformed(&v.to_string());
    assert!(ptr.starts_with("/psd"), "{ptr}");
    assert!(msg.contains("gamma"), "{msg}");
    let mut v = minimal();
    v["psd"]["colour"] = json!("red");
    assert_eq!(malformed(&v.to_string()).0, "/psd/colour");
    let mut v = minimal();
    v["box"]["w_um"] = json!(3.0);
    assert_eq!(malformed(&v.to_string()).0, "/box/w_um");
    let mut v = minimal();
    v["extra"] = json!(1);
    assert_eq!(malformed(&v.to_string()).0, "/extra");
    let mut v = minimal();
    v["particles"] = json!(-3);
    assert_eq!(malformed(&v.to_string()).0, "/particles");
    let mut v = minimal();
    v["boundary"] = json!("open");
    assert_eq!(malformed(&v.to_string()).0, "/boundary");
    let mut v = minimal();
    v["psd"] =
        json!({"kind": "table", "bins": [{"min_um": 1.0, "max_um": 2.0, "fraction": 1.0, "x": 1}]});
    assert!(malformed(&v.to_string()).0.starts_with("/psd"));
    // A missing field is located at the field, not at its parent.
    assert_eq!(malformed("{}").0, "/psd");
    let mut v = minimal();
    v["box"].as_object_mut().unwrap().remove("y_um");
    assert_eq!(malformed(&v.to_string()).0, "/box/y_um");
    // Truncated input: the pointer says where serde stopped.
    let (ptr, msg) = malformed("{\"psd\": ");
    assert_eq!(ptr, "/psd");
    assert!(msg.contains("line 1"), "{msg}");
    assert_eq!(malformed(&format!("{} x", minimal())).0, "");
    let (ptr, msg) = malformed(
        r#"{"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 1e400, "y_um": 100}}"#,
    );
    assert_eq!(ptr, "/box/x_um", "{msg}");
    // Display of a malformed job: `/pointer: message`.
    let e = JobSpec::from_json(br#"{"psd": 3}"#, &Limits::default()).unwrap_err();
    assert!(e.to_string().starts_with("/psd: invalid type"), "{e}");
}

#[test]
fn infinite_values_from_code_are_invalid() {
    // serde_json refuses 1e400; a request built in code can still carry an infinity.
    let mut req: JobRequest = serde_json::from_value(minimal()).unwrap();
    req.bed.x_um = f64::INFINITY;
    req.bed.z_um = Some(f64::NAN);
    req.psd = PsdRequest::Uniform { min_um: 1.0, max_um: f64::INFINITY, basis: None };
    let e = JobSpec::from_request(&req, &Limits::default()).unwrap_err();
    assert_eq!(e.pointers(), ["/psd/max_um", "/box/x_um", "/box/z_um"], "{e}");
}

#[test]
fn nasty_inputs_do_not_panic() {
    let inputs = [
        "",
        "null",
        "[]",
        "{}",
        r#"{"psd": {"kind": "monodisperse", "diameter_um": 1e308}, "box": {"x_um": 1e308, "y_um": 1e308, "z_um": 1e308}}"#,
        r#"{"psd": {"kind": "monodisperse", "diameter_um": 1e-308}, "box": {"x_um": 1e308, "y_um": 1e308, "z_um": 1e308}}"#,
        r#"{"psd": {"kind": "uniform", "min_um": 1e-300, "max_um": 1e300}, "box": {"x_um": 1, "y_um": 1}, "particles": 18446744073709551615}"#,
        r#"{"psd": {"kind": "lognormal", "median_um": 1e300, "sigma": 1e300}, "box": {"x_um": 1, "y_um": 1}, "particles": 1}"#,
        r#"{"psd": {"kind": "normal", "mean_um": 5, "std_um": 1e-300, "min_um": 4, "max_um": 6}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "percentiles", "d10_um": 1, "d50_um": 1.0000000001, "d90_um": 1e6}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "percentiles", "d10_um": 1, "d50_um": 2, "d90_um": 3, "min_um": 0.999999, "max_um": 3.000001}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "table", "bins": []}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "table", "bins": [{"min_um": 1, "max_um": 1, "fraction": 1}]}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "cumulative", "points": [{"d_um": 1, "passing_pct": 0}]}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "cumulative", "points": []}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "cumulative", "points": [{"d_um": 1, "passing_pct": 0}, {"d_um": 1, "passing_pct": 100}]}, "box": {"x_um": 100, "y_um": 100}, "particles": 1}"#,
        r#"{"psd": {"kind": "lognormal", "median_um": 8, "sigma": -1}, "box": {"x_um": 100, "y_um": 100}, "particles": 1, "analysis": {"profile_y_um": -1}}"#,
    ];
    for s in inputs {
        let r = JobSpec::from_json(s.as_bytes(), &Limits::default());
        if let Ok(spec) = &r {
            let _ = spec.estimated_spheres();
        }
        let _ = r.map_err(|e| e.to_string());
    }
    // A few of these must be refused, not accepted.
    assert!(JobSpec::from_json(inputs[4].as_bytes(), &Limits::default()).is_err());
    assert!(JobSpec::from_json(inputs[6].as_bytes(), &Limits::default()).is_err());
    assert!(JobSpec::from_json(inputs[7].as_bytes(), &Limits::default()).is_err());
}
