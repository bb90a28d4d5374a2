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
    assert_eq!(invalid(&v).pointers(), ["/adhesion/gap"]);
    v["adhesion"] = json!("yes");
    assert_eq!(invalid(&v).pointers(), ["/adhesion"]);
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

/// Found by schemathesis: extreme numbers were written out in full (`5e-324` as 324
/// digits) in the messages; they keep their short form.
#[test]
fn extreme_numbers_stay_readable_in_messages() {
    let v = json!({
        "psd": {"kind": "table", "bins": [{"min_um": 5e-324, "max_um": 5e-324, "fraction": 1.0}]},
        "box": {"x_um": 100.0, "y_um": 100.0},
        "particles": 10
    });
    let e = invalid(&v);
    let detail = &e.0.iter().find(|p| p.pointer == "/psd/bins/0/min_um").expect("min_um").detail;
    assert_eq!(detail, "must be below max_um (5e-324)");
    assert!(e.0.iter().all(|p| p.detail.len() < 200), "{e:?}");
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
fn wrong_shapes_are_invalid_with_a_pointer_at_the_field() {
    let one = |v: &Value| {
        let e = invalid(v);
        assert_eq!(e.0.len(), 1, "{e}");
        e.0[0].clone()
    };
    let mut v = minimal();
    v["psd"]["kind"] = json!("gamma");
    let e = one(&v);
    assert_eq!(e.pointer, "/psd/kind");
    assert!(e.detail.contains("gamma"), "{e}");
    let mut v = minimal();
    v["psd"]["colour"] = json!("red");
    assert_eq!(one(&v).pointer, "/psd/colour");
    let mut v = minimal();
    v["box"]["w_um"] = json!(3.0);
    assert_eq!(one(&v).pointer, "/box/w_um");
    let mut v = minimal();
    v["extra"] = json!(1);
    assert_eq!(one(&v).pointer, "/extra");
    let mut v = minimal();
    v["particles"] = json!(-3);
    assert_eq!(one(&v).to_string(), "/particles: must be at least 1 (got -3)");
    let mut v = minimal();
    v["boundary"] = json!("open");
    assert_eq!(one(&v).pointer, "/boundary");
    let mut v = minimal();
    v["psd"] =
        json!({"kind": "table", "bins": [{"min_um": 1.0, "max_um": 2.0, "fraction": 1.0, "x": 1}]});
    assert_eq!(one(&v).pointer, "/psd/bins/0/x");
    v["psd"]["diameter_um"] = json!("x");
    assert_eq!(invalid(&v).pointers(), ["/psd/bins/0/x", "/psd/diameter_um"]);
    // A missing field is located at the field, not at its parent.
    assert_eq!(invalid(&json!({})).pointers(), ["/psd", "/box"]);
    let mut v = minimal();
    v["box"].as_object_mut().unwrap().remove("y_um");
    assert_eq!(one(&v).to_string(), "/box/y_um: is required");
    // A wrong type and a bad value elsewhere are reported together.
    let mut v = minimal();
    v["psd"]["diameter_um"] = json!("x");
    v["box"]["x_um"] = json!(-5);
    v["analysis"] = json!({"profile_y_um": 500});
    let e = invalid(&v);
    assert_eq!(e.pointers(), ["/psd/diameter_um", "/box/x_um"], "{e}");
    assert_eq!(e.0[0].to_string(), r#"/psd/diameter_um: must be a number, not "x""#);
    // Shape and cross-field problems together, each pointer once.
    let mut v = minimal();
    v["box"]["x_um"] = json!(-5);
    v["analysis"] = json!({"profile_y_um": 500, "bin_um": 0});
    let e = invalid(&v);
    assert_eq!(e.pointers(), ["/box/x_um", "/analysis/bin_um", "/analysis/profile_y_um"], "{e}");
    // Not JSON: malformed, the pointer says where the parser stopped.
    let (ptr, msg) = malformed("{\"psd\": ");
    assert_eq!(ptr, "/psd");
    assert!(msg.contains("line 1"), "{msg}");
    assert_eq!(malformed(&format!("{} x", minimal())).0, "");
    let (ptr, msg) = malformed(
        r#"{"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 1e400, "y_um": 100}}"#,
    );
    assert_eq!(ptr, "/box/x_um", "{msg}");
    // Display: `/pointer: message`.
    let e = JobSpec::from_json(br#"{"psd": 3}"#, &Limits::default()).unwrap_err();
    assert!(e.to_string().starts_with("/psd: must be an object, not 3"), "{e}");
}

#[test]
fn drops_in_the_job() {
    let mut v = minimal();
    v.as_object_mut().unwrap().remove("particles");
    v["drops"] = json!([{"diameter_um": 10, "x_um": 0, "y_um": 0}, {"diameter_um": 5, "x_um": 50, "y_um": 99.5}]);
    let spec = parse(&v).unwrap();
    assert_eq!(spec.drops.as_ref().unwrap().len(), 2);
    assert_eq!(spec.planned_total(None), (2, false));
    assert_eq!(spec.to_request(1).drops, spec.drops);
    // Checked as the command line's drops file is, at the same pointers.
    v["drops"] = json!([{"diameter_um": 11, "x_um": 100, "y_um": 0}, {"diameter_um": 5, "x_um": 1, "y_um": 100}]);
    v["particles"] = json!(3);
    let e = invalid(&v);
    assert_eq!(
        e.pointers(),
        ["/particles", "/drops/0/diameter_um", "/drops/0/x_um", "/drops/1/y_um"],
        "{e}"
    );
    v["drops"] = json!([]);
    assert!(invalid(&v).has("/drops"));
    let few = Limits { max_particles: 1, ..Limits::default() };
    v["drops"] = json!([{"diameter_um": 10, "x_um": 0, "y_um": 0}, {"diameter_um": 5, "x_um": 50, "y_um": 9}]);
    v.as_object_mut().unwrap().remove("particles");
    match JobSpec::from_json(v.to_string().as_bytes(), &few) {
        Err(SpecError::Invalid(e)) => assert_eq!(e.pointers(), ["/drops"], "{e}"),
        other => panic!("{other:?}"),
    }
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
        // Found by schemathesis: sizes near f64::MAX overflowed the tabulation's node count
        // (a capacity overflow panic, a 500).
        r#"{"psd": {"kind": "normal", "mean_um": 1.4497092851286766e+307, "std_um": 1.7471435408232293e+308, "min_um": 9.658848322950222e+306, "max_um": 2.2912235416960007e+307}, "box": {"x_um": 1.7846493832899324e+307, "y_um": 2.333545784487921e+287}, "particles": 1}"#,
        r#"{"psd": {"kind": "uniform", "min_um": 1e307, "max_um": 1.7e308}, "box": {"x_um": 1e308, "y_um": 1e308}, "particles": 1}"#,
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
