//! The event stream: status first, progress, the terminal event, then the end.

use crate::support::Service;
use crate::support::runners::{Gate, slow};
use crate::support::schema::assert_valid;
use crate::support::sse::Reader;
use crate::support::{PATIENCE, job, spawn_app_with};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sse_sequence_is_status_progress_terminal_then_end() {
    // About 1.5 s of reported progress before the real run.
    let app = spawn_app_with(|_| {}, Some(slow(150))).await;
    let id = app.submit(&job(200, 5)).await;
    let r = app.get(&format!("/jobs/{id}/events")).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "text/event-stream");
    assert_eq!(r.headers()["x-accel-buffering"], "no");
    assert!(r.headers()["cache-control"].to_str().unwrap().contains("no-cache"));
    let t0 = std::time::Instant::now();
    let events = Reader::new(r).collect(PATIENCE).await;
    let secs = t0.elapsed().as_secs_f64();
    let kinds: Vec<&str> = events.iter().map(|e| e.event.as_str()).collect();
    assert_eq!(kinds[0], "status", "{kinds:?}");
    assert_eq!(kinds[kinds.len() - 1], "successful", "{kinds:?}");
    assert_eq!(kinds[kinds.len() - 2], "status", "{kinds:?}");
    let progress: Vec<_> = events.iter().filter(|e| e.event == "progress").collect();
    assert!(progress.len() >= 2, "expected progress events: {kinds:?}");
    // Only status and progress between the first and the terminal event.
    assert!(kinds.iter().all(|k| matches!(*k, "status" | "progress" | "successful")));
    // At most 4 progress events per second over the stream's life (+1 for the first).
    let bound = (4.0 * secs).floor() as usize + 1;
    assert!(progress.len() <= bound, "{} progress events in {secs:.2} s", progress.len());
    for e in &events {
        if e.event == "progress" {
            assert_valid("ProgressEvent", &e.json());
        } else {
            assert_valid("StatusInfo", &e.json());
        }
    }
    // ids are the job's versions: never decreasing.
    let ids: Vec<u64> = events.iter().map(|e| e.id.as_ref().unwrap().parse().unwrap()).collect();
    assert!(ids.windows(2).all(|w| w[0] <= w[1]), "{ids:?}");
    let last = events.last().unwrap().json();
    assert_eq!(last["status"], "successful");
    assert_eq!(last["jobID"], id.as_str());
    // Progress numbers climb.
    let placed: Vec<u64> = progress.iter().map(|e| e.json()["placed"].as_u64().unwrap()).collect();
    assert!(placed.windows(2).all(|w| w[0] < w[1]), "{placed:?}");

    // A finished job's stream: its status and terminal event, then the end.
    let r = app.get(&format!("/jobs/{id}/events")).await;
    let kinds: Vec<String> =
        Reader::new(r).collect(PATIENCE).await.into_iter().map(|e| e.event).collect();
    assert_eq!(kinds, ["status", "successful"]);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn last_event_id_resumes_with_a_fresh_snapshot() {
    let gate = Gate::default();
    let app = spawn_app_with(|_| {}, Some(gate.runner())).await;
    let id = app.submit(&job(100, 5)).await;
    app.wait_status(&id, "running").await;
    let r = app.get(&format!("/jobs/{id}/events")).await;
    let mut first = Reader::new(r);
    let mut last_id = 0u64;
    let mut got_progress = false;
    while !got_progress {
        let e = first.next(PATIENCE).await.expect("an event");
        last_id = e.id.unwrap().parse().unwrap();
        got_progress = e.event == "progress";
    }
    drop(first); // the client goes away

    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/events")))
        .header("last-event-id", last_id.to_string())
        .send()
        .await
        .unwrap();
    let mut again = Reader::new(r);
    let e = again.next(PATIENCE).await.unwrap();
    assert_eq!(e.event, "status");
    assert_valid("StatusInfo", &e.json());
    assert_eq!(e.json()["status"], "running");
    let resumed: u64 = e.id.unwrap().parse().unwrap();
    assert!(resumed >= last_id, "resumed at {resumed}, had seen {last_id}");
    gate.open();
    let rest: Vec<String> = again.collect(PATIENCE).await.into_iter().map(|e| e.event).collect();
    assert_eq!(rest.last().map(String::as_str), Some("successful"), "{rest:?}");
    app.shutdown().await;
}
