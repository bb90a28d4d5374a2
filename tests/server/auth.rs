//! Bearer tokens: every endpoint but /health needs one when tokens are configured.

use crate::support::Service;
use crate::support::{assert_problem, job, spawn_app_with};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bearer_tokens_guard_everything_but_health() {
    let app = spawn_app_with(|s| s.auth_tokens = vec!["alpha".into(), "beta".into()], None).await;
    assert_eq!(app.get("/health").await.status(), 200);
    for path in ["/", "/jobs", "/ready", "/metrics", "/openapi.yaml", "/processes"] {
        let r = app.get(path).await;
        assert_eq!(r.headers()["www-authenticate"], "Bearer");
        assert_problem(r, 401, "unauthorized").await;
    }
    let r = app.client.post(app.url("/jobs")).json(&job(10, 1)).send().await.unwrap();
    assert_problem(r, 401, "unauthorized").await;
    let r = app.client.get(app.url("/jobs")).bearer_auth("gamma").send().await.unwrap();
    assert_problem(r, 401, "unauthorized").await;
    for token in ["alpha", "beta"] {
        let r = app.client.get(app.url("/jobs")).bearer_auth(token).send().await.unwrap();
        assert_eq!(r.status(), 200);
    }
    let r = app.post_as("/jobs", "beta", &job(10, 1)).await;
    assert_eq!(r.status(), 201);
    app.shutdown().await;
}
