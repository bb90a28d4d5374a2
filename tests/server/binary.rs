//! The built binary, started as a user would: `powderbed serve --bind 127.0.0.1:0 ...`.

use crate::support::Service;
use crate::support::server_process::ServerProcess;
use crate::support::{assert_no_partials, cli_run, job, reference_run};
use std::path::Path;
use std::time::Duration;

/// The binary on its own (SQLite in `data_dir`), with more environment variables.
fn start_with(data_dir: &Path, env: &[(&str, &str)]) -> ServerProcess {
    ServerProcess::start("the server", data_dir, &[], env)
}

fn start(data_dir: &Path) -> ServerProcess {
    start_with(data_dir, &[])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn binary_runs_a_job_and_stops_on_sigterm() {
    let dir = tempfile::tempdir().unwrap();
    let mut server = start(dir.path());
    assert_eq!(server.get_json("/health").await["status"], "ok");
    assert_eq!(server.get_json("/ready").await["status"], "ready");
    let id = server.submit(&job(1000, 11)).await;
    let doc = server.wait_status(&id, "successful").await;
    assert_eq!(doc["placed"], 1000);
    let exit = server.terminate(Duration::from_secs(15));
    assert!(exit.success(), "exit status {exit:?}");
    assert!(dir.path().join("powderbed.sqlite3").is_file());
    assert!(dir.path().join("jobs").join(&id).join("packing.csv").is_file());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_mid_job_then_restart_ends_with_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    // A million spheres in a 1 mm square bed: about 4 s of work, so that the kill lands
    // mid-job (200,000 spheres in 200 um used to finish before the kill now and then).
    let n = 1_000_000;
    let spec = serde_json::json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
        "box": {"x_um": 1000, "y_um": 1000}, "particles": n, "seed": 1});
    let (big, queued, done);
    {
        let mut server = start(dir.path());
        done = server.submit(&job(500, 2)).await;
        server.wait_status(&done, "successful").await;
        big = server.submit(&spec).await;
        queued = server.submit(&job(300, 3)).await;
        // Kill it while the big job runs (as soon as it has placed something).
        let seen = server
            .wait_for(&big, "running", |d| {
                d["status"] == "running" && d["placed"].as_u64().unwrap_or(0) > 0
                    || crate::support::has_ended(d)
            })
            .await;
        server.kill(); // SIGKILL
        assert_eq!(seen["status"], "running", "the job ended before the kill: {seen}");
        assert!(seen["placed"].as_u64().unwrap() < n / 2, "the kill came late: {seen}");
    }
    let server = start(dir.path());
    // The restart found the job the kill interrupted, and only it, and queued it again.
    let recovered = server.events("recovered jobs");
    assert_eq!(recovered.len(), 1, "{:?}", server.log());
    assert_eq!(recovered[0]["fields"]["requeued"], 1, "{recovered:?}");
    // Every accepted job is still there; the finished one still serves its results.
    let d = server.get_json(&format!("/jobs/{done}")).await;
    assert_eq!(d["status"], "successful");
    assert_eq!(server.get(&format!("/jobs/{done}/results/packing")).await.status(), 200);
    let doc = server.wait_status(&big, "successful").await;
    assert_eq!(doc["placed"], n);
    let doc = server.wait_status(&queued, "successful").await;
    assert_eq!(doc["placed"], 300);
    // Same bytes as an uninterrupted run.
    let csv = server.get(&format!("/jobs/{big}/results/packing")).await.bytes().await.unwrap();
    let reference = tokio::task::spawn_blocking(move || reference_run(&spec, 1)).await.unwrap();
    let expected = std::fs::read(reference.path().join("packing.csv")).unwrap();
    assert_eq!(csv.len(), expected.len());
    assert!(csv == expected, "restarted job's CSV differs from an uninterrupted run");
    assert_no_partials(dir.path());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn served_files_equal_what_powderbed_run_writes() {
    let dir = tempfile::tempdir().unwrap();
    let spec = job(5000, 21);
    let run = spec.clone();
    let cli = tokio::task::spawn_blocking(move || cli_run(&run)).await.unwrap();
    let server = start(dir.path());
    let id = server.submit(&spec).await;
    server.wait_status(&id, "successful").await;
    server.assert_serves_run(&id, &cli.path().join("out")).await;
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
        let mut server = start(dir.path());
        if attempt == 1 {
            id = server.submit(&long).await;
        }
        let seen = server
            .wait_for(&id, "running", |d| {
                d["status"] == "running" && d["placed"].as_u64().unwrap_or(0) > 0
            })
            .await;
        assert_eq!(seen["attempts"], attempt, "{seen}");
        server.kill();
    }
    let server = start(dir.path());
    let doc = server.get_json(&format!("/jobs/{id}")).await;
    assert_eq!(doc["status"], "failed", "{doc}");
    let msg = doc["message"].as_str().unwrap();
    assert!(msg.contains("ended 3 times") && msg.contains("max_attempts = 3"), "{msg}");
    // It stays failed, and the server runs other jobs.
    let other = server.submit(&job(400, 1)).await;
    server.wait_status(&other, "successful").await;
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

/// Text logs into a pipe (or a file) carry no terminal colour codes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn text_logs_into_a_pipe_have_no_colour_codes() {
    let dir = tempfile::tempdir().unwrap();
    let server = start_with(dir.path(), &[("POWDERBED_LOG_FORMAT", "text")]);
    let id = server.submit(&job(200, 3)).await;
    server.wait_status(&id, "successful").await;
    let log = server.log();
    assert!(log.iter().any(|l| l.contains("job accepted")), "{log:#?}");
    assert!(log.iter().any(|l| l.contains("INFO")), "not the text format: {log:#?}");
    let coloured: Vec<&String> = log.iter().filter(|l| l.contains('\u{1b}')).collect();
    assert!(coloured.is_empty(), "escape codes in a piped log: {coloured:#?}");
}

/// `powderbed health` with `env` (no settings file); its exit status, stdout and stderr.
fn health(env: &[(&str, &str)]) -> (std::process::ExitStatus, String, String) {
    let t = std::time::Instant::now();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_powderbed"))
        .arg("health")
        .env("POWDERBED_CONFIG", "")
        .envs(env.iter().copied())
        .output()
        .unwrap();
    assert!(t.elapsed() < Duration::from_secs(5), "powderbed health took {:?}", t.elapsed());
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status, text(&out.stdout), text(&out.stderr))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn powderbed_health_probes_the_bound_port_and_fails_on_a_closed_one() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(dir.path());
    let port = server.port();
    assert_ne!(port, 8080, "a non-default port");
    let bind = format!("127.0.0.1:{port}");
    let (status, out, err) =
        tokio::task::spawn_blocking(move || health(&[("POWDERBED_BIND", bind.as_str())]))
            .await
            .unwrap();
    assert_eq!(status.code(), Some(0), "{out} {err}");
    assert!(out.contains(&format!("ok: http://127.0.0.1:{port}/health")), "{out}");
    // A wildcard bind (the image's 0.0.0.0) is probed on loopback.
    let bind = format!("0.0.0.0:{port}");
    let (status, _, err) =
        tokio::task::spawn_blocking(move || health(&[("POWDERBED_BIND", bind.as_str())]))
            .await
            .unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    // A port nothing listens on: exit 1, why on stderr.
    let closed = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap();
    let bind = closed.to_string();
    let (status, out, err) =
        tokio::task::spawn_blocking(move || health(&[("POWDERBED_BIND", bind.as_str())]))
            .await
            .unwrap();
    assert_eq!(status.code(), Some(1), "{out}");
    assert!(err.contains("unhealthy") && err.contains(&closed.to_string()), "{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serve_reads_the_settings_file_that_powderbed_config_names() {
    // The stand-in for /etc/powderbed/powderbed.toml (tests cannot write /etc): the file
    // says 3 workers, where the default is one per core and the test support says 1.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("powderbed.toml");
    std::fs::write(&file, "workers = 3\n").unwrap();
    let file_s = file.to_str().unwrap();
    let mut cmd = ServerProcess::command(&[], dir.path(), &[], &[("POWDERBED_CONFIG", file_s)]);
    cmd.env_remove("POWDERBED_WORKERS");
    let server = ServerProcess::spawn("the configured server", cmd);
    assert_eq!(server.get_json("/ready").await["workers"], 3);
    let read = server.events(&format!("settings read from {file_s}"));
    assert_eq!(read.len(), 1, "{:?}", server.log());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_burst_of_503s_is_logged_at_warn_a_line_a_second_with_counts_that_add_up() {
    let dir = tempfile::tempdir().unwrap();
    let server = start_with(dir.path(), &[("POWDERBED_MAX_QUEUED", "2")]);
    // The one worker is busy for the whole burst; two jobs wait; the rest are shed.
    let long = serde_json::json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
        "box": {"x_um": 3000, "y_um": 3000}, "particles": 5_000_000, "seed": 1});
    let running = server.submit(&long).await;
    server.wait_status(&running, "running").await;
    let t = std::time::Instant::now();
    let answers =
        futures_util::future::join_all(
            (0..200).map(|i| {
                let (client, url) = (server.client.clone(), server.url("/jobs"));
                async move {
                    client.post(url).json(&job(100, i)).send().await.unwrap().status().as_u16()
                }
            }),
        )
        .await;
    let burst_s = t.elapsed().as_secs_f64();
    let shed = answers.iter().filter(|s| **s == 503).count() as u64;
    assert_eq!(answers.iter().filter(|s| **s == 201).count(), 2, "{answers:?}");
    assert_eq!(shed, 198, "{answers:?}");
    // The last count comes at most a second after the burst.
    let lines = crate::support::poll_until(
        || async {
            let lines = server.events("queue full: jobs refused with 503");
            let sum: u64 = lines.iter().map(|l| l["fields"]["refused"].as_u64().unwrap()).sum();
            serde_json::json!({"sum": sum, "lines": lines})
        },
        Duration::from_millis(100),
        |v| v["sum"] == shed,
        |v| format!("the WARN lines count {} of {shed} 503s", v["sum"]),
    )
    .await;
    let lines = lines["lines"].as_array().unwrap().clone();
    assert!(lines.iter().all(|l| l["level"] == "WARN"), "{lines:?}");
    // One line to start the burst, then at most one a second.
    let most = 2 + burst_s.ceil() as usize;
    assert!(lines.len() <= most, "{} lines for a {burst_s:.1} s burst: {lines:?}", lines.len());
    eprintln!("{shed} 503s in {burst_s:.2} s, logged in {} WARN line(s)", lines.len());
    let errors: Vec<String> =
        server.log().into_iter().filter(|l| l.contains("\"level\":\"ERROR\"")).collect();
    assert!(errors.is_empty(), "the 503s were logged at ERROR: {errors:?}");
}
