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
            "/analysis/segment_um: the job needs more than 1 EB of memory",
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

/// The corpus of the estimate (issue 17), each case small enough to run in seconds: its name,
/// its job, and whether its figures are drawn and measured too. `docs/service.md` lists the
/// figures this test prints (`cargo test --release --locked --test it
/// budget::the_estimate_bounds -- --nocapture`).
fn corpus() -> Vec<(&'static str, String, bool)> {
    let preset = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/jobs/paper-904L-16um.json"
    ))
    .unwrap();
    let fine = r#"{"psd":{"kind":"lognormal","median_um":0.5,"sigma":0.3,"min_um":0.01,"max_um":2},"box":{"x_um":5000,"y_um":5000},"particles":100,"seed":1}"#;
    vec![
        // A single sphere: the baseline.
        ("one sphere", r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},"particles":1,"seed":1}"#.to_string(), false),
        // The sphere records dominate.
        ("400,000 spheres of 10 um", r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":1500,"y_um":1500},"particles":400000,"seed":1}"#.to_string(), true),
        // Walls and a layer height.
        ("walls, a 150 um layer", r#"{"psd":{"kind":"uniform","min_um":5,"max_um":15},"box":{"x_um":600,"y_um":600,"z_um":150},"boundary":"walls","seed":2}"#.to_string(), false),
        // Adhesion, a lognormal powder: the paper's 904L layer.
        ("the 904L preset (adhesion)", preset, true),
        // Size ratio 20 (90% by number of 1-1.2 um, 10% of 19-20 um): before the grid of
        // columns its several dense levels, counted filled to the top, put the estimate
        // beyond the factor; the columns' entries follow the spheres.
        ("size ratio 20", r#"{"psd":{"kind":"table","basis":"number","bins":[{"min_um":1.0,"max_um":1.2,"fraction":0.9},{"min_um":19.0,"max_um":20.0,"fraction":0.1}]},"box":{"x_um":400,"y_um":400},"particles":100000,"seed":1}"#.to_string(), false),
        // The analysis dominates: two million x bins.
        ("2 10^6 x bins (bin_um 1e-4)", r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":200,"y_um":200},"particles":100,"seed":1,"analysis":{"bin_um":1e-4}}"#.to_string(), false),
        // Sparse giant beds: the issue's job (refused for 33 TB of segment cubes sized for
        // 0.01 um spheres), the same in a 5 cm box (3,287 TB), ten 1 um spheres on 10 cm.
        ("fine powder, 100 spheres, 5 mm box", fine.to_string(), true),
        ("fine powder, 100 spheres, 5 cm box", fine.replace("5000", "50000"), false),
        ("ten 1 um spheres, 10 cm box", r#"{"psd":{"kind":"monodisperse","diameter_um":1},"box":{"x_um":1e5,"y_um":1e5},"particles":10,"seed":1}"#.to_string(), false),
        // A fine powder filling a small box: its largest sphere sets the default bins.
        ("fine powder, 50,000 spheres, 60 um box", fine.replace("5000", "60").replace(":100,", ":50000,"), false),
        // Tall and thin: a column 6 spheres wide, 2,000 um high.
        ("tall thin bed, 40 x 40 um", r#"{"psd":{"kind":"uniform","min_um":4,"max_um":6},"box":{"x_um":40,"y_um":40},"particles":20000,"seed":3}"#.to_string(), false),
        // Wide and shallow: a monolayer of 2 um spheres over 2 mm.
        ("a monolayer, 2 mm box", r#"{"psd":{"kind":"monodisperse","diameter_um":2},"box":{"x_um":2000,"y_um":2000},"particles":100000,"seed":1}"#.to_string(), false),
    ]
}

#[test]
fn the_estimate_bounds_the_measured_peak_within_its_factor() {
    // Every case runs and prints its row before any failure is reported.
    let failures = std::cell::RefCell::new(Vec::new());
    let check = |what: &str, estimate: f64, measured: f64, name: &str| {
        eprintln!(
            "| {name} | {what} | {:.1} MB | {:.1} MB | {:.2} |",
            estimate / 1e6,
            measured / 1e6,
            estimate / measured
        );
        if estimate < measured {
            failures.borrow_mut().push(format!(
                "{name}, {what}: the estimate {estimate} is below the peak {measured}"
            ));
        }
        if estimate > ESTIMATE_FACTOR * measured {
            failures.borrow_mut().push(format!("{name}, {what}: the estimate {estimate} is over {ESTIMATE_FACTOR} times the peak {measured}"));
        }
    };
    for (name, job, figures) in corpus() {
        let spec =
            powderbed::jobspec::JobSpec::from_json(job.as_bytes(), &Default::default()).unwrap();
        let footprint = Footprint::of(&spec, None);
        let dir = tempfile::tempdir().unwrap();
        let (code, err) = run_in(dir.path(), &job, &[]);
        assert_eq!(code, 0, "{name}: {err}");
        check("job", footprint.job_peak_bytes() as f64, measured_peak(&err), name);
        // The process that draws the figures, for some of the beds.
        if figures {
            let out = powderbed().arg("figures").arg(dir.path().join("out")).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{err}");
            check("figures", footprint.figures_peak_bytes() as f64, measured_peak(&err), name);
        }
    }
    let failures = failures.into_inner();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Bytes of the files under `dir`, recursively.
fn dir_bytes(dir: &std::path::Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            if m.is_dir() { dir_bytes(&e.path()) } else { m.len() }
        })
        .sum()
}

/// The disk figure bounds the run directory: never below it, at most [`DISK_FACTOR`] times
/// it for the results alone; with every packing format and figure, never below (a PNG is
/// bounded by its raw frame, which the drawings compress far below).
const DISK_FACTOR: f64 = 3.0;

#[test]
fn the_disk_estimate_bounds_the_run_directory() {
    // (A one-sphere directory is 4 kB, and its fixed parts put the bound just past 3 times.)
    let cases = [
        "walls, a 150 um layer",
        "400,000 spheres of 10 um",
        "the 904L preset (adhesion)",
        "fine powder, 100 spheres, 5 mm box",
        "2 10^6 x bins (bin_um 1e-4)",
    ];
    let mut failures = Vec::new();
    for (name, job, _) in corpus().into_iter().filter(|c| cases.contains(&c.0)) {
        let spec =
            powderbed::jobspec::JobSpec::from_json(job.as_bytes(), &Default::default()).unwrap();
        let footprint = Footprint::of(&spec, None);
        let dir = tempfile::tempdir().unwrap();
        let (code, err) = run_in(dir.path(), &job, &[]);
        assert_eq!(code, 0, "{name}: {err}");
        let out = dir.path().join("out");
        let (estimate, measured) = (footprint.disk_bytes(false) as f64, dir_bytes(&out) as f64);
        eprintln!(
            "| {name} | results | {:.3} MB | {:.3} MB | {:.2} |",
            estimate / 1e6,
            measured / 1e6,
            estimate / measured
        );
        if estimate < measured || estimate > DISK_FACTOR * measured {
            failures.push(format!("{name}: results {estimate} against {measured}"));
        }
        let all = ["--format", "json,vtp,lammps,xyz,f32", "--figures"];
        let (code, err) = run_in(dir.path(), &job, &all);
        assert_eq!(code, 0, "{name}: {err}");
        let (estimate, measured) = (footprint.disk_bytes(true) as f64, dir_bytes(&out) as f64);
        eprintln!(
            "| {name} | with every format and figure | {:.3} MB | {:.3} MB | {:.2} |",
            estimate / 1e6,
            measured / 1e6,
            estimate / measured
        );
        if estimate < measured {
            failures.push(format!("{name}: with formats and figures {estimate} below {measured}"));
        }
        let files =
            std::fs::read_dir(&out).unwrap().chain(std::fs::read_dir(out.join("figures")).unwrap());
        for e in files {
            let e = e.unwrap();
            eprintln!("    {} {}", e.file_name().to_string_lossy(), e.metadata().unwrap().len());
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
