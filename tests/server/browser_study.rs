//! A study from the web page, in headless Chromium (`support::browser`, as `browser.rs`):
//! the form's "Run a study" mode over a field of a preset's job, a refused study's problem
//! beside its field, the study page's live progress per point, then its table (equal to
//! `study.json`), its plot and its jobs' links; and Cancel on a running study. The jobs
//! wait at a `Gate` until the test has seen them running. Without Chromium, SKIPPED.

use crate::support::Service;
use crate::support::browser::Browser;
use crate::support::{job, runners::Gate, spawn_app_with};
use serde_json::{Value, json};

/// The study page's path once the browser is on it: its id.
const ON_STUDY_PAGE: &str =
    "return /^\\/studies\\/[0-9a-f-]{36}$/.test(location.pathname) && location.pathname";

/// The study page's results table: its header and its cells (`data-value` for numbers, the
/// text otherwise).
const TABLE: &str = r#"
  const t = document.getElementById('study-table');
  return {columns: [...t.querySelectorAll('thead th')].map((th) => th.textContent),
          rows: [...t.querySelectorAll('tbody tr')].map((tr) => [...tr.children].map((td) =>
            [td.dataset.value ?? null, td.textContent]))};
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_runs_from_the_form_to_its_table_plot_and_jobs() {
    let Some(b) = Browser::start().await else { return };
    let gate = Gate::default();
    let app = spawn_app_with(|_| {}, Some(gate.runner())).await;
    b.goto(&app.url("/")).await;
    b.until(
        "the form",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.'",
    )
    .await;
    // The 904L preset made small: 300 spheres in 80 x 80 um.
    b.click("[data-preset='paper-904L-16um']").await;
    b.type_into("#f-box-x_um", "80").await;
    b.type_into("#f-box-y_um", "80").await;
    b.type_into("#f-particles", "300").await;
    b.until(
        "the preview",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.'",
    )
    .await;
    assert_eq!(b.eval("return document.getElementById('fs-study').hidden").await, true);

    // Study mode: the fields offered are the job's numbers, by pointer, with the form's labels;
    // a blank adhesion parameter (its default) among them, the seed not.
    b.click("#mode-study").await;
    assert_eq!(b.text("#submit").await, "Run this study");
    let options = b.eval("return [...document.querySelectorAll('#f-vary-0-field option')].map(o => [o.value, o.textContent])").await;
    let offered: Vec<&str> =
        options.as_array().unwrap().iter().map(|o| o[0].as_str().unwrap()).collect();
    for p in [
        "/psd/median_um",
        "/psd/sigma",
        "/box/x_um",
        "/box/z_um",
        "/particles",
        "/adhesion/gap_nm",
        "/adhesion/density_kg_m3",
    ] {
        assert!(offered.contains(&p), "{p}: {options}");
    }
    assert!(!offered.contains(&"/seed"), "{options}");
    let gap = options.as_array().unwrap().iter().find(|o| o[0] == "/adhesion/gap_nm").unwrap();
    assert_eq!(gap[1], "Surface gap (nm) · /adhesion/gap_nm");
    assert!(b.text("#study-help").await.contains("one field"), "the help says one axis");
    assert_eq!(
        b.eval("return document.getElementById('f-seeds').value").await,
        "3",
        "the default seeds"
    );
    b.find("#f-vary-0-field").await.select_by_value("/adhesion/gap_nm").await.unwrap();
    assert_eq!(b.text("#study-current").await, "In the job: not given (its default)");
    b.type_into("#f-vary-0-values", "50, 100").await;
    b.type_into("#f-seeds", "2").await;

    // An unknown measure: a 422, its problem beside the measures, the form kept.
    b.type_into("#f-measures", "porosity_apparent, porosity").await;
    b.click("#submit").await;
    let msg = b
        .until(
            "the measure's problem",
            "return document.getElementById('err-measures').textContent",
        )
        .await;
    assert!(msg.as_str().unwrap().contains("porosity_apparent"), "the names offered: {msg}");
    assert_eq!(b.eval("return location.pathname").await, "/");
    b.type_into("#f-measures", "porosity_apparent coordination_mean").await;
    b.click("#submit").await;

    // The study page, its jobs held at the gate: the first point running with progress.
    let path = b.until("the study page", ON_STUDY_PAGE).await;
    let id = path.as_str().unwrap().trim_start_matches("/studies/").to_string();
    b.until("two points, the first running with progress", "const r = document.querySelectorAll('#study-points tbody tr'); return r.length === 2 && r[0].dataset.status === 'running' && r[0].querySelector('progress').value > 0 && r[1].dataset.status === 'accepted' && document.getElementById('study-progress').value > 0").await;
    let links = b.eval("return [...document.querySelectorAll('#study-points tbody tr')].map(tr => tr.querySelectorAll('a[data-job]').length)").await;
    assert_eq!(links, json!([2, 2]), "a link a seed");
    assert!(b.text("#study-progress-text").await.contains("of 4 jobs done"));
    b.find("#study-cancel").await;
    gate.open();

    // Successful: the table is study.json's, cell for cell.
    b.until("successful, with its table", "return document.querySelector('#study-status [data-status=successful]') && document.querySelectorAll('#study-table tbody tr').length").await;
    let served: Value = app.get_json(&format!("/studies/{id}/results/study.json")).await;
    let shown = b.eval(TABLE).await;
    let columns: Vec<&str> =
        served["columns"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert_eq!(shown["columns"], json!(columns));
    assert_eq!(columns[0], "/adhesion/gap_nm", "the column named by the pointer");
    assert!(columns.contains(&"coordination_mean_mean"), "{columns:?}");
    let rows = served["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(shown["rows"].as_array().unwrap().len(), 2, "{shown}");
    for (row, cells) in rows.iter().zip(shown["rows"].as_array().unwrap()) {
        for (c, cell) in columns.iter().zip(cells.as_array().unwrap()) {
            let want = &row[*c];
            match (want, cell[0].as_str()) {
                (Value::Number(x), Some(v)) => {
                    assert_eq!(v.parse::<f64>().unwrap(), x.as_f64().unwrap(), "{c}: {cell}");
                    let text: f64 = cell[1].as_str().unwrap().parse().unwrap();
                    let x = x.as_f64().unwrap();
                    assert!((text - x).abs() <= 5e-4 * x.abs(), "{c}: {text} shown for {x}");
                }
                (Value::Null, Some("null")) => assert_eq!(cell[1], "–"),
                (Value::Array(a), None) if *c == "seeds" => {
                    let seeds: Vec<String> = a.iter().map(Value::to_string).collect();
                    assert_eq!(cell[1], seeds.join(" "));
                }
                (Value::Array(a), None) if *c == "jobs" => {
                    let short: Vec<String> =
                        a.iter().map(|j| j.as_str().unwrap()[..8].to_string()).collect();
                    assert_eq!(cell[1], short.join(" "));
                }
                _ => panic!("{c}: {want} shown as {cell}"),
            }
        }
    }
    assert_eq!(rows[0]["/adhesion/gap_nm"], 50.0);
    assert_eq!(rows[1]["/adhesion/gap_nm"], 100.0);
    // The points table now names each point's value; every job is successful.
    let values = b.eval("return [...document.querySelectorAll('#study-points .point-value')].map(td => td.textContent)").await;
    assert_eq!(values, json!(["50", "100"]));
    let statuses = b.eval("return [...document.querySelectorAll('#study-points a[data-job]')].map(a => a.dataset.status)").await;
    assert_eq!(statuses, json!(vec!["successful"; 4]));
    // The plot loaded; the downloads are the grid's (no fit.json); no Cancel once finished.
    b.until("the plot", "const i = document.getElementById('study-figure'); return i && i.complete && i.naturalWidth > 0").await;
    let hrefs = b.eval("return [...document.querySelectorAll('#study-downloads a')].map(a => a.getAttribute('href'))").await;
    let want: Vec<String> = ["study.csv", "study.json", "figures/study.svg", "figures/study.png"]
        .iter()
        .map(|f| format!("/studies/{id}/results/{f}"))
        .collect();
    assert_eq!(hrefs, json!(want));
    assert_eq!(b.eval("return document.getElementById('study-cancel')").await, Value::Null);

    // A job link of the second point opens that job's page: a job run at 100 nm.
    let job_id = rows[1]["jobs"][1].as_str().unwrap().to_string();
    b.click(&format!("#study-table a[data-job='{job_id}']")).await;
    b.until("the job page, successful", &format!("return location.pathname === '/jobs/{job_id}' && document.querySelector('#job-status [data-status=successful]') !== null")).await;
    let ran: Value = app.get_json(&format!("/jobs/{job_id}/results/job")).await;
    assert_eq!(ran["adhesion"]["gap_nm"], 100.0, "{ran}");
    assert_eq!(ran["particles"], 300, "{ran}");
    b.assert_no_console_errors(&[422]).await;
    drop(b);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_on_the_study_page_dismisses_every_point() {
    let Some(b) = Browser::start().await else { return };
    let gate = Gate::default();
    let app = spawn_app_with(|_| {}, Some(gate.runner())).await;
    let study = json!({"base": job(200, 1), "seeds": 1,
                       "vary": [{"field": "/particles", "from": 100, "to": 300, "steps": 3}]});
    let r = app.post_json("/studies", &study).await;
    assert_eq!(r.status(), 201);
    let id = r.json::<Value>().await.unwrap()["studyID"].as_str().unwrap().to_string();
    b.goto(&app.url(&format!("/studies/{id}"))).await;
    b.until("three points, one running", "const r = [...document.querySelectorAll('#study-points tbody tr')]; return r.length === 3 && r.filter(t => t.dataset.status === 'running').length === 1").await;
    b.click("#study-cancel").await;
    b.until("dismissed, with the message", "return document.querySelector('#study-status [data-status=dismissed]') !== null && document.getElementById('study-problem').textContent.includes('dismissed by request')").await;
    let doc = app.get_json(&format!("/studies/{id}")).await;
    assert_eq!(doc["status"], "dismissed", "{doc}");
    assert_eq!(doc["jobs"]["dismissed"], 3, "every point dismissed: {doc}");
    b.until("every point dismissed on the page", "const r = [...document.querySelectorAll('#study-points tbody tr')]; return r.length === 3 && r.every(t => t.dataset.status === 'dismissed')").await;
    assert_eq!(b.eval("return document.getElementById('study-cancel')").await, Value::Null);
    b.assert_no_console_errors(&[]).await;
    drop(b);
    gate.open();
    app.shutdown().await;
}
