//! `openapi.yaml` and the router agree, and the document is served.

use crate::support::schema::openapi;
use crate::support::spawn_app;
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
