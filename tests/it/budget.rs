//! The memory budget from the command line: jobs over it exit 2 naming their field, and the
//! estimate bounds the measured peak of real runs from above, within a factor of
//! [`ESTIMATE_FACTOR`].

use powderbed::budget::Footprint;
use std::process::Command;

/// The estimate of a job's peak memory is never below the measured peak, and at most this
/// many times it (the estimate assumes the loosest bed, the finest bins the distribution
/// allows, every grid level filled and every vector doubled).
const ESTIMATE_FACTOR: f64 = 4.0;

fn powderbed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_powderbed"))
}

/// Runs `powderbed run` on `job` with `args`; returns (exit code, stderr).
fn run(job: &str, args: &[&str]) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    run_in(dir.path(), job, args)
}

/// [`run`], writing into `dir/out`.
fn run_in(dir: &std::path::Path, job: &str, args: &[&str]) -> (i32, String) {
    let path = dir.join("job.json");
    std::fs::write(&path, job).unwrap();
    let out = powderbed()
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(dir.join("out"))
        .args(args)
        .output()
        .unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn jobs_over_the_budget_exit_2_naming_their_field() {
    let cases = [
        (
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":1000,"analysis":{"bin_um":1e-7}}"#,
            "/analysis/bin_um: the job needs about",
        ),
        (
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":1000,"analysis":{"segment_um":1e-4}}"#,
            "/analysis/segment_um: the job needs about",
        ),
        (
            r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":4000,"y_um":4000},"particles":2000000}"#,
            "/particles: the job needs about",
        ),
    ];
    for (job, expected) in cases {
        let (code, err) = run(job, &["--max-memory-mb", "100"]);
        assert_eq!(code, 2, "{job}: {err}");
        assert!(err.contains(expected), "{job}: {err}");
        assert!(err.contains("the limit is 100 MB (--max-memory-mb)"), "{err}");
        assert!(!err.contains("panicked") && !err.contains("backtrace"), "{err}");
    }
}

/// The issue's job ("No job can take the service down"): ten 1 um spheres on a periodic
/// 10 cm x 10 cm bed. Before 0.2.0 `powderbed run` aborted asking for 80 GB of surface
/// columns; the sparse grid and surface admit it under a 100 MB limit, and it finishes.
#[test]
fn a_sparse_giant_bed_runs_and_finishes() {
    let job = r#"{"psd":{"kind":"monodisperse","diameter_um":1},"box":{"x_um":1e5,"y_um":1e5},"particles":10}"#;
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = run_in(dir.path(), job, &["--max-memory-mb", "100"]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(dir.path().join("out/packing.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 10, "{csv}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["particles"], 10);
    assert_eq!(summary["rest_counts"]["floor"], 10);
    assert!(measured_peak(&err) < 100e6, "{err}");
}

/// The measured peak of `powderbed run` from its last line (`peak memory 12 MB`), bytes.
fn measured_peak(stderr: &str) -> f64 {
    let s = stderr.rsplit("peak memory ").next().unwrap();
    let mut words = s.split_whitespace();
    let v: f64 = words.next().unwrap().parse().unwrap();
    let unit = match words.next().unwrap().trim_end_matches(',') {
        "kB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        u => panic!("unit {u}"),
    };
    v * unit
}

#[test]
fn the_estimate_bounds_the_measured_peak_within_its_factor() {
    let preset = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/jobs/paper-904L-16um.json"
    ))
    .unwrap();
    let jobs = [
        // A single sphere: the baseline.
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},"particles":1,"seed":1}"#.to_string(),
        // The sphere records dominate.
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":1500,"y_um":1500},"particles":400000,"seed":1}"#.to_string(),
        // Walls and a layer height.
        r#"{"psd":{"kind":"uniform","min_um":5,"max_um":15},"box":{"x_um":600,"y_um":600,"z_um":150},"boundary":"walls","seed":2}"#.to_string(),
        // Adhesion, a lognormal powder: the paper's 904L layer.
        preset,
        // Size ratio 20 (90% by number of 1-1.2 um, 10% of 19-20 um): before the grid of
        // columns its several dense levels, counted filled to the top, put the estimate
        // beyond the factor; the columns' entries follow the spheres.
        r#"{"psd":{"kind":"table","basis":"number","bins":[{"min_um":1.0,"max_um":1.2,"fraction":0.9},{"min_um":19.0,"max_um":20.0,"fraction":0.1}]},"box":{"x_um":400,"y_um":400},"particles":100000,"seed":1}"#.to_string(),
        // The analysis dominates: two million x bins.
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":100,"seed":1,"analysis":{"bin_um":1e-4}}"#.to_string(),
    ];
    let check = |what: &str, estimate: f64, measured: f64, job: &str| {
        eprintln!(
            "{what}: estimate {:.1} MB, measured {:.1} MB: {job:.60}",
            estimate / 1e6,
            measured / 1e6
        );
        assert!(
            estimate >= measured,
            "{what}: the estimate {estimate} is below the peak {measured}: {job}"
        );
        assert!(
            estimate <= ESTIMATE_FACTOR * measured,
            "{what}: the estimate {estimate} is over {ESTIMATE_FACTOR} times the peak {measured}: {job}"
        );
    };
    for (i, job) in jobs.iter().enumerate() {
        let spec =
            powderbed::spec::JobSpec::from_json(job.as_bytes(), &Default::default()).unwrap();
        let footprint = Footprint::of(&spec, None);
        let dir = tempfile::tempdir().unwrap();
        let (code, err) = run_in(dir.path(), job, &[]);
        assert_eq!(code, 0, "{err}");
        check("job", footprint.job_peak_bytes() as f64, measured_peak(&err), job);
        // The process that draws the figures, for the larger beds.
        if i == 1 || i == 3 {
            let out = powderbed().arg("figures").arg(dir.path().join("out")).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{err}");
            check("figures", footprint.figures_peak_bytes() as f64, measured_peak(&err), job);
        }
    }
}
