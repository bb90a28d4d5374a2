//! Retention: `retention_hours` removes a finished job's result files that long after it
//! finished, `max_results_mb` the oldest jobs' files once the total exceeds it (as each job
//! finishes and at start-up). The status documents stay, with `expired`; the result URLs
//! answer 410. On SQLite in this process, and on PostgreSQL with two replicas of the binary
//! sharing one data directory (skipped, loudly, without the Debian package).

use crate::support::Service;
use crate::support::postgres::TestPostgres;
use crate::support::replica::Replica;
use crate::support::{TestApp, assert_problem, job, spawn_in, test_settings};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

/// Every result and figure URL of a job.
const RESULT_PATHS: [&str; 7] = [
    "/results",
    "/results/packing?f=csv",
    "/results/packing?f=f32&max=10",
    "/results/porosity",
    "/results/job",
    "/results/figures",
    "/results/figures/porosity-z.svg",
];

/// Bytes the files under `dir` take (as the service counts them: allocated blocks).
fn dir_bytes(dir: &Path) -> u64 {
    use std::os::unix::fs::MetadataExt;
    let mut total = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let m = e.metadata().unwrap();
        total += if m.is_dir() { dir_bytes(&e.path()) } else { m.blocks() * 512 };
    }
    total
}

/// A job whose results take a few MB.
fn sized_job(seed: u64) -> Value {
    job(20_000, seed)
}

/// Asserts that job `id`'s status document is kept, successful with its figures, marked
/// expired, and that every result URL answers 410 saying why (`setting`).
async fn assert_expired(get: impl AsyncGet, id: &str, setting: &str) {
    let doc: Value = get.get(&format!("/jobs/{id}")).await.json().await.unwrap();
    assert_eq!(doc["status"], "successful", "{doc}");
    assert!(doc["expired"].is_string(), "{doc}");
    assert!(doc["placed"].as_u64() > Some(0), "{doc}");
    for p in RESULT_PATHS {
        let r = get.get(&format!("/jobs/{id}{p}")).await;
        let problem = assert_problem(r, 410, "results-expired").await;
        let detail = problem["detail"].as_str().unwrap();
        assert!(detail.contains(setting), "{p}: {detail}");
        assert!(detail.contains(doc["expired"].as_str().unwrap()), "{p}: {detail}");
    }
}

async fn assert_kept(get: impl AsyncGet, id: &str) {
    let doc: Value = get.get(&format!("/jobs/{id}")).await.json().await.unwrap();
    assert!(doc["expired"].is_null(), "{doc}");
    assert_eq!(get.get(&format!("/jobs/{id}/results/packing")).await.status(), 200);
}

/// Whether job `id` is marked expired now.
async fn is_expired(get: impl AsyncGet, id: &str) -> bool {
    let doc: Value = get.get(&format!("/jobs/{id}")).await.json().await.unwrap();
    doc["expired"].is_string()
}

/// Waits until job `id` is marked expired.
async fn wait_expired(get: impl AsyncGet + Copy, id: &str) {
    let t = std::time::Instant::now();
    while !is_expired(get, id).await {
        assert!(t.elapsed() < crate::support::PATIENCE, "job {id} never expired");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Waits until `dir` has been removed.
async fn wait_gone(dir: &Path) {
    let t = std::time::Instant::now();
    while dir.exists() {
        assert!(t.elapsed() < crate::support::PATIENCE, "{} stays", dir.display());
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// A service to GET from: in this process or a replica.
trait AsyncGet {
    fn get(&self, path: &str) -> impl std::future::Future<Output = reqwest::Response>;
}

impl AsyncGet for &TestApp {
    async fn get(&self, path: &str) -> reqwest::Response {
        TestApp::get(self, path).await
    }
}

impl AsyncGet for &Replica {
    async fn get(&self, path: &str) -> reqwest::Response {
        crate::support::server_process::ServerProcess::get(self, path).await
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn by_age_the_oldest_results_go_first_and_answer_410() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = test_settings(tmp.path());
    s.retention_hours = 0.0005; // 1.8 s; swept every second
    let app = spawn_in(s, None).await;
    let old = app.submit(&job(50, 1)).await;
    app.wait_status(&old, "successful").await;
    // More than a sweep apart: the sweep that takes the old job leaves the new one.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let new = app.submit(&job(50, 2)).await;
    app.wait_status(&new, "successful").await;
    assert_kept(&app, &new).await;
    wait_expired(&app, &old).await;
    assert!(!is_expired(&app, &new).await, "the newer job expired with the older one");
    // Marked in the store first, then removed.
    wait_gone(&tmp.path().join("jobs").join(&old)).await;
    assert_expired(&app, &old, "retention_hours = 0.0005").await;
    // The newer one follows, its document kept.
    wait_expired(&app, &new).await;
    assert_expired(&app, &new, "retention_hours").await;
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 2, "{listed}");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn by_quota_the_oldest_results_go_as_jobs_finish_and_at_start_up() {
    let tmp = tempfile::tempdir().unwrap();
    // The size of one job's results, from a first run without a quota.
    let app = spawn_in(test_settings(tmp.path()), None).await;
    let first = app.submit(&sized_job(1)).await;
    app.wait_status(&first, "successful").await;
    app.shutdown().await;
    let size = dir_bytes(&tmp.path().join("jobs").join(&first));
    assert!(size > 2_000_000, "a job's results take {size} bytes");

    // Room for two and a half.
    let mut s = test_settings(tmp.path());
    s.max_results_mb = (size * 5 / 2).div_ceil(1_000_000);
    let app = spawn_in(s, None).await;
    assert_kept(&app, &first).await;
    let second = app.submit(&sized_job(2)).await;
    app.wait_status(&second, "successful").await;
    let third = app.submit(&sized_job(3)).await;
    app.wait_status(&third, "successful").await;
    wait_expired(&app, &first).await;
    assert_expired(&app, &first, "max_results_mb").await;
    assert_kept(&app, &second).await;
    assert_kept(&app, &third).await;
    let fourth = app.submit(&sized_job(4)).await;
    app.wait_status(&fourth, "successful").await;
    wait_expired(&app, &second).await;
    assert_kept(&app, &third).await;
    assert_kept(&app, &fourth).await;
    app.shutdown().await;

    // A smaller quota at start-up: the older of the two kept goes before any job runs.
    let mut s = test_settings(tmp.path());
    s.max_results_mb = (size * 3 / 2).div_ceil(1_000_000);
    let app = spawn_in(s, None).await;
    assert!(is_expired(&app, &third).await, "the quota was not applied at start-up");
    assert_expired(&app, &third, "max_results_mb").await;
    assert_kept(&app, &fourth).await;
    let left: Vec<String> = std::fs::read_dir(tmp.path().join("jobs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, vec![fourth.clone()]);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_negative_retention_is_refused_at_start_up() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = test_settings(tmp.path());
    s.retention_hours = -1.0;
    let err = powderbed::server::Application::build(s).await.err().expect("refused");
    assert!(format!("{err:#}").contains("retention_hours"), "{err:#}");
}

/// The replicas' log lines saying they removed job `id`'s results.
fn removals(replicas: &[&Replica], id: &str) -> usize {
    replicas
        .iter()
        .flat_map(|r| r.events("results expired and removed"))
        .filter(|e| e["fields"]["job"] == id)
        .count()
}

/// Asserts that exactly one of `replicas` removed job `id`'s results, and that none does
/// again over the next sweeps.
async fn assert_removed_once(replicas: &[&Replica], id: &str) {
    let t = std::time::Instant::now();
    while removals(replicas, id) == 0 {
        assert!(t.elapsed() < crate::support::PATIENCE, "no replica removed job {id}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(1500)).await;
    assert_eq!(removals(replicas, id), 1, "job {id}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_replicas_on_postgres_expire_by_quota_then_by_age_each_job_once() {
    let Some(pg) = TestPostgres::start() else { return };
    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    // The size of one job's results, from a first run without a quota.
    let r1 = Replica::start("r1", &url, data.path(), &[]);
    let first = r1.submit(&sized_job(1)).await;
    r1.wait_status(&first, "successful").await;
    drop(r1);
    let size = dir_bytes(&data.path().join("jobs").join(&first));

    let quota = (size * 5 / 2).div_ceil(1_000_000).to_string();
    let env = [("POWDERBED_MAX_RESULTS_MB", quota.as_str())];
    let r1 = Replica::start("r1", &url, data.path(), &env);
    let r2 = Replica::start("r2", &url, data.path(), &env);
    let second = r1.submit(&sized_job(2)).await;
    r2.wait_status(&second, "successful").await;
    let third = r2.submit(&sized_job(3)).await;
    r1.wait_status(&third, "successful").await;
    wait_expired(&r2, &first).await;
    for r in [&r1, &r2] {
        assert_expired(r, &first, "max_results_mb").await;
        assert_kept(r, &second).await;
        assert_kept(r, &third).await;
    }
    wait_gone(&data.path().join("jobs").join(&first)).await;
    assert_removed_once(&[&r1, &r2], &first).await;
    drop((r1, r2));

    // By age, both replicas sweeping every second: the older job first, each removed once.
    let env = [("POWDERBED_RETENTION_HOURS", "0.0005")];
    let r1 = Replica::start("r1", &url, data.path(), &env);
    let r2 = Replica::start("r2", &url, data.path(), &env);
    wait_expired(&r1, &second).await;
    wait_expired(&r2, &third).await;
    for r in [&r1, &r2] {
        assert_expired(r, &second, "retention_hours").await;
        assert_expired(r, &third, "retention_hours").await;
    }
    let order = pg.query(&format!(
        "SELECT (SELECT expired FROM jobs WHERE id = '{second}') <= (SELECT expired FROM jobs WHERE id = '{third}')"
    ));
    assert_eq!(order.trim(), "t", "the older job did not go first");
    for id in [&second, &third] {
        wait_gone(&data.path().join("jobs").join(id)).await;
        assert_removed_once(&[&r1, &r2], id).await;
    }
    let left = std::fs::read_dir(data.path().join("jobs")).unwrap().count();
    assert_eq!(left, 0);
}
