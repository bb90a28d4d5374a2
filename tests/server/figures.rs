//! The viewer formats and figures over HTTP: made on first request by the built binary,
//! equal to what `powderbed export` and `powderbed figures` write for the same run, cached
//! in the job's directory (a restart keeps them), with ETag, gzip, the problem documents for
//! unknown names and bad options, and result-not-ready for an unfinished job.

use crate::support::Service;
use crate::support::{assert_problem, job, reference_run, runners, schema::assert_valid};
use crate::support::{spawn_app_with, spawn_in, test_settings};
use serde_json::Value;
use std::process::Command;

/// Runs the built binary with `args`, asserting success.
fn powderbed(args: &[&str]) {
    let st = Command::new(env!("CARGO_BIN_EXE_powderbed")).args(args).status().unwrap();
    assert!(st.success(), "powderbed {args:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn formats_and_figures_equal_the_command_line_and_survive_a_restart() {
    let tmp = tempfile::tempdir().unwrap();
    let settings = test_settings(tmp.path());
    let app = spawn_in(settings.clone(), None).await;
    let spec = job(400, 11);
    let id = app.submit(&spec).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");

    // What the command line writes for the same job and seed.
    let reference = reference_run(&spec, 11);
    let dir = reference.path().to_str().unwrap().to_string();
    powderbed(&["export", &dir, "--format", "vtp,lammps,xyz"]);
    powderbed(&["figures", &dir]);
    powderbed(&["figures", &dir, "--only", "view", "--color", "rest", "--azimuth", "-45"]);
    let file = |name: &str| std::fs::read(reference.path().join(name)).unwrap();

    // The results document links to every format and figure.
    let doc: Value = app.get(&format!("/jobs/{id}/results")).await.json().await.unwrap();
    assert_valid("Results", &doc);
    let hrefs: Vec<&str> =
        doc["links"].as_array().unwrap().iter().map(|l| l["href"].as_str().unwrap()).collect();
    for f in ["vtp", "lammps", "xyz"] {
        assert!(hrefs.contains(&format!("/jobs/{id}/results/packing?f={f}").as_str()), "{f}");
    }
    for fig in powderbed::figures::Figure::of_bed(false) {
        for ext in ["svg", "png"] {
            let href = format!("/jobs/{id}/results/figures/{}.{ext}", fig.name());
            assert!(hrefs.contains(&href.as_str()), "{href}");
        }
    }
    // A poured job has no `layers` figure: not linked, and asked for, a 404 that says why.
    assert!(!hrefs.iter().any(|h| h.contains("/figures/layers.")), "{hrefs:?}");
    let r = app.get(&format!("/jobs/{id}/results/figures/layers.svg")).await;
    let doc = assert_problem(r, 404, "no-such-figure").await;
    assert!(doc["detail"].as_str().unwrap().contains("spread jobs only"), "{doc}");
    assert!(!app.data_dir.join(format!("jobs/{id}/figures/layers.svg")).exists());

    for (f, name, ty) in [
        ("vtp", "packing.vtp", "application/xml"),
        ("lammps", "packing.dump", "text/plain; charset=utf-8"),
        ("xyz", "packing.xyz", "text/plain; charset=utf-8"),
    ] {
        let r = app.get(&format!("/jobs/{id}/results/packing?f={f}")).await;
        assert_eq!(r.status(), 200, "{f}");
        assert_eq!(r.headers()["content-type"], ty);
        let ext = name.rsplit('.').next().unwrap();
        assert_eq!(
            r.headers()["content-disposition"],
            format!("attachment; filename=\"{id}.{ext}\"")
        );
        let tag = r.headers()["etag"].to_str().unwrap().to_string();
        assert!(r.bytes().await.unwrap() == file(name), "{f} differs from powderbed export");
        // Cached: the same tag, and 304 on If-None-Match.
        let r = app
            .client
            .get(app.url(&format!("/jobs/{id}/results/packing?f={f}")))
            .header("if-none-match", &tag)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 304);
        assert!(app.data_dir.join(format!("jobs/{id}/{name}")).is_file());
    }
    // gzip as for CSV.
    let r = app
        .client
        .get(app.url(&format!("/jobs/{id}/results/packing?f=xyz")))
        .header("accept-encoding", "gzip")
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-encoding"], "gzip");
    assert!(r.headers()["etag"].to_str().unwrap().starts_with("W/"));

    let list: Value = app.get(&format!("/jobs/{id}/results/figures")).await.json().await.unwrap();
    assert_valid("FigureList", &list);
    assert_eq!(list["figures"].as_array().unwrap().len(), 7);
    assert_eq!(list["figures"][1]["name"], "view");
    assert_eq!(list["figures"][1]["options"], serde_json::json!(["color", "azimuth", "elevation"]));

    // Every figure, both formats: the bytes `powderbed figures DIR` writes.
    let mut tags = Vec::new();
    for fig in powderbed::figures::Figure::of_bed(false) {
        for (ext, ty) in [("svg", "image/svg+xml"), ("png", "image/png")] {
            let r = app.get(&format!("/jobs/{id}/results/figures/{}.{ext}", fig.name())).await;
            assert_eq!(r.status(), 200, "{} {ext}", fig.name());
            assert_eq!(r.headers()["content-type"], ty);
            tags.push(r.headers()["etag"].to_str().unwrap().to_string());
            let want = file(&format!("figures/{}.{ext}", fig.name()));
            assert!(r.bytes().await.unwrap() == want, "{}.{ext} differs", fig.name());
        }
    }
    // Options are cached under their own name.
    let r = app.get(&format!("/jobs/{id}/results/figures/view.png?color=rest&azimuth=-45")).await;
    assert_eq!(r.status(), 200);
    assert!(r.bytes().await.unwrap() == file("figures/view-color=rest-azimuth=-45.png"));
    assert!(
        app.data_dir.join(format!("jobs/{id}/figures/view-color=rest-azimuth=-45.png")).is_file()
    );

    // A restart loses none of them: same files, same tags, nothing redrawn.
    app.shutdown().await;
    let app = spawn_in(settings, None).await;
    let mut k = 0;
    for fig in powderbed::figures::Figure::of_bed(false) {
        for ext in ["svg", "png"] {
            let r = app.get(&format!("/jobs/{id}/results/figures/{}.{ext}", fig.name())).await;
            assert_eq!(r.headers()["etag"].to_str().unwrap(), tags[k], "{}.{ext}", fig.name());
            k += 1;
        }
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_names_bad_options_and_unfinished_jobs_are_problems() {
    let app = spawn_app_with(|_| {}, Some(runners::slow(100_000))).await;
    let slow = app.submit(&job(50, 1)).await;
    app.wait_status(&slow, "running").await;
    for path in ["figures", "figures/view.png", "packing?f=vtp"] {
        let r = app.get(&format!("/jobs/{slow}/results/{path}")).await;
        assert_problem(r, 404, "result-not-ready").await;
    }
    let r = app.get(&format!("/jobs/{slow}/results/figures/pie.svg")).await;
    let doc = assert_problem(r, 404, "no-such-figure").await;
    assert!(doc["detail"].as_str().unwrap().contains("psd, view, section, porosity-x"), "{doc}");
    let r = app.get(&format!("/jobs/{slow}/results/figures/view.gif")).await;
    assert_problem(r, 404, "no-such-figure").await;
    let r = app.get(&format!("/jobs/{slow}/results/packing?f=pdb")).await;
    let doc = assert_problem(r, 400, "bad-request").await;
    assert!(doc["detail"].as_str().unwrap().contains("csv, json, vtp, lammps, xyz"), "{doc}");
    for q in ["color=blue", "elevation=100", "azimuth=east"] {
        let r = app.get(&format!("/jobs/{slow}/results/figures/view.svg?{q}")).await;
        assert_problem(r, 400, "bad-request").await;
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_spread_job_has_the_layers_figure_as_the_command_line_draws_it() {
    let app = spawn_app_with(|_| {}, None).await;
    let spec = serde_json::json!({"psd": {"kind": "uniform", "min_um": 8, "max_um": 12},
        "box": {"x_um": 60, "y_um": 60}, "seed": 3, "spread": {"layer_um": 20, "layers": 2}});
    let id = app.submit(&spec).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    let reference = reference_run(&spec, 3);
    let dir = reference.path().to_str().unwrap().to_string();
    powderbed(&["figures", &dir, "--only", "layers,section"]);

    let list: Value = app.get(&format!("/jobs/{id}/results/figures")).await.json().await.unwrap();
    assert_valid("FigureList", &list);
    let names: Vec<&str> =
        list["figures"].as_array().unwrap().iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(names.len(), 8);
    assert_eq!(names.last(), Some(&"layers"));
    let doc: Value = app.get(&format!("/jobs/{id}/results")).await.json().await.unwrap();
    let linked = doc["links"]
        .as_array()
        .unwrap()
        .iter()
        .any(|l| l["href"].as_str() == Some(&format!("/jobs/{id}/results/figures/layers.png")));
    assert!(linked, "the results link the layers figure");
    for name in ["layers", "section"] {
        for ext in ["svg", "png"] {
            let r = app.get(&format!("/jobs/{id}/results/figures/{name}.{ext}")).await;
            assert_eq!(r.status(), 200, "{name}.{ext}");
            let want = std::fs::read(reference.path().join(format!("figures/{name}.{ext}")));
            assert!(r.bytes().await.unwrap() == want.unwrap(), "{name}.{ext} differs");
        }
    }
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_first_requests_render_once_and_agree() {
    let app = spawn_app_with(|_| {}, None).await;
    let id = app.submit(&job(300, 4)).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    let url = app.url(&format!("/jobs/{id}/results/figures/section.png"));
    let gets = (0..4).map(|_| {
        let (c, u) = (app.client.clone(), url.clone());
        tokio::spawn(async move { c.get(u).send().await.unwrap().bytes().await.unwrap() })
    });
    let bodies: Vec<_> =
        futures_util::future::join_all(gets).await.into_iter().map(Result::unwrap).collect();
    assert!(bodies.iter().all(|b| b == &bodies[0] && b.starts_with(b"\x89PNG")));
    // A plane outside the bed is refused; one inside is drawn under its own name.
    let r = app.get(&format!("/jobs/{id}/results/figures/section.svg?y=500")).await;
    assert_problem(r, 400, "bad-request").await;
    let r = app.get(&format!("/jobs/{id}/results/figures/section.svg?y=20")).await;
    assert_eq!(r.status(), 200);
    assert!(app.data_dir.join(format!("jobs/{id}/figures/section-y=20.svg")).is_file());
    let names: Vec<String> = std::fs::read_dir(app.data_dir.join(format!("jobs/{id}/figures")))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "no temp file left: {names:?}");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_render_is_a_503_that_says_why_and_caches_nothing() {
    // A renderer that fails for figures and exports and runs jobs as the real binary.
    let tmp = tempfile::tempdir().unwrap();
    let exe = tmp.path().join("powderbed-failing-renders");
    std::fs::write(
        &exe,
        format!(
            "#!/bin/sh\ncase \"$1\" in figures|export) echo 'drawing ran out of memory' >&2; exit 3;; esac\nexec {} \"$@\"\n",
            env!("CARGO_BIN_EXE_powderbed")
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
    let app = spawn_app_with(|s| s.worker_exe = exe.clone(), None).await;
    let id = app.submit(&job(100, 2)).await;
    assert_eq!(app.wait_finished(&id).await["status"], "successful");
    for path in ["figures/view.png", "packing?f=vtp"] {
        let r = app.get(&format!("/jobs/{id}/results/{path}")).await;
        assert!(r.headers().contains_key("retry-after"));
        let doc = assert_problem(r, 503, "render-failed").await;
        assert!(doc["detail"].as_str().unwrap().contains("drawing ran out of memory"), "{doc}");
    }
    assert!(!app.data_dir.join(format!("jobs/{id}/figures/view.png")).exists());
    assert!(!app.data_dir.join(format!("jobs/{id}/packing.vtp")).exists());
    // The job's other results are untouched.
    assert_eq!(app.get(&format!("/jobs/{id}/results/packing")).await.status(), 200);
    app.shutdown().await;
}
