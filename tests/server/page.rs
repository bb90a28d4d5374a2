//! The web page over HTTP: content negotiation (the page for a browser, JSON for everyone
//! else), the versioned assets (strong ETags, a year's caching, gzip variants), the
//! preview endpoint, the binary packing and its subsets, the job as run, and what is open
//! when tokens are configured. The page itself in a real browser is in `browser.rs`.

use crate::support::Service;
use crate::support::{
    assert_problem, job, reference_run, schema::assert_valid, spawn_app, spawn_app_with,
};
use serde_json::Value;
use std::io::Read;

const CHROMIUM_ACCEPT: &str = "text/html,application/xhtml+xml,application/xml;q=0.9,image/avif,\
                               image/webp,image/apng,*/*;q=0.8,application/signed-exchange;v=b3;q=0.7";
const PRESET_904L: &str = include_str!("../../configs/jobs/paper-904L-16um.json");

/// The asset base the shell names (`/assets/{VERSION}`).
pub fn asset_base(shell: &str) -> String {
    let at = shell.find("/assets/").expect("the shell names its assets");
    let rest = &shell[at..];
    let end = rest.find("/style.css").expect("the style sheet");
    rest[..end].to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn browsers_get_the_page_and_api_clients_json() {
    let app = spawn_app().await;
    let id = app.submit(&job(50, 1)).await;
    let get = |path: String, accept: &'static str| {
        app.client.get(app.url(&path)).header("accept", accept).send()
    };
    for path in
        ["/".to_string(), "/jobs".into(), format!("/jobs/{id}"), "/jobs?status=running".into()]
    {
        let r = get(path.clone(), CHROMIUM_ACCEPT).await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
        assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8", "{path}");
        assert_eq!(r.headers()["cache-control"], "no-cache");
        assert!(r.headers().get_all("vary").iter().any(|v| v == "accept"), "{path}");
        let html = r.text().await.unwrap();
        assert!(html.starts_with("<!doctype html>"), "{path}");
        let base = asset_base(&html);
        assert!(html.contains(&format!("src=\"{base}/app.js\"")), "{html}");
        assert!(html.contains(&format!("\"three\": \"{base}/vendor/three/three.module.js\"")));
    }
    // API clients: exactly the JSON of before.
    for accept in ["*/*", "application/json", "application/json, text/html"] {
        let r = get("/".into(), accept).await.unwrap();
        assert_eq!(r.headers()["content-type"], "application/json", "{accept}");
        let doc: Value = r.json().await.unwrap();
        assert_valid("LandingPage", &doc);
        let r = get(format!("/jobs/{id}"), accept).await.unwrap();
        assert!(r.headers().get_all("vary").iter().any(|v| v == "accept"));
        assert_valid("StatusInfo", &r.json().await.unwrap());
    }
    let r = app.client.get(app.url("/jobs")).send().await.unwrap();
    assert_valid("JobList", &r.json().await.unwrap());
    // ?f= decides, whatever Accept says; f=json reaches the handler without its f.
    let r = get(format!("/jobs/{id}?f=json"), CHROMIUM_ACCEPT).await.unwrap();
    assert_valid("StatusInfo", &r.json().await.unwrap());
    let r = get("/jobs?f=json&limit=1".into(), CHROMIUM_ACCEPT).await.unwrap();
    let list: Value = r.json().await.unwrap();
    assert_eq!(list["jobs"].as_array().unwrap().len(), 1);
    let r = get("/jobs?f=html".into(), "*/*").await.unwrap();
    assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8");
    assert_problem(get("/?f=xml".into(), "*/*").await.unwrap(), 400, "bad-request").await;
    // An unknown job's page is the shell with the API's 404 (the page shows the problem it
    // reads); its JSON is the 404 problem. A query the list refuses is a 400 either way.
    let unknown = "/jobs/0193a000-0000-7000-8000-000000000000";
    let r = get(unknown.into(), CHROMIUM_ACCEPT).await.unwrap();
    assert_eq!(r.status(), 404);
    assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8");
    assert!(r.text().await.unwrap().starts_with("<!doctype html>"));
    let r = get("/jobs?after=not-a-uuid".into(), CHROMIUM_ACCEPT).await.unwrap();
    assert_eq!(r.status(), 400);
    assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8");
    assert_problem(get("/jobs?after=not-a-uuid".into(), "*/*").await.unwrap(), 400, "bad-request")
        .await;
    assert_problem(get(unknown.into(), "*/*").await.unwrap(), 404, "no-such-job").await;
    // A study's page likewise (`/studies/{id}`; its events and results are not pages).
    let unknown = "/studies/0193a000-0000-7000-8000-000000000000";
    let r = get(unknown.into(), CHROMIUM_ACCEPT).await.unwrap();
    assert_eq!(r.status(), 404);
    assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8");
    assert_problem(get(unknown.into(), "*/*").await.unwrap(), 404, "no-such-study").await;
    let r = get(format!("{unknown}/results"), CHROMIUM_ACCEPT).await.unwrap();
    assert_ne!(r.headers()["content-type"], "text/html; charset=utf-8");
    // Other resources are not negotiated: DELETE, results and discovery stay JSON.
    let r = get("/processes".into(), CHROMIUM_ACCEPT).await.unwrap();
    assert_eq!(r.headers()["content-type"], "application/json");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn assets_are_versioned_with_strong_etags_and_cached_for_a_year() {
    let app = spawn_app().await;
    let shell = app.client.get(app.url("/?f=html")).send().await.unwrap().text().await.unwrap();
    let base = asset_base(&shell);
    let version = base.trim_start_matches("/assets/");
    assert_eq!(version.len(), 16, "{base}");
    for (path, ty) in [
        ("app.js", "text/javascript; charset=utf-8"),
        ("style.css", "text/css; charset=utf-8"),
        ("vendor/three/three.core.js", "text/javascript; charset=utf-8"),
        ("vendor/three/addons/controls/OrbitControls.js", "text/javascript; charset=utf-8"),
        ("vendor/three/LICENSE", "text/plain; charset=utf-8"),
        ("presets.json", "application/json"),
        ("palette.js", "text/javascript; charset=utf-8"),
    ] {
        let url = app.url(&format!("{base}/{path}"));
        let r = app.client.get(&url).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
        assert_eq!(r.headers()["content-type"], ty, "{path}");
        assert_eq!(r.headers()["cache-control"], "public, max-age=31536000, immutable");
        assert!(!r.headers().contains_key("content-encoding"), "{path}: identity unless asked");
        let tag = r.headers()["etag"].to_str().unwrap().to_string();
        assert!(tag.starts_with('"') && tag.len() == 18, "strong: {tag}");
        let plain = r.bytes().await.unwrap();
        let r = app.client.get(&url).header("if-none-match", &tag).send().await.unwrap();
        assert_eq!(r.status(), 304, "{path}");
        // The gzip variant: its own strong tag, the same bytes once decompressed.
        let r = app.client.get(&url).header("accept-encoding", "gzip, br").send().await.unwrap();
        assert_eq!(r.headers()["content-encoding"], "gzip", "{path}");
        assert_eq!(r.headers()["vary"], "accept-encoding");
        let gz_tag = r.headers()["etag"].to_str().unwrap().to_string();
        assert!(gz_tag.starts_with('"') && gz_tag != tag, "{gz_tag}");
        let gz = r.bytes().await.unwrap();
        assert!(gz.len() < plain.len());
        let mut unzipped = Vec::new();
        flate2::read::GzDecoder::new(&gz[..]).read_to_end(&mut unzipped).unwrap();
        assert!(unzipped == plain, "{path}: gzip variant differs");
    }
    let three =
        std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/web/vendor/three/three.core.js"))
            .unwrap();
    let served =
        app.get(&format!("{base}/vendor/three/three.core.js")).await.bytes().await.unwrap();
    assert!(served == three, "the vendored file, byte for byte");
    let presets: Value = app.get(&format!("{base}/presets.json")).await.json().await.unwrap();
    let first = &presets["presets"][0];
    assert_eq!(first["name"], "paper-904L-16um");
    assert_eq!(first["job"], serde_json::from_str::<Value>(PRESET_904L).unwrap());
    // The 3D view's colour maps, made from the figures' (src/figures/style.rs): viridis at
    // the figures' nine stops, from its dark purple to its yellow.
    let palette = app.get(&format!("{base}/palette.js")).await.text().await.unwrap();
    let line = palette.lines().find(|l| l.starts_with("export const VIRIDIS = ")).unwrap();
    let stops: Vec<[u8; 3]> = serde_json::from_str(
        line.trim_start_matches("export const VIRIDIS = ").trim_end_matches(';'),
    )
    .unwrap();
    assert_eq!(stops.len(), 9, "{palette}");
    assert_eq!((stops[0], stops[8]), ([68, 1, 84], [253, 231, 37]));
    let viewer = app.get(&format!("{base}/viewer.js")).await.text().await.unwrap();
    assert!(viewer.contains("from './palette.js'"), "the viewer's colours are the palette's");
    // Another build's version, or no such file: 404 no-such-asset, naming where they are.
    let r = app.get("/assets/0000000000000000/app.js").await;
    let p = assert_problem(r, 404, "no-such-asset").await;
    assert!(p["detail"].as_str().unwrap().contains(&base), "{p}");
    assert_problem(app.get(&format!("{base}/nope.js")).await, 404, "no-such-asset").await;
    assert_problem(app.get(&format!("{base}/../Cargo.toml")).await, 404, "").await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_tokens_the_shell_and_assets_are_open_and_the_api_is_not() {
    let app = spawn_app_with(|s| s.auth_tokens = vec!["s3cret".into()], None).await;
    let r =
        app.client.get(app.url("/jobs")).header("accept", CHROMIUM_ACCEPT).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let base = asset_base(&r.text().await.unwrap());
    assert_eq!(app.get(&format!("{base}/app.js")).await.status(), 200);
    // The same paths as JSON, and every API call, still need the token.
    let r = app.get("/jobs").await;
    assert_problem(r, 401, "unauthorized").await;
    let r =
        app.client.post(app.url("/processes/deposition/preview")).json(&job(10, 1)).send().await;
    assert_problem(r.unwrap(), 401, "unauthorized").await;
    let r = app.post_as("/processes/deposition/preview", "s3cret", &job(10, 1)).await;
    assert_eq!(r.status(), 200);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_preview_answers_problems_curves_and_the_estimate() {
    let app = spawn_app().await;
    let preview = |body: String| {
        app.client
            .post(app.url("/processes/deposition/preview"))
            .header("content-type", "application/json")
            .body(body)
            .send()
    };
    let r = preview(PRESET_904L.to_string()).await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["cache-control"], "no-store");
    let p: Value = r.json().await.unwrap();
    assert_valid("Preview", &p);
    assert_eq!(p["valid"], true, "{p}");
    assert_eq!(p["psd"]["d_um"].as_array().unwrap().len(), 121);
    let e = &p["estimate"];
    assert_eq!(e["spheres_is_estimate"], true);
    // The estimate is the status document's `total` for the same job.
    let id = app.submit(&serde_json::from_str(PRESET_904L).unwrap()).await;
    let doc = app.status(&id).await;
    assert_eq!(doc["total"], e["spheres"]);
    assert_eq!(
        app.client.delete(app.url(&format!("/jobs/{id}"))).send().await.unwrap().status(),
        200
    );

    // The problems a 422 lists, with their pointers, and the curves all the same.
    let mut bad: Value = serde_json::from_str(PRESET_904L).unwrap();
    bad["box"]["x_um"] = 10.into();
    let p: Value = preview(bad.to_string()).await.unwrap().json().await.unwrap();
    assert_valid("Preview", &p);
    assert_eq!(p["valid"], false);
    assert_eq!(p["problems"][0]["pointer"], "/box/x_um");
    assert!(p["psd"]["d_um"].is_array() && p["estimate"].is_null());
    let r = app.post_job(&bad).await;
    let doc = assert_problem(r, 422, "invalid-job").await;
    assert_eq!(doc["errors"], p["problems"], "the same problems as a submission");

    assert_problem(preview("{not json".into()).await.unwrap(), 400, "malformed-json").await;
    let r = app.client.post(app.url("/processes/deposition/preview")).body("{}").send().await;
    assert_problem(r.unwrap(), 415, "unsupported-media-type").await;
    app.shutdown().await;
}

/// One record of a `packing.f32`: x, y, z, r, rest, contacts.
type Record = (f32, f32, f32, f32, u8, u16);

/// The records of a `packing.f32` body, with its header.
fn read_f32(body: &[u8]) -> (Value, Vec<Record>) {
    assert_eq!(&body[..4], b"PBF1");
    let h = u32::from_le_bytes(body[4..8].try_into().unwrap()) as usize;
    assert_eq!(h % 4, 0);
    let header: Value = serde_json::from_slice(&body[8..8 + h]).unwrap();
    let f = |b: &[u8]| f32::from_le_bytes(b.try_into().unwrap());
    let recs = body[8 + h..]
        .chunks(20)
        .map(|r| {
            assert_eq!(r.len(), 20);
            (
                f(&r[0..4]),
                f(&r[4..8]),
                f(&r[8..12]),
                f(&r[12..16]),
                r[16],
                u16::from_le_bytes([r[18], r[19]]),
            )
        })
        .collect();
    (header, recs)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_packing_is_the_csv_in_float32_and_max_gives_every_kth_sphere() {
    let app = spawn_app().await;
    let spec = job(400, 11);
    let id = app.submit(&spec).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    let reference = reference_run(&spec, 11);
    let csv = std::fs::read_to_string(reference.path().join("packing.csv")).unwrap();
    let rows: Vec<Vec<String>> =
        csv.lines().skip(1).map(|l| l.split(',').map(String::from).collect()).collect();

    let r = app.get(&format!("/jobs/{id}/results/packing?f=f32")).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/octet-stream");
    assert_eq!(r.headers()["content-disposition"], format!("attachment; filename=\"{id}.f32\""));
    let body = r.bytes().await.unwrap();
    let (header, recs) = read_f32(&body);
    assert_eq!(
        (header["spheres"].as_u64(), header["bed_spheres"].as_u64()),
        (Some(400), Some(400))
    );
    assert_eq!(header["stride"], 1);
    assert_eq!(header["rest_kinds"], serde_json::json!(["floor", "three", "stuck", "two", "hang"]));
    assert_eq!(recs.len(), rows.len());
    let kinds: Vec<&str> =
        header["rest_kinds"].as_array().unwrap().iter().map(|k| k.as_str().unwrap()).collect();
    for (rec, row) in recs.iter().zip(&rows) {
        let v = |k: usize| row[k].parse::<f64>().unwrap() as f32;
        assert_eq!((rec.0, rec.1, rec.2, rec.3), (v(1), v(2), v(3), v(4)), "{row:?}");
        assert_eq!(kinds[rec.4 as usize], row[5]);
        assert_eq!(rec.5.to_string(), row[6]);
    }
    // The command line writes the same file.
    let dir = reference.path().to_str().unwrap().to_string();
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_powderbed"))
        .args(["export", &dir, "--format", "f32"])
        .status()
        .unwrap();
    assert!(st.success());
    assert!(std::fs::read(reference.path().join("packing.f32")).unwrap() == body);

    // At most 100: every 4th sphere, with a strong tag and its length.
    let url = format!("/jobs/{id}/results/packing?f=f32&max=100");
    let r = app.get(&url).await;
    let tag = r.headers()["etag"].to_str().unwrap().to_string();
    assert!(tag.starts_with('"'), "{tag}");
    let len: usize = r.headers()["content-length"].to_str().unwrap().parse().unwrap();
    let sub = r.bytes().await.unwrap();
    assert_eq!(sub.len(), len);
    let (h2, recs2) = read_f32(&sub);
    assert_eq!(
        (h2["spheres"].as_u64(), h2["bed_spheres"].as_u64(), h2["stride"].as_u64()),
        (Some(100), Some(400), Some(4))
    );
    assert_eq!(recs2.len(), 100);
    for (k, r) in recs2.iter().enumerate() {
        assert_eq!(r, &recs[4 * k]);
    }
    let r = app.client.get(app.url(&url)).header("if-none-match", &tag).send().await.unwrap();
    assert_eq!(r.status(), 304);
    let (h3, recs3) = read_f32(
        &app.get(&format!("/jobs/{id}/results/packing?f=f32&max=399")).await.bytes().await.unwrap(),
    );
    assert_eq!((h3["spheres"].as_u64(), h3["stride"].as_u64()), (Some(200), Some(2)));
    assert_eq!(recs3[199], recs[398]);
    let all =
        app.get(&format!("/jobs/{id}/results/packing?f=f32&max=1000")).await.bytes().await.unwrap();
    assert!(all == body, "max above the bed: the whole file");
    for bad in ["f=f32&max=0", "f=f32&max=x", "f=csv&max=10", "max=10"] {
        let r = app.get(&format!("/jobs/{id}/results/packing?{bad}")).await;
        assert_problem(r, 400, "bad-request").await;
    }
    // The job as it ran: the run directory's job.json, which reruns to the same bed.
    let r = app.get(&format!("/jobs/{id}/results/job")).await;
    assert_eq!(r.status(), 200);
    let served = r.bytes().await.unwrap();
    assert!(served == std::fs::read(reference.path().join("job.json")).unwrap());
    let doc: Value = app.get(&format!("/jobs/{id}/results")).await.json().await.unwrap();
    assert_valid("Results", &doc);
    let hrefs: Vec<&str> =
        doc["links"].as_array().unwrap().iter().map(|l| l["href"].as_str().unwrap()).collect();
    assert!(hrefs.contains(&format!("/jobs/{id}/results/packing?f=f32").as_str()));
    assert!(hrefs.contains(&format!("/jobs/{id}/results/job").as_str()));
    app.shutdown().await;
}
