//! The web page in a real browser: headless Chromium over WebDriver (`support::browser`)
//! against the service on a free port. Each test is one browser session and asserts what a
//! person would see; each ends by checking that the page logged no console error. Without
//! the Debian packages chromium and chromium-driver, each says SKIPPED on stderr and passes
//! (fails, under `POWDERBED_REQUIRE_FIXTURES=1`).
//!
//! The docs' screenshots and the viewer's frame rate with 10^6 spheres are examples, not
//! tests (they assert nothing): `examples/page_screenshots.rs`, `examples/viewer_frame_rate.rs`.

use crate::support::Service;
use crate::support::browser::{Browser, distinct_colours};
use crate::support::{job, runners::Gate, spawn_app, spawn_app_with};
use serde_json::Value;
use std::time::Instant;

/// Every form control has a label (a <label for>, a wrapping label or an aria-label), and
/// the page does not scroll sideways.
const ACCESSIBLE: &str = r#"
  const unlabelled = [...document.querySelectorAll('input, select, textarea, button')]
    .filter((e) => !e.hidden && e.type !== 'hidden')
    .filter((e) => !(e.labels && e.labels.length) && !e.getAttribute('aria-label')
      && !e.getAttribute('aria-labelledby') && !(e.tagName === 'BUTTON' && e.textContent.trim()))
    .map((e) => e.id || e.outerHTML.slice(0, 80));
  return {unlabelled, overflow: document.documentElement.scrollWidth - innerWidth};
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_904l_preset_runs_from_the_form_to_its_figures_and_3d_view() {
    let Some(mut b) = Browser::start().await else { return };
    let app = spawn_app().await;
    b.goto(&app.url("/")).await;
    // The form opens filled with a valid job (the first preset), its preview from the server.
    b.until(
        "the preview of the opening preset",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.'",
    )
    .await;
    assert!(b.text("#pv-spheres").await.starts_with("about "), "a layer-height job");
    assert_eq!(b.eval("return document.querySelector('#f-psd-kind').value").await, "lognormal");
    let a: Value = b.eval(ACCESSIBLE).await;
    assert_eq!(a["unlabelled"], serde_json::json!([]), "every control has a label");
    assert!(a["overflow"].as_i64().unwrap() <= 0, "no sideways scroll at 1280 px: {a}");
    // Keyboard: the preset buttons and the form's fields are reachable in tab order.
    let focusable = b.eval("return [...document.querySelectorAll('#job-form input, #job-form select, #job-form button')].filter(e => !e.closest('[hidden]') && e.tabIndex >= 0).length").await;
    assert!(focusable.as_u64().unwrap() >= 12, "{focusable}");

    // A narrow window: still one column, nothing off screen.
    b.resize(420, 800).await;
    let a: Value = b.eval(ACCESSIBLE).await;
    assert!(a["overflow"].as_i64().unwrap() <= 0, "no sideways scroll at 420 px: {a}");
    b.resize(1280, 800).await;

    // A wrong field: submitted, refused with a 422, its message beside the field.
    b.type_into("#f-box-x_um", "10").await;
    b.click("#submit").await;
    let msg = b
        .until("the box's message", "return document.getElementById('err-box-x_um').textContent")
        .await;
    assert!(msg.as_str().unwrap().contains("must exceed 4 d_max"), "{msg}");
    assert_eq!(
        b.eval("return document.getElementById('f-box-x_um').getAttribute('aria-invalid')").await,
        "true"
    );
    assert_eq!(b.eval("return location.pathname").await, "/", "a refused job stays on the form");
    assert_eq!(
        b.eval("return document.activeElement.id").await,
        "f-box-x_um",
        "focus on the field"
    );

    // The 904L preset, one click, then run.
    b.click("[data-preset='paper-904L-16um']").await;
    b.until("the preset's preview", "return document.getElementById('pv-valid')?.textContent === 'Ready to run.' && document.getElementById('err-box-x_um').textContent === ''").await;
    b.click("#submit").await;
    let path = b
        .until(
            "the job page",
            "return /^\\/jobs\\/[0-9a-f-]{36}$/.test(location.pathname) && location.pathname",
        )
        .await;
    let id = path.as_str().unwrap().trim_start_matches("/jobs/").to_string();
    b.find("#job-progress").await;
    // Progress seen on the way (from the event stream), then 100 % and successful.
    let t = Instant::now();
    b.until("100 % and successful", "return document.getElementById('job-progress').value === 100 && document.querySelector('#job-status [data-status=successful]') !== null").await;
    let done_after = t.elapsed();
    let text = b.text("#progress-text").await;
    assert!(text.starts_with("100 %"), "{text}");
    let status = app.status(&id).await;
    assert_eq!(status["status"], "successful");
    assert!(
        text.contains(&format!("{} of", status["placed"].as_u64().map(fmt_int).unwrap())),
        "{text}"
    );

    // The summary, then every figure loaded (each image has a natural width).
    let porosity = b.text("#sum-porosity-bulk").await;
    assert!(porosity.ends_with(" %"), "{porosity}");
    b.until_figures("seven figures, each loaded", 7).await;
    let downloads = b.eval("return [...document.querySelectorAll('#downloads a')].map(a => a.getAttribute('href'))").await;
    for f in ["csv", "json", "vtp", "lammps", "xyz", "f32"] {
        let href = format!("/jobs/{id}/results/packing?f={f}");
        assert!(
            downloads.as_array().unwrap().iter().any(|h| h == href.as_str()),
            "{f}: {downloads}"
        );
    }
    let curl = b.text("#curl-lines").await;
    assert!(curl.contains(&format!("/jobs/{id}/results/job -o job.json")), "{curl}");
    b.until(
        "the job's JSON",
        "return document.getElementById('job-spec')?.textContent.includes('\"seed\": 42')",
    )
    .await;

    // The 3D view draws: a screenshot of its canvas is not one colour.
    b.until("the viewer", "return window.powderbedViewer && powderbedViewer.frames > 0 && document.getElementById('viewer-note').textContent.startsWith('Showing all')").await;
    let png = b.screenshot("#viewer-canvas canvas").await;
    let colours = distinct_colours(&png, 1000);
    assert!(colours > 50, "the canvas shows {colours} colours");
    b.find("#viewer-color").await.select_by_value("rest").await.unwrap();
    b.until(
        "the rest-kind legend",
        "return document.getElementById('viewer-legend').textContent.includes('three (')",
    )
    .await;
    let spheres = b.eval("return powderbedViewer.data.n").await;
    println!(
        "page: 904L preset, {spheres} spheres, successful {:.1} s after the job page opened",
        done_after.as_secs_f64()
    );
    b.assert_no_console_errors(&[422]).await;
    drop(b);
    app.shutdown().await;
}

/// The spread 904L preset, made small (80 x 80 um, 2 layers): the form's spread fieldset
/// from the schema, the bed's layer height hidden, the job submitted with its `spread` and
/// run; the job page's layer table (one row a layer) and the `layers` figure.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_spread_preset_runs_to_its_layer_table_and_layers_figure() {
    let Some(b) = Browser::start().await else { return };
    let app = spawn_app().await;
    b.goto(&app.url("/")).await;
    b.until(
        "the form",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.'",
    )
    .await;
    // Off by default: no spread fields, the layer height shown.
    let off = b.eval("return [document.getElementById('spread-on').checked, document.getElementById('spread-fields').hidden, document.getElementById('f-box-z_um').closest('.field').hidden]").await;
    assert_eq!(off, serde_json::json!([false, true, false]));
    // The fields and their bounds come from the served schema.
    let fields = b.eval("return [...document.querySelectorAll('#spread-fields input[type=number]')].map(i => [i.id, i.min, i.max])").await;
    let ids: Vec<&str> =
        fields.as_array().unwrap().iter().map(|f| f[0].as_str().unwrap()).collect();
    for f in ["layer_um", "layers", "first_gap_um", "solid_fraction", "overfill_um"] {
        assert!(ids.contains(&format!("f-spread-{f}").as_str()), "{f}: {fields}");
    }
    let layers = fields.as_array().unwrap().iter().find(|f| f[0] == "f-spread-layers").unwrap();
    assert_eq!((layers[1].as_str(), layers[2].as_str()), (Some("1"), Some("10000")), "{layers}");
    let strike = b
        .eval("return [...document.querySelectorAll('#f-spread-strike option')].map(o => o.value)")
        .await;
    assert_eq!(strike, serde_json::json!(["top", "centre"]));

    b.click("[data-preset='spread-904L-30um']").await;
    let on = b.eval("return [document.getElementById('spread-on').checked, document.getElementById('spread-fields').hidden, document.getElementById('f-box-z_um').closest('.field').hidden, document.getElementById('f-box-z_um').value, document.getElementById('f-spread-layer_um').value, document.getElementById('f-spread-melt').checked]").await;
    assert_eq!(on, serde_json::json!([true, false, true, "", "30", true]));
    b.type_into("#f-box-x_um", "80").await;
    b.type_into("#f-box-y_um", "80").await;
    b.type_into("#f-spread-layers", "2").await;
    b.until(
        "the preview",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.'",
    )
    .await;
    b.click("#submit").await;
    let path = b
        .until(
            "the job page",
            "return /^\\/jobs\\/[0-9a-f-]{36}$/.test(location.pathname) && location.pathname",
        )
        .await;
    let id = path.as_str().unwrap().trim_start_matches("/jobs/").to_string();
    b.until(
        "successful",
        "return document.querySelector('#job-status [data-status=successful]') !== null",
    )
    .await;
    // The job ran as a spread job, without a layer height.
    let ran: Value = app.get(&format!("/jobs/{id}/results/job")).await.json().await.unwrap();
    assert_eq!(ran["spread"]["layer_um"], 30.0, "{ran}");
    assert_eq!(ran["spread"]["layers"], 2, "{ran}");
    assert!(ran["box"].get("z_um").is_none(), "{ran}");

    // The layer table: one row a layer, when the service serves it (GET .../results/layers).
    let served = app.get(&format!("/jobs/{id}/results/layers")).await.status() == 200;
    if served {
        let rows = b.until("the layer table", "const r = document.querySelectorAll('#layers-table tbody tr'); return r.length > 0 && r.length").await;
        assert_eq!(rows, 2);
        let first = b.eval("return [...document.querySelectorAll('#layers-table tbody tr:first-child td')].map(td => td.textContent)").await;
        assert_eq!(first[0], "1", "{first}");
    } else {
        eprintln!(
            "the service has no GET /jobs/{{id}}/results/layers: the table's absence is checked instead"
        );
        b.until("the note", "return document.getElementById('layers-missing') !== null").await;
    }
    assert!(b.text("#spread-facts").await.contains("Effective layer thickness"));
    // Eight figures, the layers figure among them, each loaded.
    b.until("eight figures, each loaded", "const im = [...document.querySelectorAll('#figures img')]; return im.length === 8 && im.every(i => i.complete && i.naturalWidth > 0) && im.some(i => i.dataset.figure === 'layers')").await;
    b.assert_no_console_errors(if served { &[] } else { &[404] }).await;
    drop(b);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_turns_a_running_job_dismissed() {
    let Some(b) = Browser::start().await else { return };
    let gate = Gate::default();
    let app = spawn_app_with(|_| {}, Some(gate.runner())).await;
    let id = app.submit(&job(1000, 1)).await;
    app.wait_status(&id, "running").await;
    b.goto(&app.url(&format!("/jobs/{id}"))).await;
    b.until("running, with progress from the event stream", "return document.querySelector('#job-status [data-status=running]') !== null && document.getElementById('progress-text').textContent.includes(' of 1,000 spheres')").await;
    b.click("#cancel").await;
    b.until(
        "dismissed",
        "return document.querySelector('#job-status [data-status=dismissed]') !== null",
    )
    .await;
    assert_eq!(app.status(&id).await["status"], "dismissed");
    // The finished job offers delete instead, with a confirmation in the page.
    b.click("#delete").await;
    b.click("#delete-yes").await;
    b.until(
        "the jobs list",
        "return location.pathname === '/jobs' && document.getElementById('jobs-table') !== null",
    )
    .await;
    assert_eq!(app.get(&format!("/jobs/{id}")).await.status(), 404);
    b.assert_no_console_errors(&[]).await;
    drop(b);
    gate.open();
    app.shutdown().await;
}

/// The fields the form shows for the kind chosen: (pointer, required, min, max, label).
const KIND_FIELDS: &str = r#"
  return [...document.querySelectorAll('#psd-fields input')].map((i) => {
    const label = i.labels && i.labels.length ? i.labels[0].textContent : i.getAttribute('aria-label');
    return [i.dataset.pointer, i.required, i.getAttribute('min'), i.getAttribute('max'), label];
  });
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_form_offers_every_psd_kind_of_the_schema_with_its_fields() {
    let Some(b) = Browser::start().await else { return };
    let app = spawn_app().await;
    let process: Value = app.get("/processes/deposition").await.json().await.unwrap();
    let psd = &process["jobSchema"]["properties"]["psd"];
    let kinds = psd["oneOf"].as_array().unwrap();
    b.goto(&app.url("/")).await;
    b.until(
        "the preview of the opening preset",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.'",
    )
    .await;
    // The selector lists the schema's kinds, in its order, by their titles.
    let options = b
        .eval("return [...document.querySelectorAll('#f-psd-kind option')].map(o => [o.value, o.textContent])")
        .await;
    let want: Vec<Value> = kinds
        .iter()
        .map(|k| serde_json::json!([k["properties"]["kind"]["const"], k["title"]]))
        .collect();
    assert_eq!(options, Value::Array(want));
    let basis = b
        .eval("return [...document.querySelectorAll('#f-psd-basis option')].map(o => o.value)")
        .await;
    assert_eq!(basis, kinds[0]["properties"]["basis"]["enum"]);
    let bound = |p: &Value, keys: [&str; 2]| {
        keys.iter()
            .find_map(|k| p.get(*k))
            .map(|v| Value::String(v.to_string()))
            .unwrap_or(Value::Null)
    };
    for k in kinds {
        let name = k["properties"]["kind"]["const"].as_str().unwrap();
        b.find("#f-psd-kind").await.select_by_value(name).await.unwrap();
        assert_eq!(b.text("#psd-kind-about").await, k["description"].as_str().unwrap(), "{name}");
        assert_eq!(
            b.eval("return document.querySelector('#f-psd-basis').closest('.field').hidden").await,
            name == "monodisperse",
            "{name}: the basis is offered for every kind but one diameter"
        );
        let shown: Vec<Value> = b.eval(KIND_FIELDS).await.as_array().unwrap().clone();
        let required: Vec<&str> =
            k["required"].as_array().unwrap().iter().map(|r| r.as_str().unwrap()).collect();
        let mut want = 0;
        for (field, p) in k["properties"].as_object().unwrap() {
            if field == "kind" || field == "basis" {
                continue;
            }
            // Each of the schema's fields, once per row for an array's columns.
            let cells: Vec<(String, &Value, bool)> = if p["type"] == "array" {
                let rows = b
                    .eval(&format!(
                        "return document.querySelectorAll('#rows-{field} tbody tr').length"
                    ))
                    .await;
                assert!(rows.as_u64().unwrap() >= 1, "{name}: rows of {field}");
                let columns = p["items"]["properties"].as_object().unwrap();
                (0..rows.as_u64().unwrap())
                    .flat_map(|i| {
                        columns
                            .iter()
                            .map(move |(c, cp)| (format!("/psd/{field}/{i}/{c}"), cp, false))
                    })
                    .collect()
            } else {
                vec![(format!("/psd/{field}"), p, required.contains(&field.as_str()))]
            };
            for (pointer, p, required) in cells {
                want += 1;
                let f = shown.iter().find(|f| f[0] == pointer.as_str());
                let f = f.unwrap_or_else(|| panic!("{name}: no input for {pointer}: {shown:?}"));
                assert_eq!(f[1], required, "{pointer} required");
                assert_eq!(f[2], bound(p, ["minimum", "exclusiveMinimum"]), "{pointer} min");
                assert_eq!(f[3], bound(p, ["maximum", "exclusiveMaximum"]), "{pointer} max");
                let title = p["title"].as_str().expect("every field has a title");
                assert!(f[4].as_str().unwrap().starts_with(title), "{pointer}: {f:?}");
            }
        }
        assert_eq!(shown.len(), want, "{name}: only the schema's fields: {shown:?}");
    }
    // A kind's fields are what is sent: the lognormal preset's bounds, kept, make a uniform
    // distribution over them.
    b.find("#f-psd-kind").await.select_by_value("uniform").await.unwrap();
    b.until(
        "the uniform preview",
        "return document.getElementById('pv-valid')?.textContent === 'Ready to run.' && document.getElementById('preview').textContent.includes('1 to 16 µm')",
    )
    .await;
    b.assert_no_console_errors(&[]).await;
    drop(b);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refused_delete_is_shown_and_the_page_stays() {
    let Some(b) = Browser::start().await else { return };
    let app = spawn_app().await;
    let id = app.submit(&job(50, 1)).await;
    app.wait_status(&id, "successful").await;
    b.goto(&app.url(&format!("/jobs/{id}"))).await;
    b.until_figures("seven figures, each loaded", 7).await;
    // Removed meanwhile (another tab, a script): the page's DELETE answers 404.
    let r = app.client.delete(app.url(&format!("/jobs/{id}"))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    b.click("#delete").await;
    b.click("#delete-yes").await;
    let shown = b
        .until(
            "the refusal beside the buttons",
            "return document.querySelector('#delete-problem .problem')?.textContent",
        )
        .await;
    let shown = shown.as_str().unwrap();
    assert!(shown.contains("404") && shown.contains("no-such-job"), "{shown}");
    assert_eq!(b.eval("return location.pathname").await, format!("/jobs/{id}"));
    assert_eq!(b.eval("return document.getElementById('delete-yes').disabled").await, false);
    b.assert_no_console_errors(&[404]).await;
    drop(b);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_tokens_the_page_shows_the_401_and_works_once_given_one() {
    let Some(b) = Browser::start().await else { return };
    let app = spawn_app_with(|s| s.auth_tokens = vec!["s3cret".into()], None).await;
    let r = app.post_as("/jobs", "s3cret", &job(3000, 5)).await;
    assert_eq!(r.status(), 201);
    let id = r.json::<Value>().await.unwrap()["jobID"].as_str().unwrap().to_string();
    b.goto(&app.url(&format!("/jobs/{id}"))).await;
    // No token: the 401 problem, and a field for one (not a blank page).
    let problem = b.text("#token-form .problem").await;
    assert!(problem.contains("401 Unauthorized"), "{problem}");
    assert!(problem.contains("Authorization: Bearer"), "{problem}");
    b.type_into("#token", "s3cret").await;
    b.click("#token-submit").await;
    // With it: the job page, its event stream (a streaming fetch with the token) to the end.
    b.until("successful, through the event stream", "return document.querySelector('#job-status [data-status=successful]') !== null && document.getElementById('job-progress').value === 100").await;
    b.until_figures("the figures, fetched with the token", 7).await;
    b.until_viewer("the 3D view").await;
    b.assert_no_console_errors(&[401]).await;
    // The figures' object URLs are revoked once drawn: the images stay, the bytes are freed.
    let urls = b
        .eval_async("Promise.all([...document.querySelectorAll('#figures img')].map(i => fetch(i.src).then(() => 'open: ' + i.src, () => i.src.startsWith('blob:') ? 'revoked' : i.src))).then(done)")
        .await;
    assert_eq!(urls, serde_json::json!(vec!["revoked"; 7]));
    b.console().await; // the revoked URLs' own failed fetches
    // The jobs list in the same tab keeps the token; the header offers to forget it.
    b.goto(&app.url("/jobs?status=successful")).await;
    b.until(
        "the job listed",
        &format!("return document.querySelector('[data-job=\"{id}\"]') !== null"),
    )
    .await;
    assert!(b.text("#auth-state").await.contains("Token set"));
    b.assert_no_console_errors(&[401]).await;
    drop(b);
    app.shutdown().await;
}

fn fmt_int(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
