//! `powderbed study` end to end: a study equals its jobs run one by one; a fit converges on a
//! monotone measure and says when the target lies outside its range; bad studies exit 2
//! naming the pointer.

use serde_json::{Value, json};
use std::path::Path;
use std::process::{Command, Output};

fn powderbed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_powderbed"))
}

/// Runs `powderbed study` on `study` into `dir/out` with two threads.
fn study(dir: &Path, study: &Value) -> Output {
    let file = dir.join("study.json");
    std::fs::write(&file, serde_json::to_vec(study).unwrap()).unwrap();
    powderbed()
        .arg("study")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--threads", "2"])
        .output()
        .unwrap()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(
        &std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap()
}

fn base() -> Value {
    json!({"psd": {"kind": "uniform", "min_um": 6, "max_um": 12}, "box": {"x_um": 80, "y_um": 80},
           "particles": 600, "adhesion": {"density_kg_m3": 7950}, "seed": 11,
           "analysis": {"segment_um": 30}})
}

#[test]
fn a_study_equals_its_jobs_run_one_by_one() {
    let dir = tempfile::tempdir().unwrap();
    let measures = [
        "segments_mean_porosity",
        "porosity_apparent",
        "coordination_mean",
        "surface_roughness_um",
    ];
    let out = study(
        dir.path(),
        &json!({"base": base(), "seeds": 3, "measures": measures,
                "vary": [{"field": "/adhesion/gap_nm", "values": [40, 400]}]}),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let o = dir.path().join("out");
    let doc = read_json(&o.join("study.json"));
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let csv = std::fs::read_to_string(o.join("study.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "/adhesion/gap_nm,seeds,segments_mean_porosity_mean,segments_mean_porosity_std,\
         porosity_apparent_mean,porosity_apparent_std,coordination_mean_mean,coordination_mean_std,\
         surface_roughness_um_mean,surface_roughness_um_std,jobs"
    );
    for (row, line) in rows.iter().zip(lines) {
        let gap = row["/adhesion/gap_nm"].as_f64().unwrap();
        assert_eq!(row["seeds"], json!([11, 12, 13]));
        // Each job again, through the library, from its own JSON.
        let outs: Vec<_> = [11u64, 12, 13]
            .iter()
            .map(|&seed| {
                let mut job = base();
                job["adhesion"]["gap_nm"] = json!(gap);
                job["seed"] = json!(seed);
                let spec = crate::support::spec(&job.to_string());
                crate::support::run(&spec, seed).summary
            })
            .collect();
        let by_name = |s: &powderbed::export::Summary, m: &str| -> f64 {
            serde_json::to_value(s).unwrap()[m].as_f64().unwrap()
        };
        let mut cells = vec![];
        for m in measures {
            let xs: Vec<f64> = outs.iter().map(|s| by_name(s, m)).collect();
            let mean = xs.iter().sum::<f64>() / 3.0;
            let std = (xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / 2.0).sqrt();
            assert_eq!(row[format!("{m}_mean")].as_f64(), Some(mean), "{m} at gap {gap}");
            assert_eq!(row[format!("{m}_std")].as_f64(), Some(std), "{m} at gap {gap}");
            cells.push(format!("{mean},{std}"));
        }
        let jobs: Vec<String> = row["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap().to_string())
            .collect();
        assert_eq!(line, format!("{gap},11 12 13,{},{}", cells.join(","), jobs.join(" ")));
        // Every job's run directory is there, and its summary is the library's.
        for (name, s) in jobs.iter().zip(&outs) {
            let on_disk = read_json(&o.join("jobs").join(name).join("summary.json"));
            assert_eq!(on_disk["segments_mean_porosity"].as_f64(), s.segments_mean_porosity);
        }
    }
    // The two gaps give different beds (the study varied something).
    assert_ne!(rows[0]["porosity_apparent_mean"], rows[1]["porosity_apparent_mean"]);
    // One of the jobs through `powderbed run`: the same packing bytes.
    let first = rows[1]["jobs"][0].as_str().unwrap();
    let run_out = dir.path().join("run");
    let st = powderbed()
        .arg("run")
        .arg(o.join("jobs").join(first).join("job.json"))
        .arg("--out")
        .arg(&run_out)
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(
        std::fs::read(run_out.join("packing.csv")).unwrap(),
        std::fs::read(o.join("jobs").join(first).join("packing.csv")).unwrap()
    );
    for f in ["figures/study.svg", "figures/study.png"] {
        assert!(o.join(f).is_file(), "{f}");
    }
    roxmltree::Document::parse(&std::fs::read_to_string(o.join("figures/study.svg")).unwrap())
        .unwrap();
    // Run again on the same directory: every job is reused (its files are not written
    // again), the table is the same.
    let packing = o.join("jobs").join(first).join("packing.csv");
    let written = std::fs::metadata(&packing).unwrap().modified().unwrap();
    let again = study(
        dir.path(),
        &json!({"base": base(), "seeds": 3, "measures": measures,
                "vary": [{"field": "/adhesion/gap_nm", "values": [40, 400]}]}),
    );
    assert!(again.status.success());
    assert_eq!(std::fs::read_to_string(o.join("study.csv")).unwrap(), csv);
    assert_eq!(std::fs::metadata(&packing).unwrap().modified().unwrap(), written);
}

/// A fit of the layer height `box/z_um` to a number of spheres: monotone, and cheap.
fn fit_of_height(target: f64) -> Value {
    json!({"base": {"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 60, "y_um": 60, "z_um": 40}, "seed": 3},
           "fit": {"field": "/box/z_um", "range": [20, 120], "measure": "particles",
                   "target": target, "tolerance": 2, "seeds": 2}})
}

#[test]
fn a_fit_converges_on_a_monotone_measure_and_reports_an_unreachable_target() {
    let dir = tempfile::tempdir().unwrap();
    let out = study(dir.path(), &fit_of_height(250.0));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let o = dir.path().join("out");
    let fit = read_json(&o.join("fit.json"));
    assert_eq!(fit["reached"], json!(true), "{fit:#}");
    assert_eq!(fit["stop"], json!("tolerance"));
    let (value, mean) = (fit["value"].as_f64().unwrap(), fit["achieved_mean"].as_f64().unwrap());
    assert!((mean - 250.0).abs() <= 2.0, "{fit:#}");
    assert!(value > 20.0 && value < 120.0);
    // The value is a row of the table, with that mean; every evaluation is a row.
    let doc = read_json(&o.join("study.json"));
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), fit["evaluations"].as_array().unwrap().len());
    assert!(rows.len() <= 12);
    let hit =
        rows.iter().find(|r| r["/box/z_um"].as_f64() == Some(value)).expect("a row at the value");
    assert_eq!(hit["particles_mean"].as_f64(), Some(mean));
    assert_eq!(fit["achieved_std"], hit["particles_std"]);
    // The means seen are monotone in the height (the measure the fit relies on).
    let means: Vec<f64> = rows.iter().map(|r| r["particles_mean"].as_f64().unwrap()).collect();
    assert!(means.windows(2).all(|w| w[0] <= w[1]), "{means:?}");

    let dir = tempfile::tempdir().unwrap();
    let out = study(dir.path(), &fit_of_height(5000.0));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let fit = read_json(&dir.path().join("out/fit.json"));
    assert_eq!(fit["reached"], json!(false), "{fit:#}");
    assert_eq!(fit["stop"], json!("outside_range"));
    assert_eq!(fit["value"], Value::Null);
    assert_eq!(fit["achieved_mean"], Value::Null);
    let doc = read_json(&dir.path().join("out/study.json"));
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "the ends alone");
    let ends: Vec<f64> = rows.iter().map(|r| r["particles_mean"].as_f64().unwrap()).collect();
    assert_eq!(fit["span"], json!([ends[0], ends[1]]));
    assert!(ends[1] < 5000.0);
}

#[test]
fn bad_studies_exit_2_naming_the_pointer() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |s: Value| {
        let o = study(dir.path(), &s);
        assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(!dir.path().join("out/study.csv").exists());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e =
        refused(json!({"base": base(), "vary": [{"field": "/adhesion/gapnm", "values": [1, 2]}]}));
    assert!(e.contains("/vary/0/field: `/adhesion/gapnm` is not a numeric field"), "{e}");
    let e = refused(json!({"base": base(), "vary": [{"field": "/psd/kind", "values": [1, 2]}]}));
    assert!(
        e.contains("/vary/0/field: `/psd/kind` is a string in the base job, not a number"),
        "{e}"
    );
    let e = refused(json!({"base": base(), "vary": [{"field": "/box/y_um", "values": [1, 2]}]}));
    assert!(e.contains("/vary/0: at /box/y_um = 1: /box/y_um:"), "{e}");
    let e = refused(json!({"base": base(), "seeds": 40,
        "vary": [{"field": "/particles", "from": 100, "to": 1000, "steps": 10},
                 {"field": "/box/x_um", "values": [80, 90, 100]}]}));
    assert!(e.contains("/vary: the study needs 30 points x 40 seeds = 1200 jobs, more than max_study_jobs = 1000"), "{e}");
    let e = refused(
        json!({"base": base(), "fit": {"field": "/adhesion/gap_nm", "range": [0, 100], "scale": "log",
        "measure": "porosity", "target": 0.5}}),
    );
    for p in [
        "/fit/range: must be > 0",
        "/fit/measure: unknown measure `porosity`",
        "/fit/tolerance: is required",
    ] {
        assert!(e.contains(p), "{p} in:\n{e}");
    }
}

/// The classic binary-mixture curve: a fine and a coarse monodisperse powder (size ratio 6,
/// no adhesion) pack densest at a blend, not at either pure powder. The fine fraction is by
/// volume (the mixture's default basis); varying the first fraction sets the second to 1
/// minus it.
#[test]
fn a_blend_of_fine_and_coarse_packs_densest_strictly_inside_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let s = json!({"base": {"psd": {"kind": "mixture", "components": [
                        {"fraction": 0.5, "psd": {"kind": "monodisperse", "diameter_um": 6}},
                        {"fraction": 0.5, "psd": {"kind": "monodisperse", "diameter_um": 36}}]},
                    "box": {"x_um": 160, "y_um": 160, "z_um": 200}, "seed": 1},
                   "vary": [{"field": "/psd/components/0/fraction", "from": 0, "to": 1, "steps": 6}],
                   "seeds": 2, "measures": ["porosity_bulk", "particles"]});
    let out = study(dir.path(), &s);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let o = dir.path().join("out");
    let doc = read_json(&o.join("study.json"));
    let rows = doc["rows"].as_array().unwrap();
    let fine: Vec<f64> =
        rows.iter().map(|r| r["/psd/components/0/fraction"].as_f64().unwrap()).collect();
    assert_eq!(fine, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
    // The second fraction is 1 minus the first in every job.
    let job =
        read_json(&o.join("jobs").join(rows[1]["jobs"][0].as_str().unwrap()).join("job.json"));
    assert_eq!(job["psd"]["components"][1]["fraction"].as_f64(), Some(1.0 - 0.2));
    let phi: Vec<f64> = rows.iter().map(|r| r["porosity_bulk_mean"].as_f64().unwrap()).collect();
    let (at, min) = phi
        .iter()
        .enumerate()
        .fold((0, f64::INFINITY), |b, (i, &p)| if p < b.1 { (i, p) } else { b });
    assert!(at > 0 && at < phi.len() - 1, "minimum at an end: {phi:?}");
    // Clearly below both pure powders, by more than their seeds' spread.
    for end in [0, phi.len() - 1] {
        let std = rows[end]["porosity_bulk_std"].as_f64().unwrap();
        assert!(phi[end] - min > 0.02 + 2.0 * std, "{phi:?}");
    }
}
