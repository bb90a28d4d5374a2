//! 50 concurrent clients polling while jobs run: every answer a success about the job asked
//! for, no client seeing a job go backwards, no job lost. Prints latency figures (`cargo
//! test --test api load -- --nocapture`).

use crate::support::Service;
use crate::support::{job, spawn_app_with};
use serde_json::Value;
use std::time::{Duration, Instant};

const CLIENTS: usize = 50;
const REQUESTS_PER_CLIENT: usize = 40;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_clients_polling_while_jobs_run() {
    let app = spawn_app_with(|s| s.workers = 2, None).await;
    let mut ids = Vec::new();
    for seed in 0..4 {
        ids.push(app.submit(&job(60_000, seed)).await);
    }
    let started = Instant::now();
    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let client = app.client.clone();
        let base = app.base.clone();
        let ids = ids.clone();
        tasks.push(tokio::spawn(async move {
            let mut lat = Vec::with_capacity(REQUESTS_PER_CLIENT);
            // Per answer: the path and what went wrong with it, if anything.
            let mut wrong = Vec::new();
            // The spheres placed last seen of each job, by this client.
            let mut seen = std::collections::HashMap::<String, u64>::new();
            for i in 0..REQUESTS_PER_CLIENT {
                let asked = match (c + i) % 5 {
                    4 => None,
                    k => Some(ids[k % ids.len()].clone()),
                };
                let path =
                    asked.as_ref().map_or("/jobs?limit=10".to_string(), |id| format!("/jobs/{id}"));
                let t = Instant::now();
                let r = client.get(format!("{base}{path}")).send().await.expect("request");
                let status = r.status();
                let body: Value = r.json().await.unwrap_or(Value::Null);
                lat.push(t.elapsed());
                if !status.is_success() {
                    wrong.push(format!("{path}: {status} {body}"));
                } else if let Some(id) = &asked {
                    let placed = body["placed"].as_u64().unwrap_or(0);
                    if body["jobID"] != id.as_str() {
                        wrong.push(format!("{path}: the document of another job: {body}"));
                    } else if placed < seen.get(id).copied().unwrap_or(0) {
                        wrong.push(format!("{path}: placed went back to {placed}: {body}"));
                    }
                    seen.insert(id.clone(), placed);
                } else if body["jobs"].as_array().is_none_or(|j| j.len() != ids.len()) {
                    wrong.push(format!("{path}: not the {} jobs: {body}", ids.len()));
                }
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
            (lat, wrong)
        }));
    }
    let mut all: Vec<Duration> = Vec::new();
    let mut wrong: Vec<String> = Vec::new();
    for t in tasks {
        let (lat, w) = t.await.unwrap();
        all.extend(lat);
        wrong.extend(w);
    }
    let wall = started.elapsed();
    all.sort();
    let q = |p: f64| all[((all.len() - 1) as f64 * p) as usize];
    eprintln!(
        "load: {} requests from {CLIENTS} clients in {wall:?} ({:.0} req/s): p50 {:?} p95 {:?} p99 {:?} max {:?}",
        all.len(),
        all.len() as f64 / wall.as_secs_f64(),
        q(0.5),
        q(0.95),
        q(0.99),
        all[all.len() - 1]
    );
    assert!(
        wrong.is_empty(),
        "{} wrong answers, e.g. {:#?}",
        wrong.len(),
        &wrong[..wrong.len().min(5)]
    );
    // No job lost or run short: each listed once, successful with every sphere.
    for id in &ids {
        let doc = app.wait_finished(id).await;
        assert_eq!(doc["status"], "successful", "{doc}");
        assert_eq!(doc["placed"], 60_000, "{doc}");
    }
    let listed: Value = app.get("/jobs?limit=100").await.json().await.unwrap();
    let mut listed: Vec<&str> =
        listed["jobs"].as_array().unwrap().iter().map(|j| j["jobID"].as_str().unwrap()).collect();
    listed.sort_unstable();
    let mut expected: Vec<&str> = ids.iter().map(String::as_str).collect();
    expected.sort_unstable();
    assert_eq!(listed, expected);
    let m = app.get("/metrics").await.text().await.unwrap();
    assert!(m.contains("powderbed_http_request_duration_seconds_bucket"), "{m}");
    assert!(m.contains("powderbed_jobs{status=\"successful\"}"), "{m}");
    assert!(m.contains("powderbed_spheres_placed_total"), "{m}");
    assert!(m.contains("powderbed_queue_depth"), "{m}");
    app.shutdown().await;
}
