//! No job can take the service down: jobs over the memory or work limit are refused with a
//! 422 naming the field before they run; a job that runs out of memory, runs too long or
//! is dismissed in its own process ends alone, and the service keeps serving.

use crate::support::Service;
use crate::support::{assert_problem, job, partials, spawn_app_with};
use serde_json::{Value, json};

/// The jobs of the issue "No job can take the service down" and one per structure of the
/// estimate, with the field each refusal must name and a phrase its detail must contain.
fn refused_jobs() -> Vec<(Value, &'static str, &'static str)> {
    let mono = |d: f64, x: f64, y: f64| json!({"psd": {"kind": "monodisperse", "diameter_um": d}, "box": {"x_um": x, "y_um": y}});
    let with = |mut v: Value, k: &str, x: Value| {
        v[k] = x;
        v
    };
    vec![
        // Three million spheres: the sphere records.
        (with(mono(10.0, 4000.0, 4000.0), "particles", json!(3_000_000)), "/particles", "spheres"),
        // A tall narrow layer cut into 1 nm bins: the z profile.
        (
            with(
                with(
                    json!({"psd": {"kind": "monodisperse", "diameter_um": 10}, "box": {"x_um": 50, "y_um": 50, "z_um": 1e5}}),
                    "seed",
                    json!(1),
                ),
                "analysis",
                json!({"bin_um": 1e-3}),
            ),
            "/analysis/bin_um",
            "z profile",
        ),
        // A 10 cm long strip in 1 nm bins: the x profile.
        (
            with(
                with(mono(10.0, 1e5, 50.0), "particles", json!(100)),
                "analysis",
                json!({"bin_um": 1e-3}),
            ),
            "/analysis/bin_um",
            "x profile",
        ),
        // The 7e18-byte segment grid.
        (
            with(
                with(mono(10.0, 200.0, 200.0), "particles", json!(1000)),
                "analysis",
                json!({"segment_um": 1e-4}),
            ),
            "/analysis/segment_um",
            "segment cubes",
        ),
        // The 8 GB of profile bins (memory and work).
        (
            with(
                with(mono(10.0, 200.0, 200.0), "particles", json!(1000)),
                "analysis",
                json!({"bin_um": 1e-7}),
            ),
            "/analysis/bin_um",
            "max_job_memory_mb",
        ),
        // Bins small enough to fit, too many for their work: 10^4 spheres crossing 10^5 bins.
        (
            with(
                with(mono(10.0, 200.0, 200.0), "particles", json!(10_000)),
                "analysis",
                json!({"bin_um": 1e-4}),
            ),
            "/analysis/bin_um",
            "max_particles",
        ),
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_over_the_limits_are_refused_naming_their_field_and_the_service_serves_on() {
    let app = spawn_app_with(|s| s.max_job_memory_mb = 400, None).await;
    for (j, pointer, phrase) in refused_jobs() {
        let r = app.post_job(&j).await;
        let p = assert_problem(r, 422, "invalid-job").await;
        let errors = p["errors"].as_array().unwrap();
        assert!(
            errors
                .iter()
                .any(|e| e["pointer"] == pointer && e["detail"].as_str().unwrap().contains(phrase)),
            "{j}: expected {pointer} mentioning `{phrase}`, got {errors:?}"
        );
        assert!(errors.iter().all(|e| !e["pointer"].as_str().unwrap().is_empty()), "{errors:?}");
    }
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 0, "a refused job was stored");
    // The memory figure in the detail: estimate and limit.
    let r = app.post_job(&refused_jobs()[0].0).await;
    let p: Value = r.json().await.unwrap();
    let detail = p["errors"][0]["detail"].as_str().unwrap();
    assert!(detail.contains("the limit is 400 MB (max_job_memory_mb)"), "{detail}");
    let id = app.submit(&job(300, 1)).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    app.shutdown().await;
}

/// The job: ten 1 um spheres on a 10 cm x 10 cm bed. It used to abort the service
/// asking for 80 GB of surface columns; the sparse grid and surface admit it under a 400 MB
/// limit, and it ends `successful` with its ten spheres.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sparse_giant_bed_is_admitted_and_finishes() {
    let app = spawn_app_with(|s| s.max_job_memory_mb = 400, None).await;
    let giant = json!({"psd": {"kind": "monodisperse", "diameter_um": 1},
                       "box": {"x_um": 1e5, "y_um": 1e5}, "particles": 10});
    let id = app.submit(&giant).await;
    let done = app.wait_finished(&id).await;
    assert_eq!(done["status"], "successful", "{done}");
    assert_eq!(done["placed"], 10);
    let res: Value = app.get(&format!("/jobs/{id}/results")).await.json().await.unwrap();
    assert_eq!(res["summary"]["particles"], 10);
    assert_eq!(res["summary"]["rest_counts"]["floor"], 10);
    let next = app.submit(&job(300, 2)).await;
    assert_eq!(app.wait_finished(&next).await["status"], "successful");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_out_of_memory_in_its_process_fails_alone_while_another_finishes() {
    // The estimate admits the big job (the limit is the machine's), but its process may map
    // only 60 MB: the million spheres' records alone are 48 MB.
    let app = spawn_app_with(
        |s| {
            s.workers = 2;
            s.job_address_space_mb = 60;
        },
        None,
    )
    .await;
    let big = app
        .submit(&json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
                        "box": {"x_um": 2000, "y_um": 2000}, "particles": 1_000_000, "seed": 3}))
        .await;
    let small = app.submit(&job(2000, 4)).await;
    let done = app.wait_finished(&big).await;
    assert_eq!(done["status"], "failed", "{done}");
    let msg = done["message"].as_str().unwrap();
    assert!(msg.contains("out of memory"), "{msg}");
    assert!(msg.contains("60 MB"), "the reason names the process's limit: {msg}");
    assert_eq!(app.wait_finished(&small).await["status"], "successful");
    assert!(!app.data_dir.join("jobs").join(&big).exists());
    assert_eq!(partials(&app.data_dir, &big), Vec::<String>::new());
    // The service is whole: another job runs.
    let again = app.submit(&job(500, 5)).await;
    assert_eq!(app.wait_finished(&again).await["status"], "successful");
    let r = app.get(&format!("/jobs/{big}/results")).await;
    assert_problem(r, 409, "job-failed").await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_past_max_job_seconds_fails_and_leaves_no_files() {
    let app = spawn_app_with(|s| s.max_job_seconds = 1, None).await;
    let id = app
        .submit(&json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
                        "box": {"x_um": 3000, "y_um": 3000}, "particles": 5_000_000, "seed": 1}))
        .await;
    let done = app.wait_finished(&id).await;
    assert_eq!(done["status"], "failed", "{done}");
    assert!(done["message"].as_str().unwrap().contains("max_job_seconds (1 s)"), "{done}");
    let started = time::OffsetDateTime::parse(
        done["started"].as_str().unwrap(),
        &time::format_description::well_known::Rfc3339,
    )
    .unwrap();
    let finished = time::OffsetDateTime::parse(
        done["finished"].as_str().unwrap(),
        &time::format_description::well_known::Rfc3339,
    )
    .unwrap();
    let ran = (finished - started).as_seconds_f64();
    assert!((1.0..10.0).contains(&ran), "stopped after {ran} s");
    assert_eq!(partials(&app.data_dir, &id), Vec::<String>::new());
    assert!(!app.data_dir.join("jobs").join(&id).exists());
    let next = app.submit(&job(300, 2)).await;
    assert_eq!(app.wait_finished(&next).await["status"], "successful");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dismissing_a_job_stops_its_process() {
    let app = spawn_app_with(|_| {}, None).await;
    let id = app
        .submit(&json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
                        "box": {"x_um": 3000, "y_um": 3000}, "particles": 5_000_000, "seed": 1}))
        .await;
    app.wait_for(&id, "placing", |d| d["placed"].as_u64().unwrap_or(0) > 0).await;
    let r = app.client.delete(app.url(&format!("/jobs/{id}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(app.status(&id).await["status"], "dismissed");
    // The worker is free again: the next job runs at once, not after the big one.
    let next = app.submit(&job(300, 2)).await;
    let t = std::time::Instant::now();
    assert_eq!(app.wait_finished(&next).await["status"], "successful");
    assert!(t.elapsed() < std::time::Duration::from_secs(20), "the dismissed job kept its worker");
    assert_eq!(partials(&app.data_dir, &id), Vec::<String>::new());
    app.shutdown().await;
}

#[tokio::test]
async fn a_memory_limit_that_admits_no_job_stops_the_service_from_starting() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = crate::support::test_settings(tmp.path());
    s.max_job_memory_mb = 10;
    let e = powderbed::server::Application::build(s).await.err().expect("refused");
    assert!(e.to_string().contains("max_job_memory_mb = 10 admits no job"), "{e}");
}
