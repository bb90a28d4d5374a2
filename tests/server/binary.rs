//! The built binary, started as a user would: `powderbed serve --bind 127.0.0.1:0 ...`.

use crate::support::{PATIENCE, job, reference_run};
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A running `powderbed serve` child process.
struct Server {
    child: Child,
    base: String,
    client: reqwest::Client,
}

impl Server {
    /// Starts the binary on a free port; reads the address from its log.
    fn start(data_dir: &Path) -> Server {
        Self::start_with(data_dir, &[])
    }

    /// [`Server::start`] with more environment variables.
    fn start_with(data_dir: &Path, env: &[(&str, &str)]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_powderbed"))
            .args(["serve", "--bind", "127.0.0.1:0", "--data-dir"])
            .arg(data_dir)
            .envs(env.iter().copied())
            .env("POWDERBED_WORKERS", "1")
            .env("POWDERBED_SHUTDOWN_DEADLINE_S", "5")
            .env("POWDERBED_LOG_FORMAT", "json")
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the binary starts");
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = mpsc::channel();
        let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
        let lines = log.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("listening on http://").nth(1) {
                    let addr: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == ':')
                        .collect();
                    let _ = tx.send(addr);
                }
                lines.lock().unwrap().push(line);
            }
        });
        let addr = rx.recv_timeout(PATIENCE).unwrap_or_else(|e| {
            panic!(
                "the server did not log its address ({e}); its log:\n{}",
                log.lock().unwrap().join("\n")
            )
        });
        Server {
            child,
            base: format!("http://{addr}"),
            client: reqwest::Client::builder().no_proxy().build().unwrap(),
        }
    }

    async fn get_json(&self, path: &str) -> Value {
        let r = self.client.get(format!("{}{path}", self.base)).send().await.unwrap();
        assert_eq!(r.status(), 200, "GET {path}");
        r.json().await.unwrap()
    }

    async fn submit(&self, job: &Value) -> String {
        let r = self.client.post(format!("{}/jobs", self.base)).json(job).send().await.unwrap();
        assert_eq!(r.status(), 201);
        let doc: Value = r.json().await.unwrap();
        doc["jobID"].as_str().unwrap().to_string()
    }

    async fn wait_for(&self, id: &str, done: impl Fn(&Value) -> bool) -> Value {
        let t = Instant::now();
        loop {
            let doc = self.get_json(&format!("/jobs/{id}")).await;
            if done(&doc) {
                return doc;
            }
            assert!(t.elapsed() < PATIENCE, "job {id}: {doc}");
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// Waits for the process to exit by itself.
    fn wait_exit(&mut self, within: Duration) -> std::process::ExitStatus {
        let t = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            assert!(t.elapsed() < within, "the server did not exit within {within:?}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn binary_runs_a_job_and_stops_on_sigterm() {
    let dir = tempfile::tempdir().unwrap();
    let mut server = Server::start(dir.path());
    assert_eq!(server.get_json("/health").await["status"], "ok");
    assert_eq!(server.get_json("/ready").await["status"], "ready");
    let id = server.submit(&job(1000, 11)).await;
    let doc = server.wait_for(&id, |d| d["status"] == "successful").await;
    assert_eq!(doc["placed"], 1000);
    let status = Command::new("kill").args(["-TERM", &server.child.id().to_string()]).status();
    assert!(status.unwrap().success());
    let exit = server.wait_exit(Duration::from_secs(15));
    assert!(exit.success(), "exit status {exit:?}");
    assert!(dir.path().join("powderbed.sqlite3").is_file());
    assert!(dir.path().join("jobs").join(&id).join("packing.csv").is_file());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_mid_job_then_restart_ends_with_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let spec = job(200_000, 1);
    let (big, queued, done);
    {
        let mut server = Server::start(dir.path());
        done = server.submit(&job(500, 2)).await;
        server.wait_for(&done, |d| d["status"] == "successful").await;
        big = server.submit(&spec).await;
        queued = server.submit(&job(300, 3)).await;
        // Kill it while the big job runs (as soon as it has placed something).
        let seen = server
            .wait_for(&big, |d| {
                d["status"] != "accepted" && d["placed"].as_u64().unwrap_or(0) > 0
                    || d["status"] == "successful"
            })
            .await;
        server.child.kill().unwrap(); // SIGKILL
        server.child.wait().unwrap();
        if seen["status"] == "successful" {
            eprintln!("note: the 200k-sphere job finished before the kill; restart still checked");
        }
    }
    let server = Server::start(dir.path());
    // Every accepted job is still there; the finished one still serves its results.
    let d = server.get_json(&format!("/jobs/{done}")).await;
    assert_eq!(d["status"], "successful");
    let r = server.client.get(format!("{}/jobs/{done}/results/packing", server.base)).send().await;
    assert_eq!(r.unwrap().status(), 200);
    let doc = server.wait_for(&big, |d| d["status"] == "successful").await;
    assert_eq!(doc["placed"], 200_000);
    let doc = server.wait_for(&queued, |d| d["status"] == "successful").await;
    assert_eq!(doc["placed"], 300);
    // Same bytes as an uninterrupted run.
    let csv = server
        .client
        .get(format!("{}/jobs/{big}/results/packing", server.base))
        .send()
        .await
        .unwrap()
        .bytes()
        .await
        .unwrap();
    let reference = tokio::task::spawn_blocking(move || reference_run(&spec, 1)).await.unwrap();
    let expected = std::fs::read(reference.path().join("packing.csv")).unwrap();
    assert_eq!(csv.len(), expected.len());
    assert!(csv == expected, "restarted job's CSV differs from an uninterrupted run");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path().join("jobs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn served_files_equal_what_powderbed_run_writes() {
    let dir = tempfile::tempdir().unwrap();
    let spec = job(5000, 21);
    let job_file = dir.path().join("job.json");
    std::fs::write(&job_file, serde_json::to_vec(&spec).unwrap()).unwrap();
    let out = dir.path().join("cli-out");
    let status = Command::new(env!("CARGO_BIN_EXE_powderbed"))
        .arg("run")
        .arg(&job_file)
        .arg("--out")
        .arg(&out)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "powderbed run: {status:?}");

    let server = Server::start(&dir.path().join("data"));
    let id = server.submit(&spec).await;
    server.wait_for(&id, |d| d["status"] == "successful").await;
    for (path, file) in [
        ("packing", "packing.csv"),
        ("porosity", "porosity.json"),
        ("porosity?f=csv&axis=z", "porosity_z.csv"),
        ("porosity?f=csv&axis=x", "porosity_x.csv"),
    ] {
        let url = format!("{}/jobs/{id}/results/{path}", server.base);
        let served = server.client.get(url).send().await.unwrap().bytes().await.unwrap();
        let written = std::fs::read(out.join(file)).unwrap();
        assert!(served == written, "{path} differs from `powderbed run`'s {file}");
    }
    // The summary differs only in the timing fields.
    let mut served = server.get_json(&format!("/jobs/{id}/results")).await["summary"].clone();
    let mut written: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for v in [&mut served, &mut written] {
        v.as_object_mut().unwrap().remove("elapsed_s");
        v.as_object_mut().unwrap().remove("spheres_per_s");
        v.as_object_mut().unwrap().remove("timings_s");
    }
    assert_eq!(served, written);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_whose_process_keeps_dying_fails_after_max_attempts_and_the_server_serves() {
    // The service is killed (SIGKILL: as by the out-of-memory killer or a power cut) while
    // the job runs, max_attempts = 3 times; at the next start the job is failed, not rerun.
    let dir = tempfile::tempdir().unwrap();
    let long = serde_json::json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
        "box": {"x_um": 3000, "y_um": 3000}, "particles": 5_000_000, "seed": 9});
    let mut id = String::new();
    for attempt in 1..=3 {
        let mut server = Server::start(dir.path());
        if attempt == 1 {
            id = server.submit(&long).await;
        }
        let seen = server
            .wait_for(&id, |d| d["status"] == "running" && d["placed"].as_u64().unwrap_or(0) > 0)
            .await;
        assert_eq!(seen["attempts"], attempt, "{seen}");
        server.child.kill().unwrap();
        server.child.wait().unwrap();
    }
    let server = Server::start(dir.path());
    let doc = server.get_json(&format!("/jobs/{id}")).await;
    assert_eq!(doc["status"], "failed", "{doc}");
    let msg = doc["message"].as_str().unwrap();
    assert!(msg.contains("ended 3 times") && msg.contains("max_attempts = 3"), "{msg}");
    // It stays failed, and the server runs other jobs.
    let other = server.submit(&job(400, 1)).await;
    server.wait_for(&other, |d| d["status"] == "successful").await;
    assert_eq!(server.get_json(&format!("/jobs/{id}")).await["status"], "failed");
    assert_eq!(server.get_json("/ready").await["status"], "ready");
    // No job process outlived the servers that were killed: every `job-worker` alive has a
    // parent that is a server (this test process, or a `powderbed serve`).
    let cmdline = |pid: &str| {
        std::fs::read(format!("/proc/{pid}/cmdline"))
            .map(|c| String::from_utf8_lossy(&c).replace('\0', " "))
            .unwrap_or_default()
    };
    let me = std::process::id().to_string();
    let orphans: Vec<String> = std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|pid| pid.bytes().all(|b| b.is_ascii_digit()))
        .filter(|pid| cmdline(pid).contains(" job-worker"))
        .filter_map(|pid| {
            let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
            let ppid = status
                .lines()
                .find(|l| l.starts_with("PPid:"))?
                .split_whitespace()
                .nth(1)?
                .to_string();
            (ppid != me && !cmdline(&ppid).contains(" serve "))
                .then(|| format!("{pid} (parent {ppid})"))
        })
        .collect();
    assert!(orphans.is_empty(), "job processes outlived their service: {orphans:?}");
}
