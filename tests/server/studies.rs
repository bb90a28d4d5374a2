//! Studies over HTTP (issue 20): a study's table equals its jobs' summaries and the same
//! jobs run one by one by the library; a fit whose target lies outside its range says so;
//! a bad study is a 422 naming its pointers; DELETE dismisses every unfinished point; a
//! restart mid-study ends with the same rows.

use crate::support::runners::Gate;
use crate::support::{PATIENCE, TestApp, assert_problem, job, poll_until, reference_run};
use crate::support::{Service, spawn_app, spawn_in, test_settings};
use serde_json::{Value, json};
use std::time::Duration;

/// Seeds of each point of [`grid`].
const SEEDS: u64 = 2;

/// Two points (60 and 90 spheres), two seeds each, two measures.
fn grid() -> Value {
    json!({"base": job(60, 41), "seeds": SEEDS,
           "vary": [{"field": "/particles", "values": [60, 90]}],
           "measures": ["porosity_apparent", "coordination_mean"]})
}

async fn post_study(app: &TestApp, study: &Value) -> reqwest::Response {
    app.client.post(app.url("/studies")).json(study).send().await.unwrap()
}

/// Submits a study; its id (checking the 201, its `Location` and its status).
async fn submit(app: &TestApp, study: &Value) -> String {
    let r = post_study(app, study).await;
    assert_eq!(r.status(), 201);
    let loc = r.headers()["location"].to_str().unwrap().to_string();
    let doc: Value = r.json().await.unwrap();
    let id = doc["studyID"].as_str().unwrap().to_string();
    assert_eq!(loc, format!("/studies/{id}"));
    assert!(["accepted", "running"].contains(&doc["status"].as_str().unwrap()), "{doc}");
    id
}

async fn study_status(app: &TestApp, id: &str) -> Value {
    app.get(&format!("/studies/{id}")).await.json().await.unwrap()
}

async fn wait_study(app: &TestApp, id: &str, done: impl Fn(&Value) -> bool) -> Value {
    poll_until(
        || study_status(app, id),
        Duration::from_millis(200),
        done,
        |d| format!("study {id} still: {d}"),
    )
    .await
}

pub(crate) async fn wait_finished(app: &TestApp, id: &str) -> Value {
    wait_study(app, id, crate::support::has_ended).await
}

/// The rows of `study.json`.
pub(crate) async fn rows(app: &TestApp, id: &str) -> Vec<Value> {
    let r = app.get(&format!("/studies/{id}/results/study.json")).await;
    assert_eq!(r.status(), 200);
    let doc: Value = r.json().await.unwrap();
    doc["rows"].as_array().unwrap().clone()
}

/// `rows` without the `jobs` column (which names job ids).
pub(crate) fn without_jobs(rows: &[Value]) -> Vec<Value> {
    rows.iter()
        .map(|r| {
            let mut r = r.clone();
            r.as_object_mut().unwrap().remove("jobs");
            r
        })
        .collect()
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_equals_its_jobs_and_serves_its_table_figure_and_links() {
    let app = spawn_app().await;
    let id = submit(&app, &grid()).await;
    let doc = wait_finished(&app, &id).await;
    assert_eq!(doc["status"], "successful", "{doc}");
    assert_eq!(doc["progress"], 100);
    assert_eq!(doc["jobs"]["successful"], 4, "{doc}");
    let items: Vec<&Value> =
        doc["links"].as_array().unwrap().iter().filter(|l| l["rel"] == "item").collect();
    assert_eq!(items.len(), 4, "{doc}");

    let rows = rows(&app, &id).await;
    assert_eq!(rows.len(), 2);
    // (A bed this thin has no bulk slab: its `segments_mean_porosity` is null.)
    let measures = ["porosity_apparent", "coordination_mean"];
    for (row, n) in rows.iter().zip([60u64, 90]) {
        assert_eq!(row["/particles"].as_f64(), Some(n as f64));
        assert_eq!(row["seeds"], json!([41, 42]));
        let jobs: Vec<String> =
            row["jobs"].as_array().unwrap().iter().map(|j| j.as_str().unwrap().into()).collect();
        assert_eq!(jobs.len(), 2);
        for m in measures {
            // The mean of the point's jobs' own summaries, fetched from the service ...
            let mut served = Vec::new();
            for j in &jobs {
                let r: Value = app.get(&format!("/jobs/{j}/results")).await.json().await.unwrap();
                served.push(r["summary"][m].as_f64().unwrap());
            }
            // ... and of the same jobs run one by one by the library.
            let mut alone = Vec::new();
            for seed in [41, 42] {
                let dir = reference_run(&job(n, seed), seed);
                let s: Value = serde_json::from_slice(
                    &std::fs::read(dir.path().join("summary.json")).unwrap(),
                )
                .unwrap();
                alone.push(s[m].as_f64().unwrap());
            }
            let got = row[format!("{m}_mean")].as_f64().unwrap();
            assert_eq!(got, mean(&served), "{m} at {n}: {row}");
            assert_eq!(got, mean(&alone), "{m} at {n}: {row}");
            assert!(row[format!("{m}_std")].as_f64().unwrap() >= 0.0);
        }
    }
    // The CSV is the same table, with its exact header.
    let csv = app.get(&format!("/studies/{id}/results/study?f=csv")).await;
    assert_eq!(csv.status(), 200);
    assert_eq!(csv.headers()["content-type"], "text/csv");
    let text = csv.text().await.unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "/particles,seeds,porosity_apparent_mean,porosity_apparent_std,\
         coordination_mean_mean,coordination_mean_std,jobs"
    );
    assert_eq!(text.lines().count(), 3);
    let by_accept = app
        .client
        .get(app.url(&format!("/studies/{id}/results/study")))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert_eq!(by_accept.text().await.unwrap(), text);
    let json_default = app.get(&format!("/studies/{id}/results/study")).await;
    assert_eq!(json_default.headers()["content-type"], "application/json");
    // Figures, the results' links; a grid has no fit.json.
    let svg = app.get(&format!("/studies/{id}/results/figures/study.svg")).await;
    assert_eq!(svg.status(), 200);
    assert!(svg.text().await.unwrap().contains("<svg"));
    let png = app.get(&format!("/studies/{id}/results/figures/study.png")).await;
    assert_eq!(&png.bytes().await.unwrap()[..4], b"\x89PNG");
    let index: Value = app.get(&format!("/studies/{id}/results")).await.json().await.unwrap();
    let hrefs: Vec<&str> =
        index["links"].as_array().unwrap().iter().map(|l| l["href"].as_str().unwrap()).collect();
    assert_eq!(hrefs.len(), 4, "{index}");
    assert!(!hrefs.iter().any(|h| h.ends_with("fit.json")));
    assert_eq!(app.get(&format!("/studies/{id}/results/fit.json")).await.status(), 404);
    // Events of a finished study: its status, then the terminal event.
    let ev = app.get(&format!("/studies/{id}/events")).await.text().await.unwrap();
    assert!(ev.contains("event: status") && ev.contains("event: successful"), "{ev}");
    // DELETE of a finished study removes it with its jobs.
    let first_job = rows[0]["jobs"][0].as_str().unwrap().to_string();
    assert_eq!(
        app.client.delete(app.url(&format!("/studies/{id}"))).send().await.unwrap().status(),
        200
    );
    assert_problem(app.get(&format!("/studies/{id}")).await, 404, "no-such-study").await;
    assert_eq!(app.get(&format!("/jobs/{first_job}")).await.status(), 404);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fit_whose_target_is_out_of_reach_says_so_with_the_span() {
    let app = spawn_app().await;
    let study = json!({"base": job(60, 5), "fit": {"field": "/particles", "range": [40, 80],
        "measure": "porosity_apparent", "target": 0.01, "tolerance": 0.001, "seeds": 1}});
    let id = submit(&app, &study).await;
    let doc = wait_finished(&app, &id).await;
    assert_eq!(doc["status"], "successful", "{doc}");
    let r = app.get(&format!("/studies/{id}/results/fit.json")).await;
    assert_eq!(r.status(), 200);
    let fit: Value = r.json().await.unwrap();
    assert_eq!(fit["reached"], false, "{fit}");
    assert!(fit["value"].is_null(), "never a value it did not reach: {fit}");
    let span = fit["span"].as_array().unwrap();
    let (lo, hi) = (span[0].as_f64().unwrap(), span[1].as_f64().unwrap());
    assert!(lo <= hi && lo > 0.01, "{fit}");
    // The span is the lowest and highest mean of the table's rows.
    let means: Vec<f64> = rows(&app, &id)
        .await
        .iter()
        .map(|r| r["porosity_apparent_mean"].as_f64().unwrap())
        .collect();
    assert_eq!(means.len(), 2, "both ends evaluated, nothing more: {means:?}");
    assert_eq!(lo, means.iter().copied().fold(f64::INFINITY, f64::min));
    assert_eq!(hi, means.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_study_is_a_422_naming_its_pointers_and_stores_nothing() {
    let app = spawn_app_with_max(5).await;
    let pointers = |doc: &Value| -> Vec<String> {
        doc["errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["pointer"].as_str().unwrap().into())
            .collect()
    };
    // A pointer into nothing, and a field that is not a number.
    let bad = json!({"base": job(60, 1), "vary": [{"field": "/adhesion/gapnm", "values": [1]},
                                                  {"field": "/psd/kind", "values": [1, 2]}]});
    let doc = assert_problem(post_study(&app, &bad).await, 422, "invalid-study").await;
    let p = pointers(&doc);
    assert!(
        p.contains(&"/vary/0/field".to_string()) && p.contains(&"/vary/1/field".to_string()),
        "{doc}"
    );
    // Too many jobs for max_study_jobs = 5: 3 points x 2 seeds.
    let many = json!({"base": job(60, 1), "seeds": 2,
                      "vary": [{"field": "/particles", "values": [50, 60, 70]}]});
    let doc = assert_problem(post_study(&app, &many).await, 422, "invalid-study").await;
    assert!(pointers(&doc).contains(&"/vary".to_string()), "{doc}");
    assert!(doc.to_string().contains("6 jobs"), "{doc}");
    // A point that is not a valid job, at its axis.
    let point = json!({"base": job(60, 1), "vary": [{"field": "/particles", "values": [60, 0]}]});
    let doc = assert_problem(post_study(&app, &point).await, 422, "invalid-study").await;
    assert!(pointers(&doc).contains(&"/vary/0".to_string()), "{doc}");
    // Nothing was queued.
    let jobs: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(jobs["jobs"].as_array().unwrap().len(), 0, "{jobs}");
    assert_problem(app.get("/studies/not-a-uuid").await, 404, "no-such-study").await;
    app.shutdown().await;
}

async fn spawn_app_with_max(max: u64) -> TestApp {
    crate::support::spawn_app_with(|s| s.max_study_jobs = max, None).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn delete_dismisses_every_unfinished_point() {
    let tmp = tempfile::tempdir().unwrap();
    let mut settings = test_settings(tmp.path());
    settings.workers = 2;
    let gate = Gate::default(); // never opened: the jobs run until dismissed
    let app = spawn_in(settings, Some(gate.runner())).await;
    let study = json!({"base": job(60, 3), "seeds": 1,
                       "vary": [{"field": "/particles", "values": [50, 60, 70]}]});
    let id = submit(&app, &study).await;
    let doc = wait_study(&app, &id, |d| d["jobs"]["running"] == 2).await;
    assert_eq!(doc["status"], "running", "{doc}");
    let r = app.client.delete(app.url(&format!("/studies/{id}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["status"], "dismissed", "{doc}");
    assert_eq!(doc["jobs"]["dismissed"], 3, "every point, running or queued: {doc}");
    for l in doc["links"].as_array().unwrap().iter().filter(|l| l["rel"] == "item") {
        let j: Value = app.get(l["href"].as_str().unwrap()).await.json().await.unwrap();
        assert_eq!(j["status"], "dismissed", "{j}");
    }
    assert_problem(
        app.get(&format!("/studies/{id}/results/study.csv")).await,
        410,
        "job-dismissed",
    )
    .await;
    // It stays dismissed: the planner does not revive it.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let doc = study_status(&app, &id).await;
    assert_eq!(
        (doc["status"].as_str(), doc["jobs"]["dismissed"].as_u64()),
        (Some("dismissed"), Some(3))
    );
    gate.open();
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restart_mid_study_ends_with_the_same_rows() {
    // The reference: the study run without interruption.
    let app = spawn_app().await;
    let id = submit(&app, &grid()).await;
    assert_eq!(wait_finished(&app, &id).await["status"], "successful");
    let reference = without_jobs(&rows(&app, &id).await);
    app.shutdown().await;

    // The same study, stopped while its first job is held at the gate, then restarted.
    let tmp = tempfile::tempdir().unwrap();
    let mut settings = test_settings(tmp.path());
    settings.shutdown_deadline_s = 1;
    let gate = Gate::default();
    let app = spawn_in(settings.clone(), Some(gate.runner())).await;
    let id = submit(&app, &grid()).await;
    wait_study(&app, &id, |d| d["jobs"]["running"] == 1).await;
    app.shutdown().await;
    let app = spawn_in(settings, None).await;
    let doc = wait_finished(&app, &id).await;
    assert_eq!(doc["status"], "successful", "{doc}");
    assert_eq!(doc["jobs"]["successful"], 4, "no job planned twice: {doc}");
    assert_eq!(without_jobs(&rows(&app, &id).await), reference);
    let _ = PATIENCE;
    app.shutdown().await;
}

/// Two PostgreSQL replicas: both run points of one study, one is killed mid-study, the
/// other ends it with the same rows (but for `jobs`) as one in-process server on SQLite.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_across_two_replicas_survives_one_killed_mid_study() {
    use crate::support::postgres::TestPostgres;
    use crate::support::replica::Replica;
    let Some(pg) = TestPostgres::start() else { return };
    // Jobs of a second or more (10^5 spheres and more in a 1 mm square bed), so that both
    // replicas are seen running points at once and the kill lands while points run (beds
    // of a few thousand spheres end in milliseconds on an idle machine: the two were never
    // seen running together).
    let base = json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
                      "box": {"x_um": 1000, "y_um": 1000}, "particles": 150000, "seed": 11});
    let study = json!({"base": base, "seeds": 2,
                       "vary": [{"field": "/particles", "values": [150000, 200000]}],
                       "measures": ["porosity_apparent", "coordination_mean"]});
    let app = spawn_app().await;
    let id = submit(&app, &study).await;
    assert_eq!(wait_finished(&app, &id).await["status"], "successful");
    let reference = without_jobs(&rows(&app, &id).await);
    app.shutdown().await;

    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    let mut r1 = Replica::start("r1", &url, data.path(), &[]);
    let r2 = Replica::start("r2", &url, data.path(), &[]);
    let r = reqwest::Client::new().post(r1.url("/studies")).json(&study).send().await.unwrap();
    assert_eq!(r.status(), 201);
    let id = r.json::<Value>().await.unwrap()["studyID"].as_str().unwrap().to_string();
    // Both replicas run a point of it, then r1 dies.
    let t = std::time::Instant::now();
    loop {
        let running = pg.query(&format!(
            "SELECT COUNT(DISTINCT replica) FROM jobs WHERE study_id = '{id}' AND status = 'running'"
        ));
        if running.trim() == "2" {
            break;
        }
        assert!(t.elapsed() < PATIENCE, "both replicas never ran the study's points");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    r1.kill();
    let path = format!("/studies/{id}");
    let doc = poll_until(
        || r2.get_json(&path),
        Duration::from_millis(250),
        crate::support::has_ended,
        |d| format!("study {id} still: {d}"),
    )
    .await;
    assert_eq!(doc["status"], "successful", "{doc}");
    assert_eq!(doc["jobs"]["successful"], 4, "each point-seed stored once: {doc}");
    let served: Value = r2.get_json(&format!("/studies/{id}/results/study.json")).await;
    assert_eq!(without_jobs(served["rows"].as_array().unwrap()), reference);
}
