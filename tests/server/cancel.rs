//! DELETE: a queued job is dismissed at once, a running one stops, a finished one goes away.

use crate::support::Service;
use crate::support::runners::Gate;
use crate::support::sse::Reader;
use crate::support::{PATIENCE, assert_problem, job, spawn_app, spawn_app_with};
use serde_json::Value;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dismiss_queued_and_running_jobs() {
    let gate = Gate::default();
    let app = spawn_app_with(|_| {}, Some(gate.runner())).await;
    let running = app.submit(&job(100, 1)).await;
    app.wait_status(&running, "running").await;
    let queued = app.submit(&job(100, 2)).await;
    assert_eq!(app.status(&queued).await["status"], "accepted");
    let events = app.get(&format!("/jobs/{running}/events")).await;

    // Queued: dismissed at once.
    let r = app.client.delete(app.url(&format!("/jobs/{queued}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["status"], "dismissed");
    assert_eq!(app.status(&queued).await["status"], "dismissed");

    // Running: stops (the gate runner checks cancellation every 10 ms) and is dismissed.
    // Let it publish progress first: the live version runs ahead of the stored one.
    app.wait_for(&running, "progressing", |d| d["placed"].as_u64().unwrap() >= 30).await;
    let etag = |r: &reqwest::Response| {
        let t = r.headers()["etag"].to_str().unwrap().to_string();
        t.trim_end_matches('"').rsplit('-').next().unwrap().parse::<u64>().unwrap()
    };
    let seen = etag(&app.get(&format!("/jobs/{running}")).await);
    let r = app.client.delete(app.url(&format!("/jobs/{running}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let doc = app.wait_status(&running, "dismissed").await;
    let after = etag(&app.get(&format!("/jobs/{running}")).await);
    assert!(after > seen, "version went from {seen} to {after}: an ETag could repeat");
    assert!(doc["finished"].is_string());
    // Its event stream ends with `dismissed`.
    let kinds: Vec<String> =
        Reader::new(events).collect(PATIENCE).await.into_iter().map(|e| e.event).collect();
    assert_eq!(kinds.last().map(String::as_str), Some("dismissed"), "{kinds:?}");
    // No results, ever.
    assert_problem(app.get(&format!("/jobs/{running}/results")).await, 410, "job-dismissed").await;
    gate.open();
    // The worker is free for the next job; the dismissed ones never ran to the end.
    let next = app.submit(&job(100, 3)).await;
    assert_eq!(app.wait_finished(&next).await["status"], "successful");
    assert_eq!(app.status(&queued).await["status"], "dismissed");
    assert!(!app.data_dir.join("jobs").join(&running).exists());
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deleting_a_finished_job_removes_it_and_its_files() {
    let app = spawn_app().await;
    let id = app.submit(&job(100, 1)).await;
    app.wait_status(&id, "successful").await;
    let dir = app.data_dir.join("jobs").join(&id);
    assert!(dir.join("packing.csv").is_file());
    let r = app.client.delete(app.url(&format!("/jobs/{id}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["status"], "dismissed");
    assert!(!dir.exists(), "results directory left behind");
    assert_problem(app.get(&format!("/jobs/{id}")).await, 404, "no-such-job").await;
    let r = app.client.delete(app.url(&format!("/jobs/{id}"))).send().await.unwrap();
    assert_problem(r, 404, "no-such-job").await;
    app.shutdown().await;
}
