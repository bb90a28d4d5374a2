//! The built binary started under an address-space limit it inherits, as an operator's
//! `ulimit -v`, systemd `LimitAS=` or a container runtime would set it: here `prlimit
//! --as=BYTES` (util-linux). Every job used to fail with `could not limit the job's memory:
//! Operation not permitted`, its process asking for more than the inherited hard limit.

use crate::support::Service;
use crate::support::job;
use crate::support::server_process::ServerProcess;
use serde_json::json;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The inherited limit: 3 GB, well above what the service itself maps (its peak virtual
/// size, `VmPeak`, is 496 MB on 2 cores with one worker: threads' stacks and glibc's 64 MB
/// arenas) and far below the 20 GB of job memory the tests configure.
const INHERITED: u64 = 3_000_000_000;
/// `settings::ADDRESS_SPACE_HEADROOM_BYTES`: a job's process maps this beyond its job.
const HEADROOM: u64 = 512 << 20;

fn prlimit(bytes: u64) -> Vec<String> {
    vec!["prlimit".into(), format!("--as={bytes}"), "--".into()]
}

/// The binary under `prlimit --as=INHERITED`, configured for 20 GB jobs, with `env`.
fn start_limited(dir: &Path, env: &[(&str, &str)]) -> ServerProcess {
    let under = prlimit(INHERITED);
    let under: Vec<&str> = under.iter().map(String::as_str).collect();
    let mut env = env.to_vec();
    env.push(("POWDERBED_MAX_JOB_MEMORY_MB", "20000"));
    ServerProcess::spawn("the limited server", ServerProcess::command(&under, dir, &[], &env))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn under_an_inherited_limit_jobs_run_and_a_larger_one_is_refused_naming_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let server = start_limited(dir.path(), &[]);
    // /ready says what was lowered, and why.
    let ready = server.get_json("/ready").await;
    let limits = &ready["limits"];
    assert_eq!(limits["inherited_address_space_bytes"], INHERITED, "{ready}");
    assert_eq!(limits["lowered_by_inherited_limit"], true, "{ready}");
    assert_eq!(limits["max_job_memory_bytes"], INHERITED - HEADROOM, "{ready}");
    assert_eq!(limits["job_address_space_bytes"], INHERITED, "{ready}");
    let warned: Vec<String> =
        server.log().into_iter().filter(|l| l.contains("lowered to 2463 MB to fit")).collect();
    assert_eq!(warned.len(), 1, "one line at start-up: {:?}", server.log());
    assert!(warned[0].contains("\"level\":\"WARN\""), "{warned:?}");
    // (a) A normal job ends successful: its process may map the inherited limit, not more.
    let id = server.submit(&job(2000, 7)).await;
    let doc = server.wait_finished(&id).await;
    assert_eq!(doc["status"], "successful", "{doc}");
    assert_eq!(doc["placed"], 2000);
    // (b) A job whose estimate (3.4 GB, 3.2 GB of it for the x profile's bins of a 10 cm
    // strip: little work, so memory is its only problem) fits the 20 GB setting but not the
    // lowered limit is refused before it runs, at its field, saying why.
    let strip = json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
                       "box": {"x_um": 1e5, "y_um": 50}, "particles": 100,
                       "analysis": {"bin_um": 1e-3}});
    let r = server.client.post(server.url("/jobs")).json(&strip).send().await.unwrap();
    assert_eq!(r.status(), 422);
    let p: serde_json::Value = r.json().await.unwrap();
    let errors = p["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0]["pointer"], "/analysis/bin_um", "{errors:?}");
    let detail = errors[0]["detail"].as_str().unwrap();
    assert!(detail.contains("of memory") && detail.contains("the limit is 2.5 GB"), "{detail}");
    assert!(detail.contains("lowered to fit the inherited address-space limit"), "{detail}");
    // The service is whole: the next job runs.
    let next = server.submit(&job(500, 8)).await;
    assert_eq!(server.wait_finished(&next).await["status"], "successful");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn under_an_inherited_limit_a_job_out_of_memory_in_its_process_fails_alone() {
    let dir = tempfile::tempdir().unwrap();
    // Admitted by the estimate, but its process may map only 60 MB: the million spheres'
    // records alone are 48 MB.
    let server = start_limited(dir.path(), &[("POWDERBED_JOB_ADDRESS_SPACE_MB", "60")]);
    assert_eq!(server.get_json("/ready").await["limits"]["job_address_space_bytes"], 60_000_000);
    let big = server
        .submit(&json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
                        "box": {"x_um": 2000, "y_um": 2000}, "particles": 1_000_000, "seed": 3}))
        .await;
    let small = server.submit(&job(2000, 4)).await;
    let done = server.wait_finished(&big).await;
    assert_eq!(done["status"], "failed", "{done}");
    let msg = done["message"].as_str().unwrap();
    assert!(msg.contains("out of memory") && msg.contains("60 MB"), "{msg}");
    assert_eq!(server.wait_finished(&small).await["status"], "successful");
}

#[test]
fn an_inherited_limit_below_the_least_job_stops_the_start_with_what_to_raise_it_to() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new("prlimit")
        .arg("--as=400000000")
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_powderbed"))
        .args(["serve", "--bind", "127.0.0.1:0", "--data-dir"])
        .arg(dir.path())
        .env("POWDERBED_CONFIG", "")
        .env("POWDERBED_WORKERS", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("the service started under a 400 MB address-space limit");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(!status.success(), "{status:?}: {err}");
    assert!(err.contains("inherited address-space limit of 400 MB"), "{err}");
    assert!(err.contains("admits no job"), "{err}");
}
