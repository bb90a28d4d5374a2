//! Export tests: exact CSV round trip, valid JSON, chunks equal the whole, run directories.

use super::*;
use crate::analysis::analyse;
use crate::jobspec::{AnalysisParams, Boundary};
use crate::math::Vec3;
use crate::packing::{NO_SUPPORT, Packing, RestKind, SUPPORT_FLOOR, Sphere};
use std::io::Write;

/// A bed whose coordinates are awkward decimals: thirds, sums that are not what they look
/// like, tiny and huge values, and raw pseudo-random bits.
fn awkward_packing(n: usize) -> Packing {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut u = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let fixed = [1.0 / 3.0, 0.1 + 0.2, 1e-7, 123_456_789.123_456_78, 5e-324, 1e20];
    let spheres = (0..n)
        .map(|i| {
            let x = if i < fixed.len() { fixed[i] } else { 100.0 * u() };
            Sphere {
                center: Vec3::new(x, 100.0 * u(), 1.0 + 50.0 * u()),
                radius: 0.5 + u(),
                rest: RestKind::ALL[i % 5],
                supports: [SUPPORT_FLOOR, NO_SUPPORT, NO_SUPPORT],
                contacts: (i % 9) as u16,
            }
        })
        .collect();
    Packing::new(100.0, 100.0, Boundary::Periodic, spheres)
}

#[test]
fn csv_round_trips_every_coordinate_bit_for_bit() {
    let p = awkward_packing(500);
    let mut out = Vec::new();
    write_packing_csv(&p, &mut out).unwrap();
    let text = std::str::from_utf8(&out).unwrap();
    assert!(text.starts_with("id,x_um,y_um,z_um,radius_um,rest,contacts\n"));
    // Display never writes an exponent, even for 1e-7, 5e-324 and 1e20.
    for line in text.lines().skip(1) {
        for field in line.split(',').take(5) {
            assert!(!field.contains(['e', 'E']), "{line}");
        }
    }
    assert!(text.contains("\n2,0.0000001,"));
    assert!(text.contains("\n5,100000000000000000000,"));

    let mut rd = csv::Reader::from_reader(out.as_slice());
    assert_eq!(
        rd.headers().unwrap(),
        vec!["id", "x_um", "y_um", "z_um", "radius_um", "rest", "contacts"]
    );
    let mut n = 0;
    for (i, rec) in rd.records().enumerate() {
        let rec = rec.unwrap();
        let s = &p.spheres[i];
        assert_eq!(rec[0].parse::<usize>().unwrap(), i);
        let f = |k: usize| rec[k].parse::<f64>().unwrap().to_bits();
        assert_eq!(f(1), s.center.x.to_bits());
        assert_eq!(f(2), s.center.y.to_bits());
        assert_eq!(f(3), s.center.z.to_bits());
        assert_eq!(f(4), s.radius.to_bits());
        assert_eq!(&rec[5], s.rest.as_str());
        assert_eq!(rec[6].parse::<u16>().unwrap(), s.contacts);
        n += 1;
    }
    assert_eq!(n, 500);
}

#[test]
fn csv_chunks_concatenate_to_the_whole_file() {
    let p = awkward_packing(2 * PACKING_CHUNK_ROWS + 17);
    let mut whole = Vec::new();
    write_packing_csv(&p, &mut whole).unwrap();
    for chunk in [1, 7, 1000, PACKING_CHUNK_ROWS + 3] {
        let mut pieces = packing_csv_header(&p).as_bytes().to_vec();
        let mut buf = Vec::new();
        for start in (0..p.spheres.len()).step_by(chunk) {
            buf.clear();
            packing_csv_rows(&p, start..(start + chunk).min(p.spheres.len()), &mut buf);
            pieces.extend_from_slice(&buf);
        }
        assert_eq!(pieces, whole, "chunk {chunk}");
    }
}

#[test]
fn json_is_valid_and_chunks_concatenate_to_the_whole() {
    let p = awkward_packing(300);
    let mut whole = Vec::new();
    write_packing_json(&p, &mut whole).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&whole).unwrap();
    let rows = v["spheres"].as_array().unwrap();
    assert_eq!(rows.len(), 300);
    for (i, row) in rows.iter().enumerate() {
        let s = &p.spheres[i];
        assert_eq!(row["id"], i as u64);
        assert_eq!(row["rest"], s.rest.as_str());
        assert_eq!(row["contacts"], u64::from(s.contacts));
        // serde_json's default float parser may be one ulp off; Rust's own parser is exact.
        let x = row["x_um"].as_f64().unwrap();
        assert!((x - s.center.x).abs() <= s.center.x.abs() * 1e-15, "row {i}");
    }
    let mut pieces = packing_json_head(&p).as_bytes().to_vec();
    for start in (0..300).step_by(7) {
        packing_json_rows(&p, start..(start + 7).min(300), &mut pieces);
    }
    pieces.extend_from_slice(packing_json_tail().as_bytes());
    assert_eq!(pieces, whole);
    // An empty bed is an empty array.
    let mut empty = Vec::new();
    write_packing_json(&awkward_packing(0), &mut empty).unwrap();
    assert_eq!(empty, b"{\"spheres\":[]}\n");
}

#[test]
fn summary_carries_the_analysis_and_round_trips() {
    let p = awkward_packing(50);
    let a = analyse(&p, &AnalysisParams::default());
    let s = Summary::new(&a, 42, 0.5, 0.1);
    assert_eq!(s.particles, 50);
    assert_eq!(s.spheres_per_s, Some(100.0));
    assert_eq!(s.seed, 42);
    assert_eq!(s.engine_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(s.rest_counts.floor, 10);
    assert_eq!(Summary::new(&a, 1, 0.0, 0.0).spheres_per_s, None);
    let text = serde_json::to_string_pretty(&s).unwrap();
    let back: Summary = serde_json::from_str(&text).unwrap();
    assert_eq!(back.seed, 42);
    assert_eq!(back.rest_counts, s.rest_counts);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "particles",
        "packing_fraction_bulk",
        "porosity_bulk",
        "porosity_apparent",
        "surface_height_mean_um",
        "surface_roughness_um",
        "coordination_mean",
        "coordination_bulk",
        "rest_counts",
        "seed",
        "elapsed_s",
        "spheres_per_s",
        "engine_version",
        "boundary",
        "box_um",
        "d_max_um",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["box_um"]["x"], 100.0);
    assert_eq!(v["rest_counts"]["hang"], 10);
}

#[test]
fn porosity_writers_hold_every_bin() {
    let p = awkward_packing(200);
    let a = analyse(&p, &AnalysisParams::default());
    let mut json = Vec::new();
    write_porosity_json(&a, &mut json).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["profile_z"].as_array().unwrap().len(), a.profile_z.len());
    assert_eq!(v["profile_x"].as_array().unwrap().len(), a.profile_x.len());
    assert!(v["segments"]["porosity"].is_array());
    assert!(v["surface"]["height_mean_um"].is_number());

    for (axis, head, n) in [
        (Axis::Z, "z_lo_um,z_hi_um,porosity", a.profile_z.len()),
        (Axis::X, "x_lo_um,x_hi_um,porosity", a.profile_x.len()),
    ] {
        let mut out = Vec::new();
        write_porosity_csv(&a, axis, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(head));
        assert_eq!(lines.count(), n);
        assert!(n > 0);
    }
    let mut out = Vec::new();
    write_porosity_csv(&a, Axis::Z, &mut out).unwrap();
    let mut rd = csv::Reader::from_reader(out.as_slice());
    let first = rd.records().next().unwrap().unwrap();
    assert_eq!(first[2].parse::<f64>().unwrap(), a.profile_z[0].porosity);
}

#[test]
fn run_dir_holds_every_file_and_no_temp_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("runs/job-1");
    let p = awkward_packing(120);
    let a = analyse(&p, &AnalysisParams::default());
    let s = Summary::new(&a, 7, 1.5, 0.2);
    let job = job_request(7);
    write_run_dir(&dir, &job, &p, &a, &s, None).unwrap();
    for name in RUN_DIR_FILES.map(|f| f.name()) {
        let meta = std::fs::metadata(dir.join(name)).unwrap();
        assert!(meta.len() > 0, "{name} is empty");
    }
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), RUN_DIR_FILES.len(), "{names:?}");
    let back: Summary =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(back.seed, 7);
    // The summary, written last, says how long the deposition, the analysis and the other
    // files took.
    assert_eq!((back.timings_s.deposition, back.timings_s.analysis), (1.5, 0.2));
    assert!(back.timings_s.write > 0.0 && back.timings_s.write < 60.0, "{:?}", back.timings_s);
    let mut csv = Vec::new();
    write_packing_csv(&p, &mut csv).unwrap();
    assert_eq!(std::fs::read(dir.join("packing.csv")).unwrap(), csv);
    // Writing again replaces the files in place.
    write_run_dir(&dir, &job, &p, &a, &s, None).unwrap();
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), RUN_DIR_FILES.len());

    // The directory reads back: the packing bit for bit (supports aside), the job as given.
    let back = read_run_dir(&dir).unwrap();
    // The summary read back is the one written, its measured write time aside.
    assert_eq!(Summary { timings_s: s.timings_s, ..back.summary.clone() }, s);
    assert_eq!((back.packing.lx, back.packing.ly), (p.lx, p.ly));
    assert_eq!(back.packing.spheres.len(), p.spheres.len());
    for (a, b) in back.packing.spheres.iter().zip(&p.spheres) {
        assert_eq!(a.center.map(f64::to_bits), b.center.map(f64::to_bits));
        assert_eq!(a.radius.to_bits(), b.radius.to_bits());
        assert_eq!((a.rest, a.contacts), (b.rest, b.contacts));
    }
    let spec = back.job.expect("job.json is read");
    assert_eq!(spec.seed, Some(7));
    assert_eq!(spec.to_request(7), job);
}

/// The wire form of a small job with every kind of field set, run with `seed`.
fn job_request(seed: u64) -> crate::jobspec::JobRequest {
    let json = r#"{"psd":{"kind":"lognormal","median_um":16,"sigma":0.4,"basis":"volume"},
        "box":{"x_um":100,"y_um":100,"z_um":40},"boundary":"walls","adhesion":true,
        "analysis":{"bin_um":2.5}}"#;
    let spec =
        crate::jobspec::JobSpec::from_json(json.as_bytes(), &crate::jobspec::Limits::default())
            .unwrap();
    spec.to_request(seed)
}

#[test]
fn a_job_recorded_by_to_request_reads_back_to_the_same_spec() {
    let req = job_request(11);
    let text = serde_json::to_string_pretty(&req).unwrap();
    let spec =
        crate::jobspec::JobSpec::from_json(text.as_bytes(), &crate::jobspec::Limits::default())
            .unwrap();
    assert_eq!(spec.seed, Some(11));
    assert_eq!(spec.to_request(11), req);
    // The distribution is the stated one, not a reconstruction: its CDF agrees bit for bit.
    let orig = crate::jobspec::JobSpec::from_json(
        br#"{"psd":{"kind":"lognormal","median_um":16,"sigma":0.4,"basis":"volume"},
        "box":{"x_um":100,"y_um":100,"z_um":40},"boundary":"walls","adhesion":true}"#,
        &crate::jobspec::Limits::default(),
    )
    .unwrap();
    assert_eq!(spec.psd, orig.psd);
    assert_eq!(spec.adhesion, orig.adhesion);
    assert_eq!(spec.boundary, Boundary::Walls);
    assert!(text.contains("\"median_um\": 16.0"), "{text}");
}

#[test]
fn a_csv_that_is_not_the_packing_is_refused_with_its_line() {
    let bad = [
        ("id,x\n", 1),
        (
            "id,x_um,y_um,z_um,radius_um,rest,contacts\n0,1,2,3,0.5,floor,0\n2,1,2,3,0.5,floor,0\n",
            3,
        ),
        ("id,x_um,y_um,z_um,radius_um,rest,contacts\n0,1,2,3,0.5,sideways,0\n", 2),
        ("id,x_um,y_um,z_um,radius_um,rest,contacts\n0,1,2,three,0.5,floor,0\n", 2),
        ("id,x_um,y_um,z_um,radius_um,rest,contacts\n0,1,2,3,0.5,floor,0,9\n", 2),
    ];
    for (text, line) in bad {
        match read_packing_csv(text.as_bytes()) {
            Err((l, CsvProblem::Bad(_))) => assert_eq!(l, line, "{text}"),
            _ => panic!("accepted {text:?}"),
        }
    }
}

#[test]
fn a_failed_atomic_write_leaves_the_old_file_and_no_temp() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("a.txt");
    write_atomic(&path, |w| w.write_all(b"old")).unwrap();
    let err = write_atomic(&path, |w| {
        w.write_all(b"half")?;
        Err(std::io::Error::other("boom"))
    })
    .unwrap_err();
    assert_eq!(err.to_string(), "boom");
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
}

#[test]
fn a_spread_beds_json_carries_its_layers_and_substrate_and_chunks_still_concatenate() {
    let mut p = awkward_packing(40);
    p.layers = (0..40).map(|i| 1 + i / 10).collect();
    p.substrate_um = 1.0 / 3.0;
    let mut whole = Vec::new();
    write_packing_json(&p, &mut whole).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&whole).unwrap();
    assert_eq!(v["substrate_um"].as_f64(), Some(1.0 / 3.0));
    let rows = v["spheres"].as_array().unwrap();
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row["layer"], u64::from(p.layers[i]), "row {i}");
    }
    let mut pieces = packing_json_head(&p).into_bytes();
    for start in (0..40).step_by(3) {
        packing_json_rows(&p, start..(start + 3).min(40), &mut pieces);
    }
    pieces.extend_from_slice(packing_json_tail().as_bytes());
    assert_eq!(pieces, whole);
    // A poured bed's document opens as it always did.
    assert_eq!(packing_json_head(&awkward_packing(1)), "{\"spheres\":[");
}
