//! Explicit drops through the API, as `powderbed run --drops` takes them: in the job (its
//! `drops` array) or as a CSV file uploaded with it (`multipart/form-data`), validated as the
//! command line validates its drops file, and run to the same bytes.

use crate::support::Service;
use crate::support::test_rng::TestRng;
use crate::support::{assert_problem, spawn_app};
use serde_json::{Value, json};
use std::process::{Command, Stdio};

/// A walled job whose spheres come from `drops` (the distribution only bounds them).
fn job() -> Value {
    json!({"psd": {"kind": "uniform", "min_um": 4, "max_um": 10}, "box": {"x_um": 120, "y_um": 90},
           "boundary": "walls", "seed": 5})
}

/// 400 drops on a deterministic scatter, every centre a radius from the walls, as CSV.
fn drops_csv() -> String {
    let mut csv = String::from("diameter_um,x_um,y_um\n");
    let mut rng = TestRng::new(12345);
    for _ in 0..400 {
        let d = rng.between(4.0, 10.0);
        let (x, y) = (rng.between(d / 2.0, 120.0 - d / 2.0), rng.between(d / 2.0, 90.0 - d / 2.0));
        csv.push_str(&format!("{d},{x},{y}\n"));
    }
    csv
}

/// `powderbed run JOB --drops CSV --out DIR`, returning DIR.
fn cli_run_with_drops(job: &Value, csv: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("job.json"), job.to_string()).unwrap();
    std::fs::write(dir.path().join("drops.csv"), csv).unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_powderbed"))
        .arg("run")
        .arg(dir.path().join("job.json"))
        .arg("--drops")
        .arg(dir.path().join("drops.csv"))
        .arg("--out")
        .arg(dir.path().join("out"))
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "powderbed run --drops: {status:?}");
    dir
}

fn multipart(job: &Value, csv: Option<&str>) -> reqwest::multipart::Form {
    let part =
        |text: String, mime: &str| reqwest::multipart::Part::text(text).mime_str(mime).unwrap();
    let mut form =
        reqwest::multipart::Form::new().part("job", part(job.to_string(), "application/json"));
    if let Some(csv) = csv {
        form = form.part("drops", part(csv.to_string(), "text/csv"));
    }
    form
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn drops_in_the_job_or_uploaded_as_csv_give_the_command_lines_bytes() {
    let app = spawn_app().await;
    let csv = drops_csv();
    let reference = cli_run_with_drops(&job(), &csv);
    let out = reference.path().join("out");

    // The drops as the job's array: the CSV's numbers, written as JSON.
    let drops: Vec<Value> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            json!({"diameter_um": v[0], "x_um": v[1], "y_um": v[2]})
        })
        .collect();
    let mut inline = job();
    inline["drops"] = Value::Array(drops);
    let a = app.submit(&inline).await;
    // Uploaded: the job and the CSV file as they are.
    let r = app
        .client
        .post(app.url("/jobs"))
        .multipart(multipart(&job(), Some(&csv)))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    let doc: Value = r.json().await.unwrap();
    assert_eq!(
        (doc["total"].clone(), doc["total_is_estimate"].clone()),
        (json!(400), json!(false))
    );
    let b = doc["jobID"].as_str().unwrap().to_string();

    for id in [&a, &b] {
        let done = app.wait_finished(id).await;
        assert_eq!(done["status"], "successful", "{done}");
        assert_eq!(done["placed"], 400);
        for (path, name) in [
            ("packing", "packing.csv"),
            ("porosity", "porosity.json"),
            ("porosity?f=csv&axis=z", "porosity_z.csv"),
            ("porosity?f=csv&axis=x", "porosity_x.csv"),
        ] {
            let served =
                app.get(&format!("/jobs/{id}/results/{path}")).await.bytes().await.unwrap();
            assert!(
                served == std::fs::read(out.join(name)).unwrap(),
                "{name} of {id} differs from powderbed run --drops"
            );
        }
        let res: Value = app.get(&format!("/jobs/{id}/results")).await.json().await.unwrap();
        let mut served = res["summary"].clone();
        let mut written: Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        for v in [&mut served, &mut written] {
            for k in ["elapsed_s", "spheres_per_s", "timings_s"] {
                v.as_object_mut().unwrap().remove(k);
            }
        }
        assert_eq!(served, written);
    }
    // The job's directory describes itself: its job.json carries the drops.
    let stored: Value = serde_json::from_slice(
        &std::fs::read(app.data_dir.join("jobs").join(&b).join("job.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(stored["drops"].as_array().unwrap().len(), 400);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_drops_are_refused_as_the_command_line_refuses_them() {
    let app = spawn_app().await;
    let post = |form| app.client.post(app.url("/jobs")).multipart(form).send();
    // Every bad row at its pointer (a diameter over d_max, a centre in a wall, not a number).
    let csv = "diameter_um,x_um,y_um\n5,10,10\n11,20,20\n5,1,20\nx,20,20\n";
    let p =
        assert_problem(post(multipart(&job(), Some(csv))).await.unwrap(), 422, "invalid-job").await;
    let pointers: Vec<&str> =
        p["errors"].as_array().unwrap().iter().map(|e| e["pointer"].as_str().unwrap()).collect();
    assert_eq!(pointers, ["/drops/1/diameter_um", "/drops/2/x_um", "/drops/3/diameter_um"], "{p}");
    // The same in the job's own array (a number that is not one is a shape problem there).
    let mut inline = job();
    inline["drops"] = json!([{"diameter_um": 5, "x_um": 10, "y_um": 10}, {"diameter_um": 11, "x_um": 20, "y_um": 20},
                             {"diameter_um": 5, "x_um": 1, "y_um": 20}, {"diameter_um": "x", "x_um": 20, "y_um": 20}]);
    let p = assert_problem(app.post_job(&inline).await, 422, "invalid-job").await;
    let pointers: Vec<&str> =
        p["errors"].as_array().unwrap().iter().map(|e| e["pointer"].as_str().unwrap()).collect();
    assert_eq!(pointers, ["/drops/3/diameter_um"], "{p}");
    inline["drops"][3]["diameter_um"] = json!(5);
    let p = assert_problem(app.post_job(&inline).await, 422, "invalid-job").await;
    let pointers: Vec<&str> =
        p["errors"].as_array().unwrap().iter().map(|e| e["pointer"].as_str().unwrap()).collect();
    assert_eq!(pointers, ["/drops/1/diameter_um", "/drops/2/x_um"], "{p}");
    // A bad header; drops twice; a count that is not theirs; an unknown part; no job.
    let p = assert_problem(
        post(multipart(&job(), Some("d,x,y\n5,10,10\n"))).await.unwrap(),
        422,
        "invalid-job",
    )
    .await;
    assert_eq!(p["errors"][0]["pointer"], "/drops");
    let p = assert_problem(
        post(multipart(&inline, Some("diameter_um,x_um,y_um\n5,10,10\n"))).await.unwrap(),
        422,
        "invalid-job",
    )
    .await;
    assert_eq!(p["errors"][0]["pointer"], "/drops");
    let mut counted = job();
    counted["particles"] = json!(3);
    let p = assert_problem(
        post(multipart(&counted, Some("diameter_um,x_um,y_um\n5,10,10\n"))).await.unwrap(),
        422,
        "invalid-job",
    )
    .await;
    assert_eq!(p["errors"][0]["pointer"], "/particles", "{p}");
    let form = multipart(&job(), None).text("extra", "1");
    assert_problem(post(form).await.unwrap(), 400, "bad-request").await;
    let form = reqwest::multipart::Form::new().text("drops", "diameter_um,x_um,y_um\n");
    assert_problem(post(form).await.unwrap(), 400, "bad-request").await;
    // More drops than max_particles allows.
    let many: String = std::iter::once("diameter_um,x_um,y_um\n".to_string())
        .chain((0..20).map(|_| "5,10,10\n".to_string()))
        .collect();
    let small = crate::support::spawn_app_with(|s| s.max_particles = 10, None).await;
    let r = small
        .client
        .post(small.url("/jobs"))
        .multipart(multipart(&job(), Some(&many)))
        .send()
        .await
        .unwrap();
    let p = assert_problem(r, 422, "invalid-job").await;
    assert_eq!(p["errors"][0]["pointer"], "/drops", "{p}");
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(listed["jobs"], json!([]), "a refused job was stored");
    small.shutdown().await;
    app.shutdown().await;
}
