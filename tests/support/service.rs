//! What every running service in the tests answers, whichever way it runs: the in-process
//! [`TestApp`](super::TestApp) and the child process
//! [`ServerProcess`](super::server_process::ServerProcess) (and the replicas built on it)
//! each supply their base URL (`http://127.0.0.1:PORT`, no trailing slash), their client and
//! a name for assertion messages; the requests, the submission and the polling are written
//! once here.

use super::{has_ended, poll_until, schema};
use reqwest::{Client, Response};
use serde_json::Value;
use std::time::Duration;

/// A service under test, reached over HTTP at [`Service::base`].
pub trait Service {
    /// `http://127.0.0.1:PORT`, without a trailing slash.
    fn base(&self) -> &str;

    /// The client every request goes through (no proxy).
    fn client(&self) -> &Client;

    /// Names the service in assertion messages.
    fn name(&self) -> &str;

    /// How often [`Service::wait_for`] asks for a job's status.
    fn poll_every(&self) -> Duration {
        Duration::from_millis(20)
    }

    /// The absolute URL of `path` (which starts with `/`).
    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base())
    }

    async fn get(&self, path: &str) -> Response {
        self.client().get(self.url(path)).send().await.expect("GET")
    }

    /// GETs `path` as JSON, asserting 200.
    async fn get_json(&self, path: &str) -> Value {
        let r = self.get(path).await;
        assert_eq!(r.status(), 200, "GET {path} on {}", self.name());
        r.json().await.unwrap()
    }

    /// POSTs `body` as JSON to `path`.
    async fn post_json(&self, path: &str, body: &Value) -> Response {
        self.client().post(self.url(path)).json(body).send().await.expect("POST")
    }

    /// POSTs a job to `/jobs`.
    async fn post_job(&self, job: &Value) -> Response {
        self.post_json("/jobs", job).await
    }

    /// POSTs `body` as JSON to `path` with the bearer `token`.
    async fn post_as(&self, path: &str, token: &str, body: &Value) -> Response {
        let r = self.client().post(self.url(path)).bearer_auth(token).json(body).send().await;
        r.expect("POST")
    }

    /// POSTs a job and returns its id, asserting 201 and a `StatusInfo` document.
    async fn submit(&self, job: &Value) -> String {
        let r = self.post_job(job).await;
        let status = r.status();
        let name = self.name();
        assert_eq!(status, 201, "POST /jobs on {name}: {}", r.text().await.unwrap_or_default());
        let doc: Value = r.json().await.unwrap();
        schema::assert_valid("StatusInfo", &doc);
        doc["jobID"].as_str().unwrap().to_string()
    }

    /// The status document of job `id`, asserting 200.
    async fn status(&self, id: &str) -> Value {
        self.get_json(&format!("/jobs/{id}")).await
    }

    /// Polls the job every [`Service::poll_every`] until `done(doc)` holds; panics after
    /// [`PATIENCE`](super::PATIENCE) with `what` and the last document.
    async fn wait_for(&self, id: &str, what: &str, done: impl Fn(&Value) -> bool) -> Value {
        poll_until(
            || self.status(id),
            self.poll_every(),
            done,
            |doc| format!("job {id} never became {what} on {}; last: {doc}", self.name()),
        )
        .await
    }

    /// Polls until the job is in `status`.
    async fn wait_status(&self, id: &str, status: &str) -> Value {
        self.wait_for(id, status, |d| d["status"] == status).await
    }

    /// Polls until the job has ended, whichever way.
    async fn wait_finished(&self, id: &str) -> Value {
        self.wait_for(id, "finished", has_ended).await
    }
}
