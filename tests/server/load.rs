//! 50 concurrent clients polling while jobs run: no errors. Prints latency figures
//! (`cargo test --test api load -- --nocapture`).

use crate::support::{job, spawn_app_with};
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
            for i in 0..REQUESTS_PER_CLIENT {
                let path = match (c + i) % 5 {
                    4 => "/jobs?limit=10".to_string(),
                    k => format!("/jobs/{}", ids[k % ids.len()]),
                };
                let t = Instant::now();
                let r = client.get(format!("{base}{path}")).send().await.expect("request");
                let status = r.status();
                let _ = r.bytes().await.expect("body");
                lat.push(t.elapsed());
                assert!(status.is_success(), "{path}: {status}");
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
            lat
        }));
    }
    let mut all: Vec<Duration> = Vec::new();
    for t in tasks {
        all.extend(t.await.unwrap());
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
    assert_eq!(all.len(), CLIENTS * REQUESTS_PER_CLIENT);
    for id in &ids {
        assert_eq!(app.wait_finished(id).await["status"], "successful");
    }
    let m = app.get("/metrics").await.text().await.unwrap();
    assert!(m.contains("powderbed_http_request_duration_seconds_bucket"), "{m}");
    assert!(m.contains("powderbed_jobs{status=\"successful\"}"), "{m}");
    assert!(m.contains("powderbed_spheres_placed_total"), "{m}");
    assert!(m.contains("powderbed_queue_depth"), "{m}");
    app.shutdown().await;
}
