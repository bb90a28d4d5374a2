//! Shutdown and restart in-process: a job stopped by shutdown is requeued and reruns to the
//! same result; event streams close; an unwritable data directory is an error, not a loss.

use crate::support::Service;
use crate::support::runners::Gate;
use crate::support::sse::Reader;
use crate::support::{PATIENCE, job, reference_run, spawn_in, test_settings};
use powderbed::server::Application;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_requeues_running_jobs_and_closes_streams_and_restart_finishes_them() {
    let tmp = tempfile::tempdir().unwrap();
    let mut settings = test_settings(tmp.path());
    settings.shutdown_deadline_s = 2;
    let gate = Gate::default(); // never opened: the job can only stop by shutdown
    let app = spawn_in(settings.clone(), Some(gate.runner())).await;
    let running = app.submit(&job(400, 9)).await;
    app.wait_status(&running, "running").await;
    let queued = app.submit(&job(300, 8)).await;
    let mut events = Reader::new(app.get(&format!("/jobs/{running}/events")).await);
    assert_eq!(events.next(PATIENCE).await.unwrap().event, "status");
    let t = std::time::Instant::now();
    app.shutdown().await; // returns once the service has stopped
    assert!(t.elapsed() < std::time::Duration::from_secs(10), "shutdown took {:?}", t.elapsed());
    // The stream ended (no terminal event: the job did not end).
    let rest = events.collect(PATIENCE).await;
    assert!(rest.iter().all(|e| e.event == "progress" || e.event == "status"), "{rest:?}");

    // Restart on the same directory with the real engine: both jobs run to the end.
    let app = spawn_in(settings, None).await;
    let doc = app.wait_finished(&running).await;
    assert_eq!(doc["status"], "successful", "{doc}");
    assert_eq!(app.wait_finished(&queued).await["status"], "successful");
    let csv = app.get(&format!("/jobs/{running}/results/packing")).await.bytes().await.unwrap();
    let reference = reference_run(&job(400, 9), 9);
    assert!(csv == std::fs::read(reference.path().join("packing.csv")).unwrap());
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn results_that_cannot_be_written_fail_the_job_with_a_clear_message() {
    let tmp = tempfile::tempdir().unwrap();
    let app = spawn_in(test_settings(tmp.path()), None).await;
    // Make `jobs/` unusable (a file where the directory was; permissions do not stop root).
    std::fs::remove_dir_all(tmp.path().join("jobs")).unwrap();
    std::fs::write(tmp.path().join("jobs"), b"not a directory").unwrap();
    let id = app.submit(&job(100, 1)).await;
    let doc = app.wait_finished(&id).await;
    assert_eq!(doc["status"], "failed");
    let msg = doc["message"].as_str().unwrap();
    assert!(msg.contains("could not write the results"), "{msg}");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unusable_data_directory_is_a_clear_startup_error() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("plain-file");
    std::fs::write(&file, b"x").unwrap();
    let err = Application::build(test_settings(&file)).await.err().expect("build must fail");
    let msg = format!("{err:#}");
    assert!(msg.contains("data directory") && msg.contains("plain-file"), "{msg}");
}
