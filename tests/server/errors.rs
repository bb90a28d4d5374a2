//! Every error the API gives, each as an RFC 9457 problem document.

use crate::support::Service;
use crate::support::runners::{Gate, panics_on_666};
use crate::support::{assert_problem, job, spawn_app, spawn_app_with};
use serde_json::Value;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn client_errors_are_problem_documents() {
    let app = spawn_app().await;
    let post = |body: Vec<u8>, ct: &'static str| {
        app.client.post(app.url("/jobs")).header("content-type", ct).body(body).send()
    };
    // 400: not JSON.
    let r = post(b"{\"psd\": ".to_vec(), "application/json").await.unwrap();
    assert_problem(r, 400, "malformed-json").await;
    // 422: JSON of the wrong shape (an unknown field, a wrong type, a missing field),
    // every problem at its field, with the bad values elsewhere.
    let mut bad = job(10, 1);
    bad["colour"] = "blue".into();
    bad["psd"]["diameter_um"] = "x".into();
    bad["box"].as_object_mut().unwrap().remove("y_um");
    bad["particles"] = 0.into();
    let r = post(serde_json::to_vec(&bad).unwrap(), "application/json").await.unwrap();
    let p = assert_problem(r, 422, "invalid-job").await;
    let errors: Vec<String> = p["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| format!("{}: {}", e["pointer"].as_str().unwrap(), e["detail"].as_str().unwrap()))
        .collect();
    assert_eq!(
        errors,
        [
            r#"/psd/diameter_um: must be a number, not "x""#,
            "/box/y_um: is required",
            "/particles: must be at least 1 (got 0)",
            "/colour: is not a field here (the fields are adhesion, analysis, boundary, box, \
             drops, particles, psd, seed, spread)",
        ],
        "{p}"
    );
    // 413: over 64 KiB, announced by Content-Length.
    let big = format!("{{\"pad\": \"{}\"}}", "x".repeat(70_000));
    let r = post(big.into_bytes(), "application/json").await.unwrap();
    let p = assert_problem(r, 413, "payload-too-large").await;
    assert!(p["detail"].as_str().unwrap().contains("65536"));
    // 415: not JSON's media type (and none at all).
    let r = post(serde_json::to_vec(&job(10, 1)).unwrap(), "text/plain").await.unwrap();
    assert_problem(r, 415, "unsupported-media-type").await;
    let r = app.client.post(app.url("/jobs")).body("{}").send().await.unwrap();
    assert_problem(r, 415, "unsupported-media-type").await;
    // 422: every invalid value, each with its pointer.
    let mut bad = job(10, 1);
    bad["psd"]["diameter_um"] = (-1.0).into();
    bad["box"]["x_um"] = 0.into();
    let r = post(serde_json::to_vec(&bad).unwrap(), "application/json").await.unwrap();
    let p = assert_problem(r, 422, "invalid-job").await;
    let pointers: Vec<&str> =
        p["errors"].as_array().unwrap().iter().map(|e| e["pointer"].as_str().unwrap()).collect();
    assert!(pointers.contains(&"/psd/diameter_um"), "{pointers:?}");
    assert!(pointers.contains(&"/box/x_um"), "{pointers:?}");
    // 422: more spheres than the deployment allows.
    let r =
        post(serde_json::to_vec(&job(50_000_000, 1)).unwrap(), "application/json").await.unwrap();
    assert_problem(r, 422, "invalid-job").await;

    // 404: unknown job, malformed id, unknown route.
    let unknown = "0193a000-0000-7000-8000-000000000000";
    for path in [
        format!("/jobs/{unknown}"),
        format!("/jobs/{unknown}/events"),
        format!("/jobs/{unknown}/results"),
        format!("/jobs/{unknown}/results/packing"),
        "/jobs/not-a-uuid".to_string(),
        "/jobs/not-a-uuid/results/porosity".to_string(),
    ] {
        assert_problem(app.get(&path).await, 404, "no-such-job").await;
    }
    let r = app.client.delete(app.url("/jobs/not-a-uuid")).send().await.unwrap();
    assert_problem(r, 404, "no-such-job").await;
    assert_problem(app.get("/nowhere").await, 404, "not-found").await;
    // 405.
    let r = app.client.put(app.url("/jobs")).send().await.unwrap();
    assert_problem(r, 405, "method-not-allowed").await;
    // 400: bad parameters.
    assert_problem(app.get("/jobs?limit=0").await, 400, "bad-request").await;
    assert_problem(app.get("/jobs?status=done").await, 400, "bad-request").await;

    // Result parameters: 400 for a bad format, 406 for an Accept we cannot serve.
    let id = app.submit(&job(20, 1)).await;
    app.wait_status(&id, "successful").await;
    let r = app.get(&format!("/jobs/{id}/results/packing?f=xml")).await;
    assert_problem(r, 400, "bad-request").await;
    let r = app.get(&format!("/jobs/{id}/results/porosity?f=csv&axis=y")).await;
    assert_problem(r, 400, "bad-request").await;
    // An axis outside the schema's enum is refused even where it would be ignored (JSON).
    let r = app.get(&format!("/jobs/{id}/results/porosity?axis=y")).await;
    assert_problem(r, 400, "bad-request").await;
    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/results/packing")))
        .header("accept", "image/png")
        .send()
        .await
        .unwrap();
    assert_problem(r, 406, "not-acceptable").await;
    app.shutdown().await;
}

/// What axum refuses before a handler runs, and an `Accept` no route can serve: problem
/// documents too, with the framework's reason as the detail.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn framework_rejections_and_unacceptable_accepts_are_problem_documents() {
    let app = spawn_app().await;
    let unknown = "0193a000-0000-7000-8000-000000000000";
    // A query string that does not parse: a repeated `f`, a repeated figure option.
    let r = app.get(&format!("/jobs/{unknown}/results/packing?f=csv&f=json")).await;
    let p = assert_problem(r, 400, "bad-request").await;
    assert!(p["detail"].as_str().unwrap().contains("duplicate field `f`"), "{p}");
    let r = app.get(&format!("/jobs/{unknown}/results/figures/view.png?azimuth=1&azimuth=2")).await;
    assert_problem(r, 400, "bad-request").await;
    // A path parameter that is not UTF-8.
    let r = app.get("/jobs/%FF/results").await;
    assert_problem(r, 400, "bad-request").await;
    // A method the route lacks: 405 with `Allow`.
    let r = app.client.patch(app.url("/jobs")).send().await.unwrap();
    let allow = r.headers().get("allow").map(|v| v.to_str().unwrap().to_string());
    assert_problem(r, 405, "method-not-allowed").await;
    let allow = allow.expect("a 405 names the methods there are");
    assert!(allow.contains("GET") && allow.contains("POST"), "{allow}");
    let r = app.client.delete(app.url("/jobs")).send().await.unwrap();
    assert_problem(r, 405, "method-not-allowed").await;

    // `Accept` that admits nothing the resource has: 406, and a POST refused that way
    // creates no job.
    let id = app.submit(&job(20, 1)).await;
    for (path, accept) in [
        (format!("/jobs/{id}"), "text/csv"),
        ("/jobs".to_string(), "image/png"),
        ("/".to_string(), "application/json;q=0"),
        (format!("/jobs/{id}/events"), "application/json"),
        ("/openapi.yaml".to_string(), "application/json"),
    ] {
        let r = app.client.get(app.url(&path)).header("accept", accept).send().await.unwrap();
        assert_problem(r, 406, "not-acceptable").await;
    }
    let r = app
        .client
        .post(app.url("/jobs"))
        .header("accept", "text/csv")
        .json(&job(20, 2))
        .send()
        .await
        .unwrap();
    assert_problem(r, 406, "not-acceptable").await;
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 1, "the refused POST made a job");
    // What a browser or curl sends is served.
    for accept in ["*/*", "application/json", "text/html,application/xhtml+xml,*/*;q=0.8"] {
        let r = app
            .client
            .get(app.url(&format!("/jobs/{id}")))
            .header("accept", accept)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{accept}");
    }
    app.wait_status(&id, "successful").await;
    // `?f=` overrides `Accept`.
    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/results/packing?f=json")))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    app.shutdown().await;
}

/// One negotiation for every route (`accept::preferred`): the weights of `Accept` choose the
/// representation, so the route and the `Accept` check never disagree. Regression: the
/// packing took the first listed type whatever its weight, `text/csv;q=0, application/json`
/// chose CSV and the check then refused it with a 406. And `?f=` is percent-decoded
/// everywhere (the page's middleware read it undecoded).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn accept_weights_choose_the_representation_and_f_is_decoded() {
    let app = spawn_app().await;
    let id = app.submit(&job(20, 1)).await;
    app.wait_status(&id, "successful").await;
    let get = |path: String, accept: &'static str| {
        app.client.get(app.url(&path)).header("accept", accept).send()
    };
    let packing = format!("/jobs/{id}/results/packing");
    for (accept, ty) in [
        ("text/csv;q=0, application/json", "application/json"),
        ("text/csv;q=0.2, application/json;q=0.9", "application/json"),
        ("application/json;q=0.5, text/csv", "text/csv; charset=utf-8"),
        ("*/*;q=0.1, application/json", "application/json"),
        ("*/*, text/csv;q=0", "application/json"),
        ("text/*", "text/csv; charset=utf-8"),
    ] {
        let r = get(packing.clone(), accept).await.unwrap();
        assert_eq!(r.status(), 200, "{accept}");
        assert_eq!(r.headers()["content-type"], ty, "{accept}");
    }
    // Porosity and layers default to JSON; the weights still decide.
    let r = get(format!("/jobs/{id}/results/porosity"), "application/json;q=0, text/csv")
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "text/csv; charset=utf-8");
    for accept in ["text/csv;q=0, application/json;q=0", "image/png, text/*;q=0"] {
        let r = get(packing.clone(), accept).await.unwrap();
        let p = assert_problem(r, 406, "not-acceptable").await;
        assert!(p["detail"].as_str().unwrap().contains("text/csv, application/json"), "{p}");
    }
    // `f`, percent-encoded, on a result route and on a page path.
    let r = get(format!("{packing}?f=js%6Fn"), "text/csv").await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    let browser = "text/html,application/xhtml+xml,*/*;q=0.8";
    let r = get(format!("/jobs/{id}?f=%6Ason"), browser).await.unwrap();
    assert_eq!(r.headers()["content-type"], "application/json");
    let doc: Value = r.json().await.unwrap();
    assert_eq!(doc["jobID"], id.as_str(), "{doc}");
    let r = get(format!("/jobs/{id}?%66=html"), "application/json").await.unwrap();
    assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8");
    let r = get(format!("/jobs/{id}?f=x%6Dl"), browser).await.unwrap();
    let p = assert_problem(r, 400, "bad-request").await;
    assert!(p["detail"].as_str().unwrap().contains("`xml`"), "{p}");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn results_of_unfinished_jobs_are_not_ready_and_a_full_queue_is_503() {
    let gate = Gate::default();
    let app = spawn_app_with(|s| s.max_queued = 2, Some(gate.runner())).await;
    let first = app.submit(&job(100, 1)).await;
    app.wait_status(&first, "running").await;
    let r = app.get(&format!("/jobs/{first}/results")).await;
    assert_problem(r, 404, "result-not-ready").await;
    let r = app.get(&format!("/jobs/{first}/results/packing")).await;
    assert!(r.headers().contains_key("retry-after"));
    assert_problem(r, 404, "result-not-ready").await;
    // Running: Retry-After on polls.
    let r = app.get(&format!("/jobs/{first}")).await;
    assert!(r.headers().contains_key("retry-after"));

    let queued = [app.submit(&job(100, 2)).await, app.submit(&job(100, 3)).await];
    let r = app.post_job(&job(100, 4)).await;
    let retry = r.headers().get("retry-after").cloned();
    assert_problem(r, 503, "queue-full").await;
    assert!(retry.is_some(), "503 without Retry-After");
    let listed: Value = app.get("/jobs?status=accepted").await.json().await.unwrap();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 2, "the refused job was not stored");

    gate.open();
    for id in [&first, &queued[0], &queued[1]] {
        assert_eq!(app.wait_finished(id).await["status"], "successful");
    }
    // Room again.
    let id = app.submit(&job(100, 4)).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panicking_job_fails_with_a_message_and_the_worker_survives() {
    let app = spawn_app_with(|_| {}, Some(panics_on_666())).await;
    let bad = app.submit(&job(100, 666)).await;
    let doc = app.wait_finished(&bad).await;
    assert_eq!(doc["status"], "failed");
    assert!(doc["message"].as_str().unwrap().contains("panicked"), "{doc}");
    assert!(doc.get("retry-after").is_none());
    let p = assert_problem(app.get(&format!("/jobs/{bad}/results")).await, 409, "job-failed").await;
    assert!(p["detail"].as_str().unwrap().contains("panicked"));
    // The single worker takes the next job.
    let good = app.submit(&job(100, 1)).await;
    assert_eq!(app.wait_finished(&good).await["status"], "successful");
    let r = app.get("/ready").await;
    assert_eq!(r.status(), 200);
    app.shutdown().await;
}

/// A store that fails on demand, as a full or unwritable disk would.
struct FailingStore {
    inner: powderbed::server::store::SqliteStore,
    /// Every call fails.
    broken: std::sync::atomic::AtomicBool,
    /// Only claims (a worker taking a job) fail.
    claims_broken: std::sync::atomic::AtomicBool,
}

mod failing {
    use super::FailingStore;
    use futures_util::future::BoxFuture;
    use powderbed::server::store::*;
    use powderbed::server::{JobRecord, JobStatus};
    use std::sync::atomic::Ordering;
    use uuid::Uuid;

    impl FailingStore {
        fn check(&self) -> StoreResult<()> {
            if self.broken.load(Ordering::SeqCst) {
                Err(StoreError("disk I/O error (database or disk is full)".into()))
            } else {
                Ok(())
            }
        }
    }

    macro_rules! guarded {
        ($self:ident, $call:expr) => {{
            let ok = $self.check();
            Box::pin(async move {
                ok?;
                $call.await
            })
        }};
    }

    impl JobStore for FailingStore {
        fn kind(&self) -> &'static str {
            self.inner.kind()
        }
        fn is_shared(&self) -> bool {
            self.inner.is_shared()
        }
        fn insert(&self, job: NewJob) -> BoxFuture<'_, StoreResult<Inserted>> {
            guarded!(self, self.inner.insert(job))
        }
        fn get(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
            guarded!(self, self.inner.get(id))
        }
        fn snapshot(
            &self,
            id: Uuid,
        ) -> BoxFuture<'_, StoreResult<Option<powderbed::server::Snapshot>>> {
            guarded!(self, self.inner.snapshot(id))
        }
        fn by_idempotency_key(
            &self,
            key: String,
        ) -> BoxFuture<'_, StoreResult<Option<JobWithSpec>>> {
            guarded!(self, self.inner.by_idempotency_key(key))
        }
        fn get_spec(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<Vec<u8>>>> {
            guarded!(self, self.inner.get_spec(id))
        }
        fn list(
            &self,
            q: ListQuery,
        ) -> BoxFuture<'_, StoreResult<Vec<powderbed::server::Snapshot>>> {
            guarded!(self, self.inner.list(q))
        }
        fn claim_next(&self, claim: Claim) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
            if self.claims_broken.load(Ordering::SeqCst) {
                return Box::pin(async { Err(StoreError("disk I/O error".into())) });
            }
            guarded!(self, self.inner.claim_next(claim))
        }
        fn heartbeat(&self, beat: Heartbeat) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.heartbeat(beat))
        }
        fn finish(&self, rec: JobRecord, token: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.finish(rec, token))
        }
        fn dismiss(
            &self,
            id: Uuid,
            at: time::OffsetDateTime,
            seen: u64,
        ) -> BoxFuture<'_, StoreResult<Option<JobRecord>>> {
            guarded!(self, self.inner.dismiss(id, at, seen))
        }
        fn requeue(&self, id: Uuid, token: Uuid, bump: u64) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.requeue(id, token, bump))
        }
        fn recover(
            &self,
            replica: String,
            max_attempts: u32,
            bump: u64,
            at: time::OffsetDateTime,
        ) -> BoxFuture<'_, StoreResult<Recovered>> {
            guarded!(self, self.inner.recover(replica, max_attempts, bump, at))
        }
        fn reap_expired(
            &self,
            max_attempts: u32,
            bump: u64,
            at: time::OffsetDateTime,
        ) -> BoxFuture<'_, StoreResult<Vec<Reaped>>> {
            guarded!(self, self.inner.reap_expired(max_attempts, bump, at))
        }
        fn live_claims(&self) -> BoxFuture<'_, StoreResult<Vec<(Uuid, Uuid)>>> {
            guarded!(self, self.inner.live_claims())
        }
        fn expire(&self, expiry: Expiry) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
            guarded!(self, self.inner.expire(expiry))
        }
        fn set_results_bytes(&self, id: Uuid, bytes: u64) -> BoxFuture<'_, StoreResult<()>> {
            guarded!(self, self.inner.set_results_bytes(id, bytes))
        }
        fn unmeasured(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
            guarded!(self, self.inner.unmeasured())
        }
        fn delete(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.delete(id))
        }
        fn count_by_status(
            &self,
        ) -> BoxFuture<'_, StoreResult<Vec<(powderbed::server::JobStatus, u64)>>> {
            guarded!(self, self.inner.count_by_status())
        }
        fn ping(&self) -> BoxFuture<'_, StoreResult<()>> {
            guarded!(self, self.inner.ping())
        }
        fn insert_study(
            &self,
            rec: StudyRecord,
            request: Vec<u8>,
        ) -> BoxFuture<'_, StoreResult<()>> {
            guarded!(self, self.inner.insert_study(rec, request))
        }
        fn study(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Option<(StudyRecord, Vec<u8>)>>> {
            guarded!(self, self.inner.study(id))
        }
        fn study_jobs(&self, id: Uuid) -> BoxFuture<'_, StoreResult<Vec<StudyJob>>> {
            guarded!(self, self.inner.study_jobs(id))
        }
        fn insert_study_job(
            &self,
            job: NewJob,
            study: Uuid,
            key: String,
        ) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.insert_study_job(job, study, key))
        }
        fn set_study_status(
            &self,
            id: Uuid,
            status: JobStatus,
            message: Option<String>,
            at: time::OffsetDateTime,
        ) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.set_study_status(id, status, message, at))
        }
        fn unfinished_studies(&self) -> BoxFuture<'_, StoreResult<Vec<Uuid>>> {
            guarded!(self, self.inner.unfinished_studies())
        }
        fn delete_study(&self, id: Uuid) -> BoxFuture<'_, StoreResult<bool>> {
            guarded!(self, self.inner.delete_study(id))
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failing_store_answers_503_and_loses_nothing_it_accepted() {
    use std::sync::Arc;
    use std::sync::atomic::Ordering;
    let tmp = tempfile::tempdir().unwrap();
    let settings = crate::support::test_settings(tmp.path());
    let inner = powderbed::server::store::SqliteStore::open(&tmp.path().join("powderbed.sqlite3"))
        .await
        .unwrap();
    let store = Arc::new(FailingStore { inner, broken: false.into(), claims_broken: false.into() });
    let app = crate::support::spawn_with_store(settings, store.clone()).await;
    let before = app.submit(&job(50, 1)).await;
    app.wait_status(&before, "successful").await;

    store.broken.store(true, Ordering::SeqCst);
    let r = app.post_job(&job(50, 2)).await;
    assert!(r.headers().contains_key("retry-after"));
    let p = assert_problem(r, 503, "store-unavailable").await;
    assert!(!p["detail"].as_str().unwrap().contains("disk I/O"), "5xx details stay opaque");
    assert_problem(app.get("/ready").await, 503, "store-unavailable").await;
    assert_problem(app.get(&format!("/jobs/{before}")).await, 503, "store-unavailable").await;

    store.broken.store(false, Ordering::SeqCst);
    assert_eq!(app.get("/ready").await.status(), 200);
    let listed: Value = app.get("/jobs").await.json().await.unwrap();
    let ids: Vec<&str> =
        listed["jobs"].as_array().unwrap().iter().map(|j| j["jobID"].as_str().unwrap()).collect();
    assert_eq!(ids, [before.as_str()], "the refused job must not exist, the accepted one must");

    // A worker that cannot claim a job retries; the job runs once the store is back.
    store.claims_broken.store(true, Ordering::SeqCst);
    let later = app.submit(&job(50, 3)).await;
    tokio::time::sleep(std::time::Duration::from_millis(1500)).await;
    assert_eq!(app.status(&later).await["status"], "accepted");
    store.claims_broken.store(false, Ordering::SeqCst);
    assert_eq!(app.wait_finished(&later).await["status"], "successful");
    app.shutdown().await;
}
