//! A job from POST to results, and the results equal the library's own run directory.

use crate::support::Service;
use crate::support::{self, job, reference_run, schema::assert_valid, spawn_app};
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn full_lifecycle_results_equal_the_cli_run_directory() {
    let app = spawn_app().await;
    let spec = job(3000, 7);
    let r = app.post_job(&spec).await;
    assert_eq!(r.status(), 201);
    let loc = r.headers()["location"].to_str().unwrap().to_string();
    assert!(r.headers().contains_key("etag"));
    assert!(r.headers().contains_key("retry-after"), "201 tells when to poll");
    let doc: Value = r.json().await.unwrap();
    assert_valid("StatusInfo", &doc);
    let id = doc["jobID"].as_str().unwrap().to_string();
    assert_eq!(loc, format!("/jobs/{id}"));
    assert_eq!(doc["processID"], "deposition");
    assert_eq!(doc["seed"], 7);
    assert_eq!(doc["total"], 3000);
    let rels: Vec<&str> =
        doc["links"].as_array().unwrap().iter().map(|l| l["rel"].as_str().unwrap()).collect();
    for rel in ["self", "events", "results"] {
        assert!(rels.contains(&rel), "missing link {rel}");
    }

    let done = app.wait_finished(&id).await;
    assert_eq!(done["status"], "successful", "{done}");
    assert_valid("StatusInfo", &done);
    assert_eq!(done["progress"], 100);
    assert_eq!(done["placed"], 3000);
    assert!(done["started"].is_string() && done["finished"].is_string());

    // The CLI's files for the same spec and seed.
    let reference = reference_run(&spec, 7);
    let file = |name: &str| std::fs::read(reference.path().join(name)).unwrap();

    let r = app.get(&format!("/jobs/{id}/results")).await;
    assert_eq!(r.status(), 200);
    let res: Value = r.json().await.unwrap();
    assert_valid("Results", &res);
    let ref_summary: Value = serde_json::from_slice(&file("summary.json")).unwrap();
    assert_eq!(res["summary"]["particles"], 3000);
    for k in ["seed", "porosity_bulk", "porosity_apparent", "surface_height_mean_um"] {
        assert_eq!(res["summary"][k], ref_summary[k], "summary {k}");
    }
    // The job says where its time went.
    let t = &res["summary"]["timings_s"];
    for phase in ["deposition", "analysis", "write"] {
        assert!(t[phase].as_f64().is_some_and(|s| s > 0.0 && s < 60.0), "timings_s.{phase}: {t}");
    }

    let r = app.get(&format!("/jobs/{id}/results/packing")).await;
    assert_eq!(r.status(), 200);
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("text/csv"));
    let len: usize = r.headers()["content-length"].to_str().unwrap().parse().unwrap();
    let csv = r.bytes().await.unwrap();
    assert_eq!(csv.len(), len);
    assert!(csv == file("packing.csv"), "served CSV differs from write_run_dir's packing.csv");
    assert_eq!(csv.iter().filter(|b| **b == b'\n').count(), 3001);

    // Accept picks JSON; the JSON lists the same spheres as the CSV.
    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/results/packing")))
        .header("accept", "application/json")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let pj: Value = r.json().await.unwrap();
    assert_valid("PackingJson", &pj);
    let spheres = pj["spheres"].as_array().unwrap();
    assert_eq!(spheres.len(), 3000);
    let text = String::from_utf8(csv.to_vec()).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (line, s) in text.lines().skip(1).zip(spheres).step_by(97) {
        let cells: Vec<&str> = line.split(',').collect();
        for k in ["x_um", "y_um", "z_um"] {
            let from_csv: f64 = cells[col(k)].parse().unwrap();
            assert_eq!(from_csv, s[k].as_f64().unwrap(), "{k} of sphere {}", s["id"]);
        }
    }
    // ?f=json beats Accept.
    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/results/packing?f=csv")))
        .header("accept", "application/json")
        .send()
        .await
        .unwrap();
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("text/csv"));

    // Porosity: JSON and both CSV profiles are the CLI's files.
    for (q, name) in [
        ("", "porosity.json"),
        ("?f=csv&axis=z", "porosity_z.csv"),
        ("?f=csv", "porosity_z.csv"),
        ("?f=csv&axis=x", "porosity_x.csv"),
    ] {
        let r = app.get(&format!("/jobs/{id}/results/porosity{q}")).await;
        assert_eq!(r.status(), 200, "{q}");
        assert!(r.bytes().await.unwrap() == file(name), "{q} differs from {name}");
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_drawn_seed_is_recorded_and_reproduces_the_job() {
    let app = spawn_app().await;
    let mut spec = job(500, 0);
    spec.as_object_mut().unwrap().remove("seed");
    let id = app.submit(&spec).await;
    let done = app.wait_finished(&id).await;
    assert_eq!(done["status"], "successful");
    let seed = done["seed"].as_u64().unwrap();
    let csv = app.get(&format!("/jobs/{id}/results/packing")).await.bytes().await.unwrap();
    let reference = reference_run(&spec, seed);
    assert!(csv == std::fs::read(reference.path().join("packing.csv")).unwrap());
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn list_filters_by_status_and_pages_with_next_links() {
    let app = spawn_app().await;
    let mut ids = Vec::new();
    for seed in 0..5 {
        ids.push(app.submit(&job(50, seed)).await);
    }
    for id in &ids {
        app.wait_status(id, "successful").await;
    }
    let mut seen = Vec::new();
    let mut next = Some("/jobs?limit=2&status=successful".to_string());
    while let Some(path) = next.take() {
        let r = app.get(&path).await;
        assert_eq!(r.status(), 200);
        let page: Value = r.json().await.unwrap();
        assert_valid("JobList", &page);
        let jobs = page["jobs"].as_array().unwrap();
        assert!(jobs.len() <= 2);
        seen.extend(jobs.iter().map(|j| j["jobID"].as_str().unwrap().to_string()));
        next = page["links"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["rel"] == "next")
            .map(|l| l["href"].as_str().unwrap().to_string());
    }
    ids.reverse(); // newest first
    assert_eq!(seen, ids);
    // `succeeded` (OGC 2.0 spelling) filters the same; no job is running.
    let page: Value = app.get("/jobs?status=succeeded").await.json().await.unwrap();
    assert_eq!(page["jobs"].as_array().unwrap().len(), 5);
    let page: Value = app.get("/jobs?status=running,accepted").await.json().await.unwrap();
    assert!(page["jobs"].as_array().unwrap().is_empty());
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ogc_discovery_and_execute() {
    let app = spawn_app().await;
    for (path, schema) in [
        ("/", "LandingPage"),
        ("/conformance", "Conformance"),
        ("/processes", "ProcessList"),
        ("/processes/deposition", "Process"),
    ] {
        let r = app.get(path).await;
        assert_eq!(r.status(), 200, "{path}");
        let doc: Value = r.json().await.unwrap();
        assert_valid(schema, &doc);
    }
    let p: Value = app.get("/processes/deposition").await.json().await.unwrap();
    assert_eq!(p["jobSchema"], powderbed::jobspec::job_json_schema());
    assert!(p["inputs"]["psd"]["schema"].is_object());

    let r = app
        .client
        .post(app.url("/processes/deposition/execution"))
        .json(&json!({"inputs": job(100, 3)}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let doc: Value = r.json().await.unwrap();
    let id = doc["jobID"].as_str().unwrap();
    assert_eq!(app.wait_finished(id).await["status"], "successful");
    let reference = reference_run(&job(100, 3), 3);
    let csv = app.get(&format!("/jobs/{id}/results/packing")).await.bytes().await.unwrap();
    assert!(csv == std::fs::read(reference.path().join("packing.csv")).unwrap());

    let r = app
        .client
        .post(app.url("/processes/deposition/execution"))
        .json(&job(100, 3))
        .send()
        .await
        .unwrap();
    let p = support::assert_problem(r, 422, "invalid-job").await;
    assert_eq!(p["errors"][0]["pointer"], "/inputs");
    // The job's problems are located in the request: under `/inputs`.
    let mut bad = job(100, 3);
    bad["box"]["x_um"] = json!(-1);
    let r = app
        .client
        .post(app.url("/processes/deposition/execution"))
        .json(&json!({"inputs": bad}))
        .send()
        .await
        .unwrap();
    let p = support::assert_problem(r, 422, "invalid-job").await;
    assert_eq!(p["errors"][0]["pointer"], "/inputs/box/x_um", "{p}");
    app.shutdown().await;
}

/// A job with both a count and a layer height: its total (the height's estimate, smaller
/// than the count) is decided at submission and stays the same in every status document
/// and progress event until the end, even when more spheres than estimated are placed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_jobs_total_is_the_same_from_the_201_to_the_end() {
    let app = spawn_app().await;
    let mut spec = job(5000, 3);
    spec["box"]["z_um"] = json!(30);
    let r = app.post_job(&spec).await;
    assert_eq!(r.status(), 201);
    let first: Value = r.json().await.unwrap();
    // 0.6 * 200 * 200 * 30 / (pi/6 * 1000) = 1375.1: the height stops it first.
    assert_eq!(
        (first["total"].clone(), first["total_is_estimate"].clone()),
        (json!(1376), json!(true))
    );
    let id = first["jobID"].as_str().unwrap().to_string();
    let events = app.client.get(app.url(&format!("/jobs/{id}/events"))).send().await.unwrap();
    let mut seen = vec![(first["total"].clone(), first["total_is_estimate"].clone())];
    let done = loop {
        let doc = app.status(&id).await;
        seen.push((doc["total"].clone(), doc["total_is_estimate"].clone()));
        if doc["status"] == "successful" {
            break doc;
        }
        assert_ne!(doc["status"], "failed", "{doc}");
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
    };
    let stream = events.text().await.unwrap();
    for data in stream.lines().filter_map(|l| l.strip_prefix("data: ")) {
        let d: Value = serde_json::from_str(data).unwrap();
        seen.push((d["total"].clone(), d.get("total_is_estimate").cloned().unwrap_or(json!(true))));
    }
    assert!(seen.iter().all(|s| *s == seen[0]), "the total changed: {seen:?}");
    assert!(done["placed"].as_u64().unwrap() < 5000, "{done}");
    assert_eq!(done["progress"], 100);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_runs_its_jobs_on_threads_per_job() {
    // The in-process worker (as the child-process one) hands the job `threads_per_job`, and
    // the job on three threads gives the packing of one.
    let seen = Arc::new(AtomicUsize::new(0));
    let runner = support::runners::recording_threads(seen.clone());
    let app = support::spawn_app_with(|s| s.threads_per_job = 3, Some(runner)).await;
    let id = app.submit(&job(300, 5)).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    assert_eq!(seen.load(Ordering::SeqCst), 3);
    // The packing as CSV (the default), byte for byte the one-thread library run's.
    let served = app.get(&format!("/jobs/{id}/results/packing")).await.bytes().await.unwrap();
    let reference = reference_run(&job(300, 5), 5);
    assert!(served == std::fs::read(reference.path().join("packing.csv")).unwrap());
    app.shutdown().await;
}
