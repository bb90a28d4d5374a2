//! A spread job through the API: its layers as JSON and as the CLI's `layers.csv`, the
//! summary's `spread`, a poured job's `results/layers` refused, a spread job with a height
//! refused at its pointer.

use crate::support::Service;
use crate::support::{assert_problem, cli_run, job, schema::assert_valid, spawn_app};
use serde_json::{Value, json};

/// Three layers of 20 um on an 80 x 80 um plate (docs/model.md 8), seeded.
fn spread_job(seed: u64) -> Value {
    json!({"psd": {"kind": "uniform", "min_um": 8, "max_um": 16},
           "box": {"x_um": 80, "y_um": 80},
           "spread": {"layer_um": 20, "layers": 3}, "seed": seed})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_spread_jobs_layers_are_served_as_the_clis_files() {
    let app = spawn_app().await;
    let spec = spread_job(7);
    let id = app.submit(&spec).await;
    let done = app.wait_finished(&id).await;
    assert_eq!(done["status"], "successful", "{done}");
    let cli = cli_run(&spec);
    let file = |name: &str| std::fs::read(cli.path().join("out").join(name)).unwrap();

    // The results document links the layers and carries the summary's `spread`.
    let r = app.get(&format!("/jobs/{id}/results")).await;
    assert_eq!(r.status(), 200);
    let res: Value = r.json().await.unwrap();
    assert_valid("Results", &res);
    let hrefs: Vec<&str> =
        res["links"].as_array().unwrap().iter().map(|l| l["href"].as_str().unwrap()).collect();
    for want in [format!("/jobs/{id}/results/layers"), format!("/jobs/{id}/results/layers?f=csv")] {
        assert!(hrefs.contains(&want.as_str()), "no link {want} in {hrefs:?}");
    }
    let spread = &res["summary"]["spread"];
    let phi_last = spread["phi_last"].as_f64().expect("spread.phi_last");
    assert!(phi_last > 0.05 && phi_last < 0.74, "phi_last {phi_last}");
    assert_eq!(spread["layers"], 3);
    assert!(res["summary"]["substrate_um"].as_f64().is_some_and(|z| z > 0.0), "{res}");
    let cli_summary: Value = serde_json::from_slice(&file("summary.json")).unwrap();
    assert_eq!(*spread, cli_summary["spread"]);

    // JSON: three rows, each with the columns, the CLI's bytes.
    let r = app.get(&format!("/jobs/{id}/results/layers")).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let json_bytes = r.bytes().await.unwrap();
    assert!(json_bytes == file("layers.json"), "layers.json differs from the CLI's");
    let rows: Value = serde_json::from_slice(&json_bytes).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for (n, row) in rows.iter().enumerate() {
        assert_valid("Layer", row);
        let mut keys: Vec<&str> = row.as_object().unwrap().keys().map(String::as_str).collect();
        let mut want = powderbed::analysis::LAYER_COLUMNS.to_vec();
        keys.sort_unstable();
        want.sort_unstable();
        assert_eq!(keys, want, "row {n}");
        assert_eq!(row["layer"], n + 1);
        assert!(row["phi"].as_f64().is_some_and(|p| p > 0.0 && p < 0.74), "{row}");
    }
    // With melting the gap deepens layer on layer (docs/model.md 8).
    assert!(rows[2]["gap_um"].as_f64() > rows[0]["gap_um"].as_f64(), "{rows:?}");

    // CSV, by `f=` and by `Accept`: the bytes of `powderbed run`'s layers.csv.
    let csv = file("layers.csv");
    assert_eq!(csv.iter().filter(|b| **b == b'\n').count(), 4);
    let r = app.get(&format!("/jobs/{id}/results/layers?f=csv")).await;
    assert_eq!(r.status(), 200);
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("text/csv"));
    assert!(r.bytes().await.unwrap() == csv, "?f=csv differs from the CLI's layers.csv");
    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/results/layers")))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert!(r.bytes().await.unwrap() == csv, "Accept: text/csv differs from layers.csv");
    // The packing as JSON carries every sphere's layer and the substrate.
    let r = app.get(&format!("/jobs/{id}/results/packing?f=json")).await;
    let pj: Value = r.json().await.unwrap();
    assert_valid("PackingJson", &pj);
    assert_eq!(pj["substrate_um"], res["summary"]["substrate_um"]);
    assert!(pj["spheres"].as_array().unwrap().iter().all(|s| s["layer"] == 3), "melted: layer 3");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_poured_job_has_no_layers_and_a_spread_job_no_height() {
    let app = spawn_app().await;
    let id = app.submit(&job(200, 3)).await;
    let done = app.wait_finished(&id).await;
    assert_eq!(done["status"], "successful", "{done}");
    let r = app.get(&format!("/jobs/{id}/results/layers")).await;
    let p = assert_problem(r, 404, "no-layers").await;
    assert!(p["detail"].as_str().unwrap().contains("spreads no layers"), "{p}");
    let r = app.get(&format!("/jobs/{id}/results")).await;
    let res: Value = r.json().await.unwrap();
    assert!(!res.to_string().contains("results/layers"), "a poured job links no layers");
    assert!(res["summary"].get("spread").is_none() && res["summary"].get("substrate_um").is_none());

    let mut high = spread_job(1);
    high["box"]["z_um"] = json!(60);
    let r = app.post_job(&high).await;
    let p = assert_problem(r, 422, "invalid-job").await;
    let pointers: Vec<&str> =
        p["errors"].as_array().unwrap().iter().map(|e| e["pointer"].as_str().unwrap()).collect();
    assert!(pointers.contains(&"/box/z_um"), "{pointers:?}");
    app.shutdown().await;
}
