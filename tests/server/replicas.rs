//! Several replicas (separate processes of the built binary) on one PostgreSQL job queue and
//! one shared data directory. Each test starts its own throwaway PostgreSQL cluster
//! (`support::postgres`) and prints `SKIPPED: ...` if the Debian package is not installed
//! (fails instead under `POWDERBED_REQUIRE_FIXTURES=1`).
//! Replicas run one worker each with a 2 s lease.

use crate::support::Service;
use crate::support::postgres::TestPostgres;
use crate::support::replica::Replica;
use crate::support::sse::Reader;
use crate::support::{PATIENCE, assert_no_partials, cli_run, job, partials};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// A job of `n` spheres in a 1 mm square bed: seconds of work, so a kill lands mid-job.
fn long_job(n: u64, seed: u64) -> Value {
    json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
           "box": {"x_um": 1000, "y_um": 1000}, "particles": n, "seed": seed})
}

/// The job's row: status, replica, attempts, placed.
fn row(pg: &TestPostgres, id: &str) -> (String, String, u32, u64) {
    let out = pg.query(&format!(
        "SELECT status, COALESCE(replica, ''), attempts, placed FROM jobs WHERE id = '{id}'"
    ));
    let f: Vec<&str> = out.split('|').collect();
    assert_eq!(f.len(), 4, "no row for {id}: {out:?}");
    (f[0].to_string(), f[1].to_string(), f[2].parse().unwrap(), f[3].parse().unwrap())
}

/// Waits until the job runs (under attempt `attempt`, if given) and the database shows it
/// has placed spheres: it is mid-job. Returns the replica that runs it.
async fn wait_mid_job(pg: &TestPostgres, id: &str, attempt: Option<u32>) -> String {
    let t = Instant::now();
    loop {
        let (status, replica, attempts, placed) = row(pg, id);
        if status == "running" && placed > 0 && attempt.is_none_or(|a| a == attempts) {
            return replica;
        }
        assert!(
            t.elapsed() < PATIENCE,
            "job {id} never ran: {status} {replica} {attempts} {placed}"
        );
        assert_ne!(status, "successful", "job {id} finished before it could be interrupted");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The sum of a Prometheus counter's samples on a replica.
async fn metric(r: &Replica, name: &str) -> f64 {
    let text = r.get("/metrics").await.text().await.unwrap();
    text.lines()
        .filter(|l| l.starts_with(name) && l[name.len()..].starts_with([' ', '{']))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

/// Each of `ids` was recorded successful exactly once, over the logs of `replicas`.
fn assert_successful_once(replicas: &[&Replica], ids: &[String]) {
    let mut counts = HashMap::<String, usize>::new();
    for r in replicas {
        for e in r.events("job finished") {
            if e["fields"]["status"] == "successful" {
                *counts.entry(e["fields"]["job"].as_str().unwrap().to_string()).or_default() += 1;
            }
        }
    }
    for id in ids {
        assert_eq!(
            counts.get(id),
            Some(&1),
            "job {id} recorded successful {:?} times",
            counts.get(id)
        );
    }
}

/// `powderbed run` for each job, off the runtime's threads.
async fn cli_runs(jobs: Vec<Value>) -> Vec<tempfile::TempDir> {
    tokio::task::spawn_blocking(move || jobs.iter().map(cli_run).collect()).await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_replicas_thirty_jobs_and_a_sigkill_mid_job_every_job_successful_once() {
    let Some(pg) = TestPostgres::start() else { return };
    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    let mut replicas: Vec<Replica> =
        ["r1", "r2", "r3"].iter().map(|n| Replica::start(n, &url, data.path(), &[])).collect();

    // The long job first (its replica's only worker takes it), then 30 small ones
    // round-robin; every replica accepts jobs for all.
    let long = long_job(600_000, 7);
    let long_id = replicas[0].submit(&long).await;
    let small: Vec<Value> = (0..30).map(|i| job(3000, 100 + i)).collect();
    let mut ids = vec![long_id.clone()];
    for (i, j) in small.iter().enumerate() {
        ids.push(replicas[i % 3].submit(j).await);
    }
    // SIGKILL the replica running the long job, mid-job.
    let victim = wait_mid_job(&pg, &long_id, Some(1)).await;
    let v = replicas.iter().position(|r| r.name == victim).unwrap();
    replicas[v].kill();
    let dead = replicas.remove(v);
    eprintln!("killed {victim} mid-job ({:?})", row(&pg, &long_id));

    // Every job ends successful, whichever replica is asked.
    for (k, id) in ids.iter().enumerate() {
        let doc = replicas[k % 2].wait_finished(id).await;
        assert_eq!(doc["status"], "successful", "{doc}");
    }
    // The long job ran twice (the killed attempt counts); the survivors took it over.
    let (_, ran_on, attempts, _) = row(&pg, &long_id);
    assert_eq!(attempts, 2, "the long job's attempts");
    assert_ne!(ran_on, victim);
    let expired: f64 = metric(&replicas[0], "powderbed_leases_expired_total").await
        + metric(&replicas[1], "powderbed_leases_expired_total").await;
    assert!(expired >= 1.0, "no replica counted the expired lease");
    // Each job was recorded successful exactly once, over all replicas' logs.
    assert_successful_once(&[&replicas[0], &replicas[1], &dead], &ids);
    let workers: std::collections::HashSet<String> = ids.iter().map(|id| row(&pg, id).1).collect();
    assert!(workers.len() >= 2, "jobs ran on {workers:?} only");
    // Every replica answers for every job: the list, and the files, byte-identical to
    // `powderbed run`, served by a replica that did not run the job.
    for r in &replicas {
        let listed = r.get_json("/jobs?limit=100").await;
        let listed = listed["jobs"].as_array().unwrap();
        assert_eq!(listed.len(), ids.len());
        assert!(listed.iter().all(|j| j["status"] == "successful"));
    }
    let mut all = vec![long];
    all.extend(small);
    let references = cli_runs(all).await;
    for (id, reference) in ids.iter().zip(&references) {
        let ran_on = row(&pg, id).1;
        let other = replicas.iter().find(|r| r.name != ran_on).unwrap();
        other.assert_serves_run(id, &reference.path().join("out")).await;
    }
    assert_no_partials(data.path());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_an_event_stream_and_an_idempotency_key_across_replicas() {
    let Some(pg) = TestPostgres::start() else { return };
    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    let replicas: Vec<Replica> =
        ["a", "b", "c"].iter().map(|n| Replica::start(n, &url, data.path(), &[])).collect();

    // Idempotency-Key holds across replicas.
    let keyed = job(500, 3);
    let post = |r: &Replica, body: &Value| {
        r.client.post(r.url("/jobs")).header("idempotency-key", "k-1").json(body).send()
    };
    let first = post(&replicas[0], &keyed).await.unwrap();
    assert_eq!(first.status(), 201);
    let first: Value = first.json().await.unwrap();
    let again = post(&replicas[1], &keyed).await.unwrap();
    assert_eq!(again.status(), 201);
    assert_eq!(again.headers()["idempotent-replayed"], "true");
    let again: Value = again.json().await.unwrap();
    assert_eq!(again["jobID"], first["jobID"]);
    let other = post(&replicas[2], &job(500, 4)).await.unwrap();
    assert_eq!(other.status(), 422, "the same key with another body");

    // A long job; its stream on a second replica, its DELETE on the third.
    let id = replicas[0].submit(&long_job(5_000_000, 1)).await;
    let runner_name = wait_mid_job(&pg, &id, None).await;
    let runner = replicas.iter().find(|r| r.name == runner_name).unwrap();
    let mut others = replicas.iter().filter(|r| r.name != runner_name);
    let (watcher, canceller) = (others.next().unwrap(), others.next().unwrap());
    let mut events = Reader::new(watcher.get(&format!("/jobs/{id}/events")).await);
    let e = events.next(PATIENCE).await.unwrap();
    assert_eq!((e.event.as_str(), e.json()["status"].as_str()), ("status", Some("running")));
    // Progress reaches the watcher through the database, climbing.
    let mut placed = Vec::new();
    while placed.len() < 2 {
        let e = events.next(PATIENCE).await.expect("the stream goes on");
        if e.event == "progress" {
            placed.push(e.json()["placed"].as_u64().unwrap());
        }
    }
    assert!(placed[0] < placed[1], "{placed:?}");

    let t = Instant::now();
    let r = canceller.client.delete(canceller.url(&format!("/jobs/{id}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["status"], "dismissed");
    // The stream on the watcher ends with `dismissed`.
    let rest: Vec<String> = events.collect(PATIENCE).await.into_iter().map(|e| e.event).collect();
    assert_eq!(rest.last().map(String::as_str), Some("dismissed"), "{rest:?}");
    // The job stops on the replica that ran it: its worker is free again.
    let stopped = loop {
        let ready = runner.get_json("/ready").await;
        crate::support::schema::assert_valid("Ready", &ready);
        assert_eq!(
            (&ready["database"], &ready["replica"]),
            (&json!("postgres"), &json!(runner.name))
        );
        if ready["busy"] == 0 {
            break t.elapsed();
        }
        assert!(t.elapsed() < PATIENCE, "the dismissed job still runs on {runner_name}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    eprintln!("dismissed on {}, stopped on {runner_name} after {stopped:?}", canceller.name);
    assert!(!runner.events("job dismissed on another replica; stopping it").is_empty());
    for r in &replicas {
        assert_eq!(r.get_json(&format!("/jobs/{id}")).await["status"], "dismissed");
    }
    let r = runner.get(&format!("/jobs/{id}/results")).await;
    assert_eq!(r.status(), 410);
    assert!(!data.path().join("jobs").join(&id).exists());
    assert_eq!(partials(data.path(), &id), Vec::<String>::new());
    // The freed worker takes the next job.
    let next = runner.submit(&job(1000, 5)).await;
    assert_eq!(runner.wait_finished(&next).await["status"], "successful");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dead_replicas_lease_expires_and_a_shutdown_hands_its_job_back_at_once() {
    let Some(pg) = TestPostgres::start() else { return };
    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    let a = Replica::start("a", &url, data.path(), &[]);
    let b = Replica::start("b", &url, data.path(), &[]);

    // SIGKILL: the job stays claimed by the dead replica until its lease expires; then the
    // other replica requeues it (a dead attempt) and runs it again.
    let spec = long_job(400_000, 11);
    let id = a.submit(&spec).await;
    let ran_on = wait_mid_job(&pg, &id, Some(1)).await;
    let (mut killed, survivor) = if ran_on == "a" { (a, b) } else { (b, a) };
    let dead_partials = partials(data.path(), &id);
    assert_eq!(dead_partials.len(), 1, "{dead_partials:?}");
    killed.kill();
    let doc = survivor.wait_finished(&id).await;
    assert_eq!(doc["status"], "successful", "{doc}");
    assert_eq!(doc["attempts"], 2, "{doc}");
    assert_eq!(row(&pg, &id).1, survivor.name);
    let reaped = survivor.events("lease expired: the job's attempt is dead; requeued");
    assert!(reaped.iter().any(|e| e["fields"]["job"] == id.as_str()), "{reaped:?}");
    assert!(metric(&survivor, "powderbed_leases_expired_total").await >= 1.0);
    assert!(metric(&survivor, "powderbed_leases_renewed_total").await >= 1.0);
    assert!(!data.path().join("jobs").join(&dead_partials[0]).exists());
    let reference = cli_runs(vec![spec]).await;
    survivor.assert_serves_run(&id, &reference[0].path().join("out")).await;

    // SIGTERM: the replica hands its running job back at shutdown, not after the lease,
    // and the hand-back does not count as an attempt (a lease expiry would).
    drop((killed, survivor));
    let a2 = Replica::start("a2", &url, data.path(), &[]);
    let b2 = Replica::start("b2", &url, data.path(), &[]);
    let id = b2.submit(&long_job(5_000_000, 12)).await;
    let ran_on = wait_mid_job(&pg, &id, Some(1)).await;
    let (mut leaving, staying) = if ran_on == "b2" { (b2, a2) } else { (a2, b2) };
    let exit = leaving.terminate(Duration::from_secs(15));
    assert!(exit.success(), "{exit:?}");
    let handed = leaving.events("job interrupted by shutdown, requeued");
    assert!(handed.iter().any(|e| e["fields"]["job"] == id.as_str()), "{:?}", leaving.log());
    let taken = wait_mid_job(&pg, &id, Some(1)).await;
    assert_eq!(taken, staying.name);
    let r = staying.client.delete(staying.url(&format!("/jobs/{id}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let _ = leaving;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_whose_replica_is_killed_every_time_ends_failed_after_max_attempts() {
    let Some(pg) = TestPostgres::start() else { return };
    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    let mut live = vec![
        Replica::start("p1", &url, data.path(), &[]),
        Replica::start("p2", &url, data.path(), &[]),
    ];
    let mut dead = Vec::new();
    let id = live[0].submit(&long_job(5_000_000, 9)).await;
    for attempt in 1..=3 {
        let victim = wait_mid_job(&pg, &id, Some(attempt)).await;
        let v = live.iter().position(|r| r.name == victim).unwrap();
        let mut r = live.remove(v);
        r.kill();
        dead.push(r);
        live.push(Replica::start(&format!("p{}", attempt + 2), &url, data.path(), &[]));
    }
    let doc = live[0].wait_finished(&id).await;
    assert_eq!(doc["status"], "failed", "{doc}");
    assert_eq!(doc["attempts"], 3, "{doc}");
    let msg = doc["message"].as_str().unwrap();
    assert!(msg.contains("ended 3 times") && msg.contains("max_attempts = 3"), "{msg}");
    // It stays failed, and the replicas run other jobs.
    let other = live[1].submit(&job(1000, 2)).await;
    assert_eq!(live[0].wait_finished(&other).await["status"], "successful");
    assert_eq!(row(&pg, &id).0, "failed");
    assert_eq!(partials(data.path(), &id), Vec::<String>::new());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_database_restarted_under_running_replicas_loses_no_job() {
    let Some(mut pg) = TestPostgres::start() else { return };
    let data = tempfile::tempdir().unwrap();
    let url = pg.url();
    let replicas = [
        Replica::start("d1", &url, data.path(), &[]),
        Replica::start("d2", &url, data.path(), &[]),
    ];
    let specs: Vec<Value> = (0..2)
        .map(|i| long_job(400_000, 20 + i))
        .chain((0..6).map(|i| job(3000, 30 + i)))
        .collect();
    let mut ids = Vec::new();
    for (i, s) in specs.iter().enumerate() {
        ids.push(replicas[i % 2].submit(s).await);
    }
    wait_mid_job(&pg, &ids[0], None).await;
    wait_mid_job(&pg, &ids[1], None).await;

    pg.stop();
    // While it is down the replicas say so (503) and keep their jobs running.
    let r = replicas[0].get("/ready").await;
    assert_eq!(r.status(), 503);
    tokio::time::sleep(Duration::from_secs(1)).await;
    pg.restart();

    for (k, id) in ids.iter().enumerate() {
        let doc = replicas[k % 2].wait_finished(id).await;
        assert_eq!(doc["status"], "successful", "{doc}");
    }
    for r in &replicas {
        assert_eq!(r.get_json("/ready").await["status"], "ready");
    }
    assert_successful_once(&[&replicas[0], &replicas[1]], &ids);
    let references = cli_runs(specs).await;
    for (id, reference) in ids.iter().zip(&references) {
        replicas[0].assert_serves_run(id, &reference.path().join("out")).await;
    }
    assert_no_partials(data.path());
}
