//! Test helpers: start the service in-process on port 0 with a temporary data directory,
//! talk to it, read its event streams, check bodies against `openapi.yaml`.

#![allow(dead_code)] // each module uses a different subset

pub mod browser;
pub mod postgres;
pub mod replica;
pub mod runners;
pub mod schema;
pub mod server_process;
pub mod service;
pub mod sse;
pub mod test_rng;

pub use service::Service;

use powderbed::server::{Application, Runner, Settings};
use reqwest::{Client, Response};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tokio::sync::oneshot;

/// Upper bound for anything a test waits for (a loaded 2-core machine is slow).
pub const PATIENCE: Duration = Duration::from_secs(60);

/// Set (to `1`) by `.ci/run`: a test whose fixture (PostgreSQL, Chromium) is missing fails
/// instead of passing with a SKIPPED line.
pub const REQUIRE_FIXTURES: &str = "POWDERBED_REQUIRE_FIXTURES";

/// A test's fixture is missing: with [`REQUIRE_FIXTURES`]`=1`, panics (the test fails) with
/// `skipped`, the line saying what to install; otherwise writes it straight to the process's
/// stderr (`eprintln!` would be captured by the harness and shown only for failing tests)
/// and the caller skips the test.
pub fn missing_fixture(skipped: &str) {
    if std::env::var(REQUIRE_FIXTURES).is_ok_and(|v| v == "1") {
        panic!("{skipped}; {REQUIRE_FIXTURES}=1 forbids skipping");
    }
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "\n{skipped}");
}

/// The built `powderbed` binary: the path Cargo gives a test; an example, which Cargo gives
/// none, runs the binary of its own profile (`target/release/examples/NAME` runs
/// `target/release/powderbed`) and panics, saying how to build it, if there is none.
pub fn powderbed_exe() -> PathBuf {
    if let Some(bin) = option_env!("CARGO_BIN_EXE_powderbed") {
        return PathBuf::from(bin);
    }
    let exe = std::env::current_exe().expect("the running executable's path");
    let bin = exe.parent().and_then(Path::parent).map(|profile| profile.join("powderbed"));
    match bin {
        Some(bin) if bin.is_file() => bin,
        _ => panic!(
            "no powderbed binary beside {}: build it first (`cargo build --release`)",
            exe.display()
        ),
    }
}

/// A loopback port free a moment ago (a server bound to it later may still lose a race).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Whether a job's status document says it has ended, whichever way.
pub fn has_ended(doc: &Value) -> bool {
    matches!(doc["status"].as_str(), Some("successful" | "failed" | "dismissed"))
}

/// Fetches a job's status document with `fetch`, every `every`, until `done` holds, and
/// returns it; panics with `why(last document)` after [`PATIENCE`]. Both ways of running a
/// service in the tests (in this process, and as a child process) poll through it.
pub async fn poll_until<F, Fut>(
    mut fetch: F,
    every: Duration,
    done: impl Fn(&Value) -> bool,
    why: impl Fn(&Value) -> String,
) -> Value
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Value>,
{
    let t = Instant::now();
    loop {
        let doc = fetch().await;
        if done(&doc) {
            return doc;
        }
        assert!(t.elapsed() < PATIENCE, "{}", why(&doc));
        tokio::time::sleep(every).await;
    }
}

/// A monodisperse job of `n` spheres with `seed`: 10 um spheres in a 200 x 200 um box.
pub fn job(n: u64, seed: u64) -> Value {
    json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
           "box": {"x_um": 200, "y_um": 200}, "particles": n, "seed": seed})
}

/// A service running in this process.
pub struct TestApp {
    pub base: String,
    pub client: Client,
    pub data_dir: PathBuf,
    _tmp: Option<tempfile::TempDir>,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<Result<(), String>>>,
}

/// Settings for a test: port 0, one worker, short deadline, in `dir`.
pub fn test_settings(dir: &Path) -> Settings {
    let mut s = Settings::defaults();
    s.bind = "127.0.0.1:0".parse().unwrap();
    s.data_dir = dir.to_path_buf();
    s.workers = 1;
    s.shutdown_deadline_s = 3;
    // The default floor (1 GB) would refuse every job on a small CI disk.
    s.min_free_disk_mb = 16;
    // Child processes run the built binary, not this test harness.
    s.worker_exe = powderbed_exe();
    s
}

/// Starts the service with the real engine and default test settings.
pub async fn spawn_app() -> TestApp {
    spawn_app_with(|_| {}, None).await
}

/// Starts the service with settings adjusted by `f` and, if given, `runner` as engine.
pub async fn spawn_app_with(f: impl FnOnce(&mut Settings), runner: Option<Runner>) -> TestApp {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = test_settings(tmp.path());
    f(&mut s);
    let mut app = spawn_in(s, runner).await;
    app._tmp = Some(tmp);
    app
}

/// Starts the service with the real engine over `store`.
pub async fn spawn_with_store(
    settings: Settings,
    store: std::sync::Arc<dyn powderbed::server::store::JobStore>,
) -> TestApp {
    let app =
        Application::build_with(settings, None, Some(store)).await.expect("the service builds");
    start(app)
}

/// Starts the service with exactly `settings`.
pub async fn spawn_in(settings: Settings, runner: Option<Runner>) -> TestApp {
    let data_dir = settings.data_dir.clone();
    let app = match runner {
        Some(r) => Application::build_with_runner(settings, r).await,
        None => Application::build(settings).await,
    }
    .expect("the service builds");
    let mut t = start(app);
    t.data_dir = data_dir;
    t
}

fn start(app: Application) -> TestApp {
    let data_dir = PathBuf::new();
    let base = format!("http://{}", app.local_addr());
    let (tx, rx) = oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        app.run_until(async move {
            let _ = rx.await;
        })
        .await
        .map_err(|e| e.to_string())
    });
    TestApp {
        base,
        client: Client::builder().no_proxy().build().unwrap(),
        data_dir,
        _tmp: None,
        stop: Some(tx),
        task: Some(task),
    }
}

impl Service for TestApp {
    fn base(&self) -> &str {
        &self.base
    }
    fn client(&self) -> &Client {
        &self.client
    }
    fn name(&self) -> &str {
        "the in-process service"
    }
}

impl TestApp {
    /// Stops the service (as on SIGTERM) and waits for it.
    pub async fn shutdown(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.task.take() {
            t.await.unwrap().unwrap();
        }
    }
}

/// Runs the real `powderbed run JOB.json --out DIR` on `job` and returns DIR.
pub fn cli_run(job: &Value) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("job.json");
    std::fs::write(&file, serde_json::to_vec(job).unwrap()).unwrap();
    let out = dir.path().join("out");
    let status = std::process::Command::new(powderbed_exe())
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "powderbed run: {status:?}");
    dir
}

/// The partial results directories of job `id` under `data_dir` (`jobs/{id}.partial-*`).
pub fn partials(data_dir: &Path, id: &str) -> Vec<String> {
    let Ok(dir) = std::fs::read_dir(data_dir.join("jobs")) else { return Vec::new() };
    dir.map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(&format!("{id}.partial")))
        .collect()
}

/// No job under `data_dir` has a partial results directory left (`jobs/*.partial-*`).
pub fn assert_no_partials(data_dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(data_dir.join("jobs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".partial"))
        .collect();
    assert!(left.is_empty(), "partial directories left: {left:?}");
}

/// A problem document: checks the media type, the status member and the schema.
pub async fn assert_problem(r: Response, status: u16, type_suffix: &str) -> Value {
    assert_eq!(r.status().as_u16(), status);
    let ct = r.headers()["content-type"].to_str().unwrap().to_string();
    assert_eq!(ct, "application/problem+json");
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["status"], status);
    let ty = doc["type"].as_str().unwrap();
    assert!(ty.ends_with(type_suffix), "type {ty} should end with {type_suffix}");
    assert!(doc["title"].is_string() && doc["detail"].is_string());
    schema::assert_valid("Problem", &doc);
    doc
}

/// The files `powderbed run` writes for `job` with `seed`: runs the library in-process and
/// writes its run directory into a fresh temporary directory.
pub fn reference_run(job: &Value, seed: u64) -> tempfile::TempDir {
    let bytes = serde_json::to_vec(job).unwrap();
    let spec =
        powderbed::jobspec::JobSpec::from_json(&bytes, &powderbed::jobspec::Limits::default())
            .unwrap();
    let out = powderbed::job::run_job(&spec, seed, None, &mut powderbed::engine::NoObserver)
        .expect("reference run");
    let dir = tempfile::tempdir().unwrap();
    powderbed::export::write_run_dir(
        dir.path(),
        &out.job,
        &out.packing,
        &out.analysis,
        &out.summary,
        out.layers.as_deref(),
    )
    .unwrap();
    dir
}
