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

/// `powderbed run` of `job` into `dir/name` with `--threads threads` and every packing
/// format: the run directory's files (name, bytes), `summary.json` less its timings, and
/// what the run printed on stderr.
fn run_spread(
    dir: &std::path::Path,
    job: &std::path::Path,
    name: &str,
    threads: u32,
) -> (Vec<(String, Vec<u8>)>, String) {
    let out = dir.join(name);
    let o = powderbed()
        .args(["run"])
        .arg(job)
        .arg("--out")
        .arg(&out)
        .args(["--threads", &threads.to_string(), "--format", "json,vtp,lammps,xyz,f32"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(e.path()).unwrap();
            if name == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                for k in ["timings_s", "elapsed_s", "spheres_per_s"] {
                    v.as_object_mut().unwrap().remove(k);
                }
                bytes = serde_json::to_vec(&v).unwrap();
            }
            (name, bytes)
        })
        .collect();
    files.sort();
    (files, String::from_utf8(o.stderr).unwrap())
}

#[test]
fn a_spread_job_writes_its_layers_the_same_bytes_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let job = dir.path().join("job.json");
    std::fs::write(
        &job,
        r#"{"psd":{"kind":"uniform","min_um":8,"max_um":16},"box":{"x_um":80,"y_um":80},
            "spread":{"layer_um":20,"layers":3},"seed":9}"#,
    )
    .unwrap();
    let (one, stderr) = run_spread(dir.path(), &job, "one", 1);
    let names: Vec<&str> = one.iter().map(|(n, _)| n.as_str()).collect();
    for f in ["layers.csv", "layers.json", "packing.csv", "summary.json", "job.json"] {
        assert!(names.contains(&f), "{f} missing from {names:?}");
    }
    let csv = &one.iter().find(|(n, _)| n == "layers.csv").unwrap().1;
    let csv = std::str::from_utf8(csv).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "layer,blade_um,substrate_um,gap_um,solid_um,phi,dropped,removed,released,kept,\
             coverage,roughness_um,d10_um,d50_um,d90_um,feed_d10_um,feed_d50_um,feed_d90_um"
        )
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 3, "one row a layer");
    for (n, row) in rows.iter().enumerate() {
        assert!(row.starts_with(&format!("{},", n + 1)), "{row}");
        assert_eq!(row.split(',').count(), 18, "{row}");
    }
    // A line a layer on stderr, then the layers in brief.
    for n in 1..=3 {
        assert!(stderr.contains(&format!("  layer {n}: gap ")), "{stderr}");
    }
    assert!(stderr.contains("3 layers, phi of the last "), "{stderr}");
    let summary = &one.iter().find(|(n, _)| n == "summary.json").unwrap().1;
    let summary: serde_json::Value = serde_json::from_slice(summary).unwrap();
    assert!(summary["spread"]["phi_last"].as_f64().is_some_and(|p| p > 0.0), "{summary}");

    // The same job again, and on two threads: the same bytes, every file.
    let (again, _) = run_spread(dir.path(), &job, "again", 1);
    let (two, _) = run_spread(dir.path(), &job, "two", 2);
    for (what, other) in [("again", &again), ("two threads", &two)] {
        assert_eq!(other.len(), one.len(), "{what}");
        for ((a, x), (b, y)) in one.iter().zip(other) {
            assert_eq!(a, b);
            assert!(x == y, "{a} differs ({what})");
        }
    }
}
