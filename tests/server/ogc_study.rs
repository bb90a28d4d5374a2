//! The OGC process `study` (issue 20): listed beside `deposition`, described with the
//! study's JSON Schema, executed as `POST /studies` is (the same rows for the same request,
//! the problems under `/inputs`), and run end to end by OWSLib, the OGC client library.

use crate::studies::{rows, wait_finished, without_jobs};
use crate::support::schema::assert_valid;
use crate::support::{Service, TestApp, assert_problem, job, missing_fixture, spawn_app};
use serde_json::{Value, json};

/// Two points, one seed each: cheap, and two rows to compare.
fn grid() -> Value {
    json!({"base": job(60, 17), "vary": [{"field": "/particles", "values": [60, 90]}],
           "measures": ["porosity_apparent"]})
}

async fn execute(app: &TestApp, body: &Value) -> reqwest::Response {
    app.client
        .post(app.url("/processes/study/execution"))
        .header("prefer", "respond-async")
        .json(body)
        .send()
        .await
        .unwrap()
}

/// The rows of a finished study, without `jobs` (which names job ids).
async fn finished_rows(app: &TestApp, id: &str) -> Vec<Value> {
    assert_eq!(wait_finished(app, id).await["status"], "successful");
    without_jobs(&rows(app, id).await)
}

/// The study's JSON Schema as the service serves it.
fn validator(schema: &Value) -> jsonschema::Validator {
    jsonschema::validator_for(schema).expect("the study schema compiles")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_study_process_is_listed_described_and_executes_as_post_studies() {
    let app = spawn_app().await;
    let list: Value = app.get("/processes").await.json().await.unwrap();
    assert_valid("ProcessList", &list);
    let ids: Vec<&str> =
        list["processes"].as_array().unwrap().iter().map(|p| p["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["deposition", "study"]);

    let d: Value = app.get("/processes/study").await.json().await.unwrap();
    assert_valid("Process", &d);
    assert_eq!(d["jobSchema"], powderbed::jobspec::job_json_schema());
    assert_eq!(d["inputs"]["base"]["minOccurs"], 1);
    assert_eq!(d["inputs"]["vary"]["minOccurs"], 0);
    assert_eq!(d["inputs"]["fit"]["schema"]["required"][0], "field");
    // The schema admits the worked examples and refuses what `POST /studies` refuses for
    // its shape.
    let v = validator(&d["studySchema"]);
    for name in ["blend-fine-coarse.json", "fit-904L-gap.json"] {
        let path = format!("{}/configs/studies/{name}", env!("CARGO_MANIFEST_DIR"));
        let study: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let errs: Vec<String> = v.iter_errors(&study).map(|e| e.to_string()).collect();
        assert!(errs.is_empty(), "{name}: {errs:?}");
    }
    assert!(v.is_valid(&grid()));
    let mut both = grid();
    both["fit"] = json!({"field": "/particles", "range": [60, 90], "measure": "porosity_bulk",
                         "target": 0.4, "tolerance": 0.01});
    assert!(!v.is_valid(&both), "vary and fit together");
    let mut two_ways = grid();
    two_ways["vary"][0]["steps"] = json!(3);
    two_ways["vary"][0]["from"] = json!(60);
    two_ways["vary"][0]["to"] = json!(90);
    assert!(!v.is_valid(&two_ways), "values and a range on one axis");
    for r in [execute(&app, &json!({"inputs": both})).await, app.post_json("/studies", &both).await]
    {
        assert_problem(r, 422, "invalid-study").await;
    }

    // Executed: a study like `POST /studies`'s, with the same rows for the same request.
    let r = execute(&app, &json!({"inputs": grid(), "response": "document"})).await;
    assert_eq!(r.status(), 201);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let doc: Value = r.json().await.unwrap();
    assert_valid("StudyStatus", &doc);
    assert_eq!(doc["processID"], "study");
    let id = doc["studyID"].as_str().unwrap().to_string();
    assert_eq!(location, format!("/studies/{id}"));
    let r = app.post_json("/studies", &grid()).await;
    assert_eq!(r.status(), 201);
    let direct: Value = r.json().await.unwrap();
    let via_ogc = finished_rows(&app, &id).await;
    assert_eq!(via_ogc.len(), 2);
    assert_eq!(via_ogc, finished_rows(&app, direct["studyID"].as_str().unwrap()).await);

    // The study's problems are located in the request sent: under `/inputs`.
    let mut bad = grid();
    bad["vary"][0]["field"] = json!("/box/no_such_field");
    let p =
        assert_problem(execute(&app, &json!({"inputs": bad})).await, 422, "invalid-study").await;
    assert_eq!(p["errors"][0]["pointer"], "/inputs/vary/0/field", "{p}");
    let p = assert_problem(execute(&app, &grid()).await, 422, "invalid-study").await;
    assert_eq!(p["errors"][0]["pointer"], "/inputs", "{p}");
    app.shutdown().await;
}

/// Debian's `python3-owslib` (what `.ci/run` installs), found by `/usr/bin/python3`.
fn owslib_python() -> Option<&'static str> {
    let python = "/usr/bin/python3";
    let ok = std::process::Command::new(python)
        .args(["-c", "import owslib.ogcapi.processes, requests"])
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(python)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn owslib_discovers_and_runs_the_study_process() {
    let Some(python) = owslib_python() else {
        missing_fixture(
            "SKIPPED owslib_discovers_and_runs_the_study_process: /usr/bin/python3 cannot import \
             owslib (apt-get install python3-owslib)",
        );
        return;
    };
    let app = spawn_app().await;
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/server/owslib_study.py");
    let study = grid().to_string();
    let url = app.url("");
    let url = url.trim_end_matches('/').to_string();
    let out = tokio::task::spawn_blocking(move || {
        std::process::Command::new(python).args([script, &url, &study]).output().unwrap()
    })
    .await
    .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got["ids"], json!(["deposition", "study"]));
    for input in ["base", "fit", "measures", "seeds", "vary"] {
        assert!(got["inputs"].as_array().unwrap().contains(&json!(input)), "{got}");
    }
    assert_eq!(got["status"]["status"], "successful", "{got}");
    let csv = got["csv"].as_str().unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "/particles,seeds,porosity_apparent_mean,porosity_apparent_std,jobs");
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[1].starts_with("60,17,") && lines[2].starts_with("90,17,"), "{csv}");
    app.shutdown().await;
}
