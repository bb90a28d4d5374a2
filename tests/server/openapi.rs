//! `openapi.yaml` and the router agree, the document is served, its `Job` schema is the one
//! the service enforces (`jobspec::job_json_schema()`), and the schema's examples are jobs the
//! service accepts.

use crate::support::Service;
use crate::support::schema::{assert_valid, openapi};
use crate::support::spawn_app;
use serde_json::Value;
use std::collections::BTreeSet;

#[test]
fn router_routes_equal_the_spec_paths() {
    let doc = openapi();
    let mut in_spec = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in ["get", "post", "put", "delete", "patch"] {
            if item.get(method).is_some() {
                in_spec.insert((method.to_string(), path.clone()));
            }
        }
    }
    let in_router: BTreeSet<(String, String)> =
        powderbed::server::ROUTES.iter().map(|(m, p)| (m.to_string(), p.to_string())).collect();
    assert_eq!(in_router, in_spec);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_listed_route_is_served_and_the_spec_is_the_file() {
    let app = spawn_app().await;
    let id = "0193a000-0000-7000-8000-000000000000";
    for (method, path) in powderbed::server::ROUTES {
        let url = app.url(&path.replace("{jobId}", id));
        let m = reqwest::Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
        let r = app.client.request(m, url).send().await.unwrap();
        // A route that exists never answers 405 or the generic not-found.
        assert_ne!(r.status(), 405, "{method} {path}");
        let body = r.text().await.unwrap();
        assert!(!body.contains("urn:powderbed:problem:not-found"), "{method} {path}: {body}");
    }
    let r = app.get("/openapi.yaml").await;
    assert_eq!(r.headers()["content-type"], "application/yaml");
    let served = r.text().await.unwrap();
    let file =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml")).unwrap();
    assert_eq!(served, file);
    app.shutdown().await;
}

/// The `Job` schema of `openapi.yaml`: the job's JSON Schema less its `$schema`.
fn job_schema_for_openapi() -> Value {
    let mut s = powderbed::jobspec::job_json_schema();
    s.as_object_mut().unwrap().remove("$schema");
    s
}

/// The `Study` schema of `openapi.yaml`: the study's JSON Schema, its `base` the `Job`.
fn study_schema_for_openapi() -> Value {
    let mut s = powderbed::study::study_json_schema(serde_json::json!({
        "$ref": "#/components/schemas/Job",
        "description": "The job every point starts from; its seed is the study's base seed.",
    }));
    s.as_object_mut().unwrap().remove("$schema");
    s
}

/// Whether the generated region `marker` of `openapi.yaml` holds `key: want`; with
/// `POWDERBED_BLESS=1`, rewrites the region when it does not.
fn generated_region_holds(marker: &str, key: &str, want: &Value) -> bool {
    if openapi()["components"]["schemas"][key] == *want {
        return true;
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml");
    let text = std::fs::read_to_string(path).unwrap();
    let begin = text.find(&format!("    # BEGIN generated: {marker}")).expect("the BEGIN marker");
    let end = text[begin..].find("    # END generated").expect("the END marker") + begin;
    let head_end = text[begin..].find(&format!("\n    {key}:")).expect("the key") + begin + 1;
    let yaml = serde_yaml_ng::to_string(&serde_json::json!({key: want})).unwrap();
    let indented: String = yaml.lines().map(|l| format!("    {l}\n")).collect();
    let blessed = format!("{}{indented}{}", &text[..head_end], &text[end..]);
    if std::env::var_os("POWDERBED_BLESS").is_some() {
        std::fs::write(path, &blessed).unwrap();
        return true;
    }
    false
}

/// `openapi.yaml`'s `Job` is `jobspec::job_json_schema()`, the schema the shape check
/// interprets, and its `Study` is `study::study_json_schema()`, so neither can drift.
/// `POWDERBED_BLESS=1` rewrites the generated regions (one test, so the two rewrites of the
/// file do not race).
#[test]
fn the_generated_schemas_of_openapi_yaml_are_the_ones_served() {
    for (marker, key, want) in [
        ("jobspec::job_json_schema()", "Job", job_schema_for_openapi()),
        ("study::study_json_schema()", "Study", study_schema_for_openapi()),
    ] {
        assert!(
            generated_region_holds(marker, key, &want),
            "openapi.yaml's {key} schema is not {marker}; run \
             `POWDERBED_BLESS=1 cargo test --test api openapi` to regenerate it"
        );
    }
}

/// Every example of the schema validates against `openapi.yaml` and the service accepts it:
/// a schema-driven tool starting from them starts from jobs that run.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_example_of_the_job_schema_is_accepted() {
    let schema = job_schema_for_openapi();
    let examples = schema["examples"].as_array().unwrap();
    assert!(examples.len() >= 8);
    let kinds: std::collections::BTreeSet<&str> =
        examples.iter().map(|e| e["psd"]["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds.len(), powderbed::jobspec::PsdRequest::KINDS.len(), "an example per kind");
    let app = spawn_app().await;
    for ex in examples {
        assert_valid("Job", ex);
        let r = app.post_job(ex).await;
        assert_eq!(r.status(), 201, "{ex}: {}", r.text().await.unwrap());
    }
    let r = app
        .client
        .post(app.url("/processes/deposition/execution"))
        .json(&serde_json::json!({"inputs": examples[0]}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    app.shutdown().await;
}
