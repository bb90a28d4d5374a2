//! `powderbed run` as a user runs it.

use std::process::Command;

fn powderbed() -> Command {
    Command::new(env!("CARGO_BIN_EXE_powderbed"))
}

#[test]
fn run_writes_every_result_file_and_matches_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("job.json");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":100,"y_um":100},
            "particles":1500,"seed":4}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let st = powderbed().args(["run"]).arg(&job).arg("--out").arg(&out).status().unwrap();
    assert!(st.success());
    for f in ["packing.csv", "summary.json", "porosity.json", "porosity_z.csv", "porosity_x.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("packing.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("id,x_um,y_um,z_um,radius_um,rest,contacts"));
    assert_eq!(lines.count(), 1500);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["seed"], 4);
    assert_eq!(summary["particles"], 1500);
    // The same job through the library gives the same packing bytes.
    let spec = crate::support::spec(&std::fs::read_to_string(&job).unwrap());
    let lib = crate::support::run(&spec, 4);
    let mut buf = Vec::new();
    powderbed::export::write_packing_csv(&lib.packing, &mut buf).unwrap();
    assert_eq!(buf, csv.as_bytes());
}

#[test]
fn drops_file_replaces_sampling() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("job.json");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"monodisperse","diameter_um":2},"box":{"x_um":40,"y_um":40},"particles":2}"#,
    )
    .unwrap();
    let drops = dir.path().join("drops.csv");
    std::fs::write(&drops, "diameter_um,x_um,y_um\n2,20,20\n2,20.5,20\n").unwrap();
    let out = dir.path().join("out");
    let st = powderbed()
        .arg("run")
        .arg(&job)
        .arg("--drops")
        .arg(&drops)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("packing.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[1].starts_with("0,20,20,1,1,floor,"), "{}", rows[1]);
}

#[test]
fn bad_job_exits_2_naming_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("job.json");
    // Runs `json` as the job file; it must exit 2; its standard error.
    let refused = |json: &str| {
        std::fs::write(&job, json).unwrap();
        let out = dir.path().join("o");
        let o = powderbed().arg("run").arg(&job).arg("--out").arg(out).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = refused(
        r#"{"psd":{"kind":"uniform","min_um":20,"max_um":10},"box":{"x_um":-5,"y_um":100},"particles":10}"#,
    );
    assert!(err.contains("/psd/min_um"), "{err}");
    assert!(err.contains("/box/x_um"), "{err}");
    // JSON of the wrong shape: every problem, as the service's 422 lists them.
    let err = refused(
        r#"{"psd":{"kind":"monodisperse","diameter_um":"x"},"box":{"x_um":-5},"colour":1,"particles":10}"#,
    );
    for line in [
        r#"/psd/diameter_um: must be a number, not "x""#,
        "/box/x_um: must be positive (got -5)",
        "/box/y_um: is required",
        "/colour: is not a field here",
    ] {
        assert!(err.lines().any(|l| l.starts_with(line)), "{line} missing from\n{err}");
    }
    // Malformed JSON too.
    std::fs::write(&job, "{ not json").unwrap();
    let o = powderbed().arg("run").arg(&job).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bad_drops_file_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("job.json");
    std::fs::write(&job, r#"{"psd":{"kind":"monodisperse","diameter_um":2},"box":{"x_um":40,"y_um":40},"particles":2}"#).unwrap();
    let drops = dir.path().join("drops.csv");
    std::fs::write(&drops, "diameter_um,x_um,y_um\n-2,20,20\n2,99,20\n").unwrap();
    let o = powderbed().arg("run").arg(&job).arg("--drops").arg(&drops).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/drops/0/diameter_um"), "{err}");
    assert!(err.contains("/drops/1/x_um"), "{err}");
    // A count that is not the file's; then no count at all, which the drops make up for.
    std::fs::write(&drops, "diameter_um,x_um,y_um\n2,20,20\n").unwrap();
    let o = powderbed().arg("run").arg(&job).arg("--drops").arg(&drops).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/particles: must equal the number of drops (1)"), "{err}");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"monodisperse","diameter_um":2},"box":{"x_um":40,"y_um":40}}"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = powderbed()
        .arg("run")
        .arg(&job)
        .arg("--drops")
        .arg(&drops)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(out.join("packing.csv")).unwrap().lines().count(), 2);
}

/// `powderbed validate` (issue 17): a preset is valid with its estimate on stdout.
#[test]
fn validate_prints_the_estimate_of_a_good_job() {
    let preset = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/jobs/paper-904L-16um.json");
    let out = powderbed().args(["validate", preset]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].ends_with("paper-904L-16um.json: valid"), "{stdout}");
    // A layer-height job: its count is an estimate.
    let spheres: u64 = lines[1].strip_prefix("spheres: about ").unwrap().parse().unwrap();
    assert!((5_000..50_000).contains(&spheres), "{stdout}");
    assert!(lines[2].starts_with("peak memory: at most ") && lines[2].contains(" MB"), "{stdout}");
    assert!(
        lines[3].starts_with("disk: at most ") && lines[3].contains("with every format"),
        "{stdout}"
    );
    assert!(
        lines[4].starts_with("run time: about ") && lines[4].ends_with(" spheres/s)"),
        "{stdout}"
    );
}

/// A bad job exits 2 naming every pointer; nothing on stdout.
#[test]
fn validate_names_every_problem_of_a_bad_job() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("bad.json");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"uniform","min_um":5,"max_um":10},"box":{"x_um":-1,"y_um":200},"particles":0}"#,
    )
    .unwrap();
    let out = powderbed().arg("validate").arg(&job).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty());
    for pointer in ["/box/x_um: ", "/particles: "] {
        assert!(err.contains(pointer), "{pointer} missing: {err}");
    }
    // Over the limits: the estimate's own problems, with the flags.
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"monodisperse","diameter_um":10},"box":{"x_um":4000,"y_um":4000},"particles":2000000}"#,
    )
    .unwrap();
    let out =
        powderbed().arg("validate").arg(&job).args(["--max-memory-mb", "100"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("/particles: the job needs about"), "{err}");
    assert!(err.contains("the limit is 100 MB (--max-memory-mb); set fewer particles"), "{err}");
}

/// The issue's sparse job (100 spheres of a fine powder on a 5 mm bed) was refused for 33 TB;
/// it is valid, and needs megabytes (most of them the figures' rasters, as for any bed).
#[test]
fn validate_admits_the_sparse_bed_of_fine_powder() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("sparse.json");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"lognormal","median_um":0.5,"sigma":0.3,"min_um":0.01,"max_um":2},"box":{"x_um":5000,"y_um":5000},"particles":100}"#,
    )
    .unwrap();
    let out =
        powderbed().arg("validate").arg(&job).args(["--max-memory-mb", "1000"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("spheres: 100\n"), "{stdout}");
    let mb: f64 = stdout
        .split("peak memory: at most ")
        .nth(1)
        .and_then(|s| s.split(" MB").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(mb < 200.0, "{stdout}");
}
