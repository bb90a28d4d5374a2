//! The results volume's free space (`min_free_disk_mb`): a job is refused (507) before it
//! runs while the volume is short, a queued job waits for space, `/ready` says why; and a
//! disk that fills during a run fails that job alone, without partial files, the store
//! intact.

use crate::support::Service;
use crate::support::{assert_no_partials, assert_problem, job, spawn_app_with};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Bytes an unprivileged writer may still put on `path`'s file system (what the service
/// reads).
fn free_bytes(path: &Path) -> u64 {
    let st = rustix::fs::statvfs(path).unwrap();
    st.f_bavail * st.f_frsize
}

/// A file of `bytes` that really takes its space (allocated, not sparse); removed on drop.
struct Ballast(PathBuf);

impl Ballast {
    fn new(path: PathBuf, bytes: u64) -> Self {
        let f = std::fs::File::create(&path).unwrap();
        rustix::fs::fallocate(&f, rustix::fs::FallocateFlags::empty(), 0, bytes)
            .expect("fallocate");
        f.sync_all().unwrap();
        Ballast(path)
    }
}

impl Drop for Ballast {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// A 1 mm square bed: seconds of work.
fn long_job(n: u64, seed: u64) -> Value {
    json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
           "box": {"x_um": 1000, "y_um": 1000}, "particles": n, "seed": seed})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn below_min_free_disk_mb_a_job_is_refused_with_507_and_ready_says_why() {
    // More than any volume has.
    let app = spawn_app_with(|s| s.min_free_disk_mb = 1 << 40, None).await;
    let r = app.post_job(&job(50, 1)).await;
    assert_eq!(r.headers()["retry-after"], "60");
    let p = assert_problem(r, 507, "insufficient-storage").await;
    let detail = p["detail"].as_str().unwrap();
    assert!(detail.contains("below min_free_disk_mb"), "{detail}");
    // The OGC execute too; nothing was stored.
    let r = app
        .client
        .post(app.url("/processes/deposition/execution"))
        .json(&json!({"inputs": job(50, 1)}))
        .send()
        .await
        .unwrap();
    assert!(r.headers().contains_key("retry-after"));
    assert_problem(r, 507, "insufficient-storage").await;
    // A study, either way it is submitted, before any of its jobs is stored.
    let study = json!({"base": job(50, 1), "vary": [{"field": "/particles", "values": [50, 60]}]});
    let r = app.post_json("/studies", &study).await;
    assert!(r.headers().contains_key("retry-after"));
    let p = assert_problem(r, 507, "insufficient-storage").await;
    assert!(p["detail"].as_str().unwrap().contains("below min_free_disk_mb"), "{p}");
    let r = app.post_json("/processes/study/execution", &json!({"inputs": study})).await;
    assert_problem(r, 507, "insufficient-storage").await;
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 0, "{listed}");
    let p = assert_problem(app.get("/ready").await, 503, "not-ready").await;
    assert!(p["detail"].as_str().unwrap().contains("free disk"), "{p}");
    app.shutdown().await;

    // A floor the volume clears: the same job runs.
    let app = spawn_app_with(|s| s.min_free_disk_mb = 1, None).await;
    assert_eq!(app.get("/ready").await.status(), 200);
    let id = app.submit(&job(50, 1)).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn freeing_space_lets_the_queued_and_the_next_job_run() {
    // The floor sits 2 GB below the free space now; a 4 GB ballast takes the volume 2 GB
    // under it. Other processes writing to the same disk move it by far less than 2 GB
    // during the test.
    const BALLAST: u64 = 4_000_000_000;
    let tmp = tempfile::tempdir().unwrap();
    let free = free_bytes(tmp.path());
    assert!(free > 2 * BALLAST, "the test needs {} GB free", 2 * BALLAST / 1_000_000_000);
    let floor_mb = (free - BALLAST / 2) / 1_000_000;
    let dir = tmp.path().join("data");
    let app = spawn_app_with(
        |s| {
            s.min_free_disk_mb = floor_mb;
            s.data_dir = dir.clone();
        },
        None,
    )
    .await;
    // One job runs (the only worker), one waits behind it.
    let running = app.submit(&long_job(600_000, 3)).await;
    app.wait_for(&running, "running", |d| d["placed"].as_u64() > Some(0)).await;
    let queued = app.submit(&job(50, 4)).await;

    let ballast = Ballast::new(tmp.path().join("ballast"), BALLAST);
    let p = assert_problem(app.post_job(&job(50, 5)).await, 507, "insufficient-storage").await;
    assert!(p["detail"].as_str().unwrap().contains("min_free_disk_mb"), "{p}");
    assert_problem(app.get("/ready").await, 503, "not-ready").await;
    // The worker is freed; the queued job stays queued while the disk is short.
    let r = app.client.delete(app.url(&format!("/jobs/{running}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(2500) {
        assert_eq!(app.status(&queued).await["status"], "accepted");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    drop(ballast);
    assert_eq!(app.wait_finished(&queued).await["status"], "successful");
    let next = app.submit(&job(50, 5)).await;
    assert_eq!(app.wait_finished(&next).await["status"], "successful");
    assert_eq!(app.get("/ready").await.status(), 200);
    app.shutdown().await;
}

/// A tmpfs of `mb` MB mounted at a fresh directory, unmounted on drop; `None` (the test is
/// skipped, loudly) where mounting is not permitted.
struct SmallVolume(tempfile::TempDir);

impl SmallVolume {
    fn mount(mb: u64) -> Option<Self> {
        let dir = tempfile::tempdir().unwrap();
        let out = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={mb}m"), "tmpfs"])
            .arg(dir.path())
            .output();
        match out {
            Ok(o) if o.status.success() => Some(SmallVolume(dir)),
            other => {
                eprintln!("SKIPPED: cannot mount a small tmpfs (needs root): {other:?}");
                None
            }
        }
    }
}

impl Drop for SmallVolume {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg("-l").arg(self.0.path()).status();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_disk_that_fills_during_a_run_fails_that_job_alone_and_leaves_no_partial_files() {
    let Some(vol) = SmallVolume::mount(256) else { return };
    let dir = vol.0.path().to_path_buf();
    let app = spawn_app_with(
        |s| {
            s.min_free_disk_mb = 0;
            s.data_dir = dir.clone();
        },
        None,
    )
    .await;
    let id = app.submit(&long_job(300_000, 8)).await;
    app.wait_for(&id, "running", |d| d["placed"].as_u64() > Some(0)).await;
    // Fill the volume while the job deposits, leaving it 1 MB (the store's writes).
    let left = free_bytes(&dir).saturating_sub(1_000_000);
    let ballast = Ballast::new(dir.join("ballast"), left);
    let doc = app.wait_finished(&id).await;
    assert_eq!(doc["status"], "failed", "{doc}");
    let msg = doc["message"].as_str().unwrap();
    assert!(msg.contains("could not write the results") && msg.contains("os error 28"), "{msg}");
    assert_no_partials(&dir);
    assert!(!dir.join("jobs").join(&id).exists());
    // The store is intact: once space is freed, the next job runs.
    drop(ballast);
    let next = app.submit(&job(50, 9)).await;
    assert_eq!(app.wait_finished(&next).await["status"], "successful");
    assert_eq!(app.status(&id).await["status"], "failed");
    app.shutdown().await;
}
