//! Unit tests of studies: reading a request (every problem at its pointer), the expansion,
//! the planner's replay, the fit on known functions, the table's statistics.

use super::*;
use serde_json::{Value, json};

const BASE: &str = r#"{"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 60, "y_um": 60},
    "particles": 100, "adhesion": {"density_kg_m3": 7950}, "seed": 7}"#;

fn base() -> Value {
    serde_json::from_str(BASE).unwrap()
}

fn read(v: Value) -> Result<Study, crate::jobspec::ValidationErrors> {
    parse_study(&v, &StudyLimits::default(), || 99)
}

#[test]
fn grid_expands_in_row_order_with_common_seeds() {
    let s = read(json!({"base": base(), "seeds": 2,
        "vary": [{"field": "/box/x_um", "values": [50, 70]},
                 {"field": "/adhesion/gap_nm", "from": 10, "to": 1000, "steps": 3, "scale": "log"}]}))
    .unwrap();
    let StudyKind::Grid(g) = &s.kind else { panic!() };
    assert_eq!(g.axes[1].values[0], 10.0);
    assert_eq!(g.axes[1].values[2], 1000.0);
    assert!((g.axes[1].values[1] - 100.0).abs() < 1e-9);
    assert_eq!(g.points(), 6);
    assert_eq!(g.point(1), vec![50.0, g.axes[1].values[1]]);
    assert_eq!(g.point(3), vec![70.0, 10.0]);
    let Step::Run(jobs) = next_step(&s, &Results::new()) else { panic!() };
    assert_eq!(jobs.len(), 12);
    assert_eq!(jobs[0].name, "p000-seed7");
    assert_eq!(jobs[1].name, "p000-seed8");
    assert_eq!(jobs[7].name, "p003-seed8");
    // The absent gap is written in; the rest of the base is as given.
    assert_eq!(jobs[7].job["adhesion"], json!({"density_kg_m3": 7950, "gap_nm": 10}));
    assert_eq!(jobs[7].job["box"]["x_um"], json!(70));
    assert_eq!(jobs[7].job["seed"], json!(8));
}

#[test]
fn a_missing_seed_is_drawn_once_and_written_into_the_request() {
    let mut b = base();
    b.as_object_mut().unwrap().remove("seed");
    let s = read(json!({"base": b, "vary": [{"field": "/particles", "values": [50]}],
        "seeds": 3, "seed_policy": "distinct"}))
    .unwrap();
    assert_eq!(s.base_seed, 99);
    assert_eq!(s.request["base"]["seed"], json!(99));
    assert_eq!((s.seed(0, 2), s.seed(1, 0)), (101, 102));
    // A seed written as an integral float is the job's seed, not a reason to draw one.
    let mut b = base();
    b["seed"] = json!(7.0);
    let s = read(json!({"base": b, "vary": [{"field": "/particles", "values": [50]}]})).unwrap();
    assert_eq!(s.base_seed, 7);
}

#[test]
fn every_problem_is_reported_at_its_pointer() {
    let e = read(
        json!({"base": base(), "seeds": 0, "colour": 1, "measures": ["porosity", "particles"],
        "vary": [{"field": "/adhesion/gapnm", "values": [1]},
                 {"field": "/psd/kind", "from": 0, "to": 1, "steps": 1},
                 {"field": "/box/x_um", "values": [1]}]}),
    )
    .unwrap_err();
    let text = e.to_string();
    for p in ["/seeds", "/colour", "/measures/0", "/vary"] {
        assert!(e.has(p), "{p} missing in:\n{text}");
    }
    assert!(text.contains("porosity_bulk"), "the valid measures are listed:\n{text}");
    let e = read(json!({"base": base(),
        "vary": [{"field": "/adhesion/gapnm", "values": [1]}, {"field": "/psd/kind", "from": 0, "to": 1, "steps": 1}]}))
    .unwrap_err();
    let text = e.to_string();
    assert!(e.has("/vary/0/field") && text.contains("`/adhesion/gapnm`"), "{text}");
    assert!(e.has("/vary/1/field") && text.contains("`/psd/kind` is a string"), "{text}");
    assert!(e.has("/vary/1/steps"), "{text}");
    let e = read(json!({"base": base(), "vary": [{"field": "/spread/layer_um", "values": [1]}]}))
        .unwrap_err();
    assert!(e.to_string().contains("has no `/spread`"), "{e}");
    let e = read(json!({"base": base(), "vary": [{"field": "/seed", "values": [1]}]})).unwrap_err();
    assert!(e.has("/vary/0/field"), "{e}");
}

#[test]
fn bad_points_and_too_many_jobs_are_refused_before_anything_runs() {
    let e =
        read(json!({"base": base(), "vary": [{"field": "/adhesion/gap_nm", "values": [50, -1]}]}))
            .unwrap_err();
    assert!(e.has("/vary/0"), "{e}");
    assert!(e.to_string().contains("/adhesion/gap_nm = -1"), "{e}");
    let e = read(json!({"base": base(), "seeds": 100,
        "vary": [{"field": "/particles", "from": 10, "to": 100, "steps": 11}]}))
    .unwrap_err();
    assert!(e.has("/vary") && e.to_string().contains("1100 jobs"), "{e}");
    let e = read(json!({"base": base(),
        "vary": [{"field": "/particles", "from": 10, "to": 100, "steps": 1_000_000_000_000u64}]}))
    .unwrap_err();
    assert!(e.has("/vary/0/steps") && e.to_string().contains("max_study_jobs = 1000"), "{e}");
    let mut big = base();
    big["particles"] = json!(4_000_000);
    let e =
        read(json!({"base": big, "vary": [{"field": "/particles", "values": [1000, 6000000]}]}))
            .unwrap_err();
    assert!(e.has("/vary/0") && e.to_string().contains("= 6000000"), "{e}");
}

fn fit_study(target: f64, scale: &str, range: [f64; 2]) -> Study {
    let field = if scale == "log" { "/adhesion/gap_nm" } else { "/box/x_um" };
    read(json!({"base": base(), "fit": {"field": field, "range": range, "scale": scale,
        "measure": "segments_mean_porosity", "target": target, "tolerance": 1e-6, "seeds": 2}}))
    .unwrap()
}

/// Runs a study's plan with `f(job)` as each job's measures, counting the batches.
fn drive(s: &Study, f: impl Fn(&PointJob) -> f64) -> (Table, Option<FitOutcome>, usize) {
    let mut results = Results::new();
    let mut batches = 0;
    loop {
        match next_step(s, &results) {
            Step::Run(jobs) => {
                batches += 1;
                assert!(batches < 100);
                // Replaying gives the same jobs.
                assert_eq!(next_step(s, &results), Step::Run(jobs.clone()));
                for j in &jobs {
                    let mut m = vec![None; s.measures.len()];
                    m[0] = Some(f(j));
                    results.insert(j.key, Measured(m));
                }
            }
            Step::Done { table, fit } => return (table, fit, batches),
        }
    }
}

#[test]
fn fit_converges_on_a_monotone_function_and_says_when_the_target_is_outside() {
    // Seed noise of +-0.001 and a log-scale measure: 1 / ln(x).
    let s = fit_study(0.25, "log", [10.0, 1000.0]);
    assert_eq!(s.measures[0].name, "segments_mean_porosity");
    let (t, fit, batches) =
        drive(&s, |j| 1.0 / j.values[0].ln() + if j.seed % 2 == 0 { 1e-3 } else { -1e-3 });
    let fit = fit.unwrap();
    assert!(fit.reached, "{fit:?}");
    assert_eq!(fit.stop, Stop::Tolerance);
    assert!((fit.value.unwrap() - 4f64.exp()).abs() < 1e-3, "{fit:?}");
    assert!((fit.achieved_mean.unwrap() - 0.25).abs() <= 1e-6);
    assert!((fit.achieved_std.unwrap() - 2f64.sqrt() * 1e-3).abs() < 1e-12, "{fit:?}");
    assert_eq!(t.rows.len(), fit.evaluations.len());
    assert_eq!(batches, fit.evaluations.len() - 1, "the ends are one batch");
    assert!(t.rows.windows(2).all(|w| w[0].values[0] < w[1].values[0]), "rows sorted by value");
    // Unreachable: the means span [1/ln 1000, 1/ln 10] = [0.145, 0.434].
    let s = fit_study(0.6, "log", [10.0, 1000.0]);
    let (t, fit, _) = drive(&s, |j| 1.0 / j.values[0].ln());
    let fit = fit.unwrap();
    assert!(!fit.reached && fit.value.is_none() && fit.achieved_mean.is_none());
    assert_eq!(fit.stop, Stop::OutsideRange);
    assert_eq!(fit.span, Some([1.0 / 1000f64.ln(), 1.0 / 10f64.ln()]));
    assert_eq!(t.rows.len(), 2);
    // A step function: no mean within tolerance; the bracket closes on the step and the fit
    // reports the nearest point it evaluated, not reached.
    let s = fit_study(0.5, "linear", [50.0, 150.0]);
    let (_, fit, _) = drive(&s, |j| if j.values[0] < 81.4 { 0.0 } else { 1.0 });
    let fit = fit.unwrap();
    assert!(!fit.reached);
    assert!(matches!(fit.stop, Stop::Resolution | Stop::MaxEvaluations), "{fit:?}");
    assert!(fit.evaluations.len() as u64 <= DEFAULT_MAX_FIT_EVALUATIONS);
    let v = fit.value.unwrap();
    assert!(fit.evaluations.contains(&v));
}

#[test]
fn mean_and_sample_std() {
    assert_eq!(mean_std(&[Some(1.0)]), (Some(1.0), Some(0.0)));
    assert_eq!(mean_std(&[Some(1.0), Some(3.0)]), (Some(2.0), Some(2f64.sqrt())));
    assert_eq!(mean_std(&[Some(1.0), None]), (None, None));
}

#[test]
fn table_columns_and_csv() {
    let s = read(json!({"base": base(), "seeds": 2, "measures": ["particles", "porosity_bulk"],
        "vary": [{"field": "/particles", "values": [10, 20]}]}))
    .unwrap();
    let (t, _, _) = drive(&s, |j| j.values[0] + j.seed as f64);
    assert_eq!(
        t.columns(),
        [
            "/particles",
            "seeds",
            "particles_mean",
            "particles_std",
            "porosity_bulk_mean",
            "porosity_bulk_std",
            "jobs"
        ]
    );
    let mut csv = Vec::new();
    t.write_csv(&mut csv).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[1], "10,7 8,17.5,0.7071067811865476,,,p000-seed7 p000-seed8");
    assert_eq!(t.to_json()["rows"][1]["particles_mean"], json!(27.5));
    assert_eq!(t.to_json()["rows"][1]["porosity_bulk_std"], Value::Null);
}

#[test]
#[cfg(feature = "figures")]
fn the_figure_draws_one_line_a_value_of_the_second_axis() {
    let s = read(json!({"base": base(), "seeds": 2, "measures": ["particles", "porosity_bulk"],
        "vary": [{"field": "/adhesion/gap_nm", "from": 10, "to": 1000, "steps": 3, "scale": "log"},
                 {"field": "/box/x_um", "values": [50, 70]}]}))
    .unwrap();
    let (t, _, _) = drive(&s, |j| j.values[0] * j.values[1] + j.seed as f64);
    let l = crate::study::figure_layout(&s, &t, None);
    assert!(l.log_x);
    assert_eq!(l.x_desc, "/adhesion/gap_nm");
    assert_eq!(l.panels.len(), 2);
    let p = &l.panels[0];
    assert_eq!(p.series.len(), 2);
    assert_eq!(p.series[1].label, "/box/x_um = 70");
    let xs: Vec<f64> = p.series[1].points.iter().map(|q| q.0).collect();
    assert_eq!(
        xs,
        t.rows.iter().filter(|r| r.values[1] == 70.0).map(|r| r.values[0]).collect::<Vec<_>>()
    );
    // mean (x 70 + 7.5) and the std of seeds 7 and 8.
    assert_eq!(p.series[1].points[0], (10.0, 707.5, 0.5f64.sqrt()));
    // A measure with no value at any point draws no points.
    assert!(l.panels[1].series.iter().all(|s| s.points.is_empty()));
    let svg = crate::figures::draw_study(&l).unwrap();
    assert!(svg.contains("/box/x_um = 70"));
}

#[test]
fn only_the_first_fraction_of_a_two_component_mixture_has_a_complement() {
    let mono = |d: f64| json!({"kind": "monodisperse", "diameter_um": d});
    let mix = |n: usize| {
        let c: Vec<Value> = (0..n)
            .map(|i| json!({"fraction": 1.0 / n as f64, "psd": mono(5.0 + i as f64)}))
            .collect();
        json!({"psd": {"kind": "mixture", "components": c}})
    };
    let f = Field::resolve(&mix(2), "/psd/components/0/fraction").unwrap();
    assert_eq!(f.complement.as_deref(), Some("/psd/components/1/fraction"));
    let mut job = mix(2);
    f.set(&mut job, 0.25);
    assert_eq!(job["psd"]["components"][1]["fraction"], json!(0.75));
    assert_eq!(Field::resolve(&mix(2), "/psd/components/1/fraction").unwrap().complement, None);
    assert_eq!(Field::resolve(&mix(3), "/psd/components/0/fraction").unwrap().complement, None);
    assert!(
        Field::resolve(&mix(2), "/psd/components/2/fraction")
            .unwrap_err()
            .contains("no `/psd/components/2`")
    );
}

#[test]
fn the_disk_estimate_is_every_job_of_the_study() {
    let limits = StudyLimits::default();
    let one = |n: u64| {
        let mut job = base();
        job["particles"] = json!(n);
        let spec = crate::job::admit_job(job.to_string().as_bytes(), &limits.job).unwrap();
        crate::budget::Footprint::of(&spec, None).disk_bytes(true)
    };
    let (small, large) = (one(100), one(400));
    assert!(large > small && small > 0, "{small} {large}");
    let grid = read(json!({"base": base(), "seeds": 3,
        "vary": [{"field": "/particles", "values": [100, 400]}]}))
    .unwrap();
    assert_eq!(disk_bytes(&grid, &limits.job), 3 * (small + large));
    // A fit: its cap on evaluations, each at the larger end.
    let fit = read(json!({"base": base(), "fit": {"field": "/particles", "range": [400, 100],
        "measure": "porosity_apparent", "target": 0.5, "tolerance": 0.01, "seeds": 2,
        "max_evaluations": 5}}))
    .unwrap();
    assert_eq!(disk_bytes(&fit, &limits.job), 5 * 2 * large);
}
