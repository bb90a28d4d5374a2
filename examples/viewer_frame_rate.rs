//! The web page's 3D view with a million spheres in headless Chromium: how long after the
//! job page opens the bed is drawn, the frames per second over 5 s, and the bytes of the
//! packing over the wire (docs/service.md's performance table quotes it). A measurement
//! of minutes on 2 cores (the job alone is 10^6 spheres), not a test:
//!
//!     cargo build --release && cargo run --release --example viewer_frame_rate
//!
//! The service runs in this process on a free loopback port with a temporary data
//! directory, its job in a child process of the built `target/release/powderbed` (hence the
//! `cargo build` first); the browser is the tests' (`tests/support/browser.rs`: chromedriver
//! and Chromium from the Debian packages chromium and chromium-driver, WebGL drawn on the CPU
//! by SwiftShader). Without them it says SKIPPED on stderr and measures nothing (under
//! `POWDERBED_REQUIRE_FIXTURES=1` it panics instead).

// The tests' fixtures, as the service's tests use them (tests/api.rs).
#[path = "../tests/support/mod.rs"]
mod support;

use std::time::{Duration, Instant};
use support::browser::Browser;
use support::{Service, spawn_app};

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let Some(b) = Browser::start().await else { return };
    let app = spawn_app().await;
    let big = serde_json::json!({"psd": {"kind": "monodisperse", "diameter_um": 10},
        "box": {"x_um": 1600, "y_um": 1600}, "particles": 1_000_000, "seed": 1});
    let id = app.submit(&big).await;
    app.wait_status(&id, "successful").await;
    // Script 600 s, page load 60 s, no implicit wait: the packing takes minutes to draw.
    let timeouts = fantoccini::wd::TimeoutConfiguration::new(
        Some(Duration::from_secs(600)),
        Some(Duration::from_secs(60)),
        Some(Duration::from_secs(0)),
    );
    b.client.update_timeouts(timeouts).await.unwrap();
    let t = Instant::now();
    b.goto(&app.url(&format!("/jobs/{id}"))).await;
    b.until_viewer("the viewer").await;
    let shown = t.elapsed();
    let fps = b.eval_async("powderbedViewer.fps(5).then(done)").await;
    let n = b.eval("return powderbedViewer.data.n").await;
    let bytes = b.eval("return performance.getEntriesByType('resource').filter(e => e.name.includes('f=f32')).map(e => e.transferSize)").await;
    println!(
        "viewer: {n} spheres drawn {:.1} s after the page opened; {:.2} frames/s in headless Chromium (SwiftShader on the CPU); packing {bytes} bytes",
        shown.as_secs_f64(),
        fps.as_f64().unwrap_or(0.0)
    );
    drop(b);
    app.shutdown().await;
}
