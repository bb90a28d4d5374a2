//! Idempotent POST, conditional GETs, gzip.

use crate::support::Service;
use crate::support::{assert_problem, job, spawn_app};
use serde_json::Value;
use std::io::Read;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_key_returns_the_same_job() {
    let app = spawn_app().await;
    let post = |key: &'static str, n: u64| {
        app.client.post(app.url("/jobs")).header("idempotency-key", key).json(&job(n, 1)).send()
    };
    let a = post("k-1", 100).await.unwrap();
    assert_eq!(a.status(), 201);
    let a: Value = a.json().await.unwrap();
    let b = post("k-1", 100).await.unwrap();
    assert_eq!(b.status(), 201);
    assert_eq!(b.headers()["idempotent-replayed"], "true");
    let loc = b.headers()["location"].to_str().unwrap().to_string();
    let b: Value = b.json().await.unwrap();
    assert_eq!(a["jobID"], b["jobID"]);
    assert_eq!(loc, format!("/jobs/{}", a["jobID"].as_str().unwrap()));
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 1);
    // Same key, another body.
    assert_problem(post("k-1", 101).await.unwrap(), 422, "idempotency-key-reused").await;
    // Another key, another job.
    let c: Value = post("k-2", 100).await.unwrap().json().await.unwrap();
    assert_ne!(a["jobID"], c["jobID"]);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn etags_and_304_on_status_and_results_and_gzip() {
    let app = spawn_app().await;
    let id = app.submit(&job(2000, 1)).await;
    app.wait_status(&id, "successful").await;

    let r = app.get(&format!("/jobs/{id}")).await;
    let tag = r.headers()["etag"].to_str().unwrap().to_string();
    assert!(tag.starts_with("W/\""), "status ETag should be weak: {tag}");
    assert!(!r.headers().contains_key("retry-after"), "a finished job needs no Retry-After");
    let cond = |path: String, tag: String| {
        app.client.get(app.url(&path)).header("if-none-match", tag).send()
    };
    let r = cond(format!("/jobs/{id}"), tag.clone()).await.unwrap();
    assert_eq!(r.status(), 304);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), tag);
    let r = cond(format!("/jobs/{id}"), "W/\"other\"".into()).await.unwrap();
    assert_eq!(r.status(), 200);

    let path = format!("/jobs/{id}/results/packing");
    let r = app.get(&path).await;
    let strong = r.headers()["etag"].to_str().unwrap().to_string();
    assert!(strong.starts_with('"'), "stored files carry a strong ETag: {strong}");
    let plain = r.bytes().await.unwrap();
    assert_eq!(cond(path.clone(), strong.clone()).await.unwrap().status(), 304);
    // A JSON packing has its own tag.
    let r = app.get(&format!("{path}?f=json")).await;
    assert_ne!(r.headers()["etag"].to_str().unwrap(), strong);

    // gzip when asked; the tag turns weak (the body is compressed on the fly).
    let r = app.client.get(app.url(&path)).header("accept-encoding", "gzip").send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-encoding"], "gzip");
    assert!(r.headers()["etag"].to_str().unwrap().starts_with("W/"));
    let gz = r.bytes().await.unwrap();
    assert!(gz.len() < plain.len());
    let mut unzipped = Vec::new();
    flate2::read::GzDecoder::new(&gz[..]).read_to_end(&mut unzipped).unwrap();
    assert!(unzipped == plain);
    app.shutdown().await;
}
