//! The web page's screenshots in the docs, `docs/img/page-job.png` (the job page of the 904L
//! preset, its summary and figures) and `docs/img/page-viewer.png` (its 3D view, clipped),
//! taken in headless Chromium:
//!
//!     cargo build --release && cargo run --release --example page_screenshots
//!
//! (`docs/img/regenerate.sh` runs it after the figures.) The service runs in this process on
//! a free loopback port with a temporary data directory, its jobs in child processes of the
//! built `target/release/powderbed` (hence the `cargo build` first); the browser is the
//! tests' (`tests/support/browser.rs`: chromedriver and Chromium from the Debian packages
//! chromium and chromium-driver). Without them it says SKIPPED on stderr and writes nothing
//! (under `POWDERBED_REQUIRE_FIXTURES=1` it panics instead).

// The tests' fixtures, as the service's tests use them (tests/api.rs).
#[path = "../tests/support/mod.rs"]
mod support;

use serde_json::Value;
use std::time::Duration;
use support::browser::Browser;
use support::{Service, spawn_app};

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let Some(mut b) = Browser::start().await else { return };
    let app = spawn_app().await;
    let preset: Value =
        serde_json::from_str(include_str!("../configs/jobs/paper-904L-16um.json")).unwrap();
    let id = app.submit(&preset).await;
    app.wait_status(&id, "successful").await;
    b.goto(&app.url(&format!("/jobs/{id}"))).await;
    b.until_figures("the figures", 7).await;
    b.until_viewer("the viewer").await;
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/img");
    b.resize(1280, 1000).await;
    b.eval("window.scrollTo(0, 0)").await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let job_png = docs.join("page-job.png");
    std::fs::write(&job_png, b.client.screenshot().await.unwrap()).unwrap();
    b.eval("document.getElementById('viewer-clip').click(); document.getElementById('viewer').scrollIntoView()").await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let viewer_png = docs.join("page-viewer.png");
    std::fs::write(&viewer_png, b.screenshot("#viewer").await).unwrap();
    println!("wrote {} and {}", job_png.display(), viewer_png.display());
    drop(b);
    app.shutdown().await;
}
