//! The web page's assets: every file of `web/` (the ES modules, the style sheet, `three`
//! vendored with its licence) and the job presets of `configs/jobs/`, embedded in the
//! binary at build time, so the page needs no build step and nothing from the network.
//!
//! They are served under one versioned path, `/assets/{VERSION}/{path}`, where `VERSION` is
//! a hash of every asset's path and bytes: a change to any file changes every URL, so each
//! response can be cached for a year (`immutable`). Each file's strong `ETag` is the hash of
//! its bytes; text files also have a gzip variant, compressed once (on the first request)
//! and tagged apart (`"HASH-gz"`), so a strong tag never names two byte streams.
//!
//! Two assets are made here rather than read from `web/`: `presets.json` (the jobs of
//! `configs/jobs/`) and `palette.js` (the figures' colour maps, so that the 3D view and the
//! figures colour alike from one table).
//!
//! Exports: [`assets`] (the table, built once), [`Asset`], [`THREE_VERSION`].

use crate::digest::{FNV_OFFSET, fnv1a};
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::OnceLock;

/// The version of `three` in `web/vendor/three/` (also in its `VERSION` file).
pub const THREE_VERSION: &str = "0.187.0";

/// Every file of `web/` but the HTML shell (`index.html`, a template: `routes::page`).
/// A test checks that this list and the folder agree.
const FILES: &[(&str, &[u8])] = &[
    ("adhesion.js", include_bytes!("../../web/adhesion.js")),
    ("analysis.js", include_bytes!("../../web/analysis.js")),
    ("api.js", include_bytes!("../../web/api.js")),
    ("app.js", include_bytes!("../../web/app.js")),
    ("box.js", include_bytes!("../../web/box.js")),
    ("chart.js", include_bytes!("../../web/chart.js")),
    ("dom.js", include_bytes!("../../web/dom.js")),
    ("fields.js", include_bytes!("../../web/fields.js")),
    ("figures.js", include_bytes!("../../web/figures.js")),
    ("form.js", include_bytes!("../../web/form.js")),
    ("job.js", include_bytes!("../../web/job.js")),
    ("jobs.js", include_bytes!("../../web/jobs.js")),
    ("layers.js", include_bytes!("../../web/layers.js")),
    ("preview.js", include_bytes!("../../web/preview.js")),
    ("psd.js", include_bytes!("../../web/psd.js")),
    ("rows.js", include_bytes!("../../web/rows.js")),
    ("spread.js", include_bytes!("../../web/spread.js")),
    ("study-form.js", include_bytes!("../../web/study-form.js")),
    ("study.js", include_bytes!("../../web/study.js")),
    ("viewer.js", include_bytes!("../../web/viewer.js")),
    ("style.css", include_bytes!("../../web/style.css")),
    ("vendor/three/three.module.js", include_bytes!("../../web/vendor/three/three.module.js")),
    ("vendor/three/three.core.js", include_bytes!("../../web/vendor/three/three.core.js")),
    (
        "vendor/three/addons/controls/OrbitControls.js",
        include_bytes!("../../web/vendor/three/addons/controls/OrbitControls.js"),
    ),
    ("vendor/three/LICENSE", include_bytes!("../../web/vendor/three/LICENSE")),
    ("vendor/three/VERSION", include_bytes!("../../web/vendor/three/VERSION")),
];

/// The presets of `configs/jobs/`: (file stem, title, the job).
const PRESETS: &[(&str, &str, &str)] = &[
    (
        "paper-904L-16um",
        "904L steel, 1-16 um (the paper's first powder)",
        include_str!("../../configs/jobs/paper-904L-16um.json"),
    ),
    (
        "paper-Co212F-16-31um",
        "Co212-F, 16-31 um (the paper's second powder)",
        include_str!("../../configs/jobs/paper-Co212F-16-31um.json"),
    ),
    (
        "paper-Co212F-fig6-35000",
        "Co212-F, 16-31 um: the paper's figure 6 (35,000 particles, about 1.3 mm deep)",
        include_str!("../../configs/jobs/paper-Co212F-fig6-35000.json"),
    ),
    (
        "spread-904L-30um",
        "904L steel, spread: 10 layers of 30 um",
        include_str!("../../configs/jobs/spread-904L-30um.json"),
    ),
    (
        "spread-Co212-F-30um",
        "Co212-F, spread: 10 layers of 30 um",
        include_str!("../../configs/jobs/spread-Co212-F-30um.json"),
    ),
];

/// One embedded file.
pub struct Asset {
    pub bytes: Vec<u8>,
    /// The gzip variant, when it is smaller (text files).
    pub gzip: Option<Vec<u8>>,
    pub media_type: &'static str,
    /// The strong tag of `bytes` (quoted); the gzip variant's is this with `-gz`.
    pub etag: String,
}

/// The embedded files and their version.
pub struct Assets {
    /// Hex hash of every path and file: the `{VERSION}` segment of the asset URLs.
    pub version: String,
    pub files: BTreeMap<&'static str, Asset>,
}

fn media_type(path: &str) -> &'static str {
    match path.rsplit_once('.').map(|(_, e)| e) {
        Some("js") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("json") => "application/json",
        _ => "text/plain; charset=utf-8",
    }
}

/// `presets.json`: `{"presets": [{"name", "title", "job"}]}`, the jobs as in their files.
fn presets_json() -> Vec<u8> {
    let list: Vec<serde_json::Value> = PRESETS
        .iter()
        .map(|(name, title, job)| {
            let job: serde_json::Value =
                serde_json::from_str(job).expect("configs/jobs holds valid JSON (tested)");
            serde_json::json!({"name": name, "title": title, "job": job})
        })
        .collect();
    serde_json::to_vec(&serde_json::json!({"presets": list})).unwrap_or_default()
}

/// `palette.js`: the figures' viridis stops and rest-kind colours as an ES module, sRGB
/// bytes `[r, g, b]`.
fn palette_js() -> Vec<u8> {
    let rows = |c: &[[u8; 3]]| serde_json::to_string(c).unwrap_or_default();
    format!(
        "// Made by the server from src/figures/style.rs: the figures' colour maps, sRGB [r, g, b].\n\
         /** Viridis at evenly spaced stops from 0 to 1 (linear between). */\n\
         export const VIRIDIS = {};\n\
         /** One colour per rest kind, in the packing's rest-kind order (Okabe-Ito). */\n\
         export const REST_COLORS = {};\n",
        rows(&crate::figures::VIRIDIS),
        rows(&crate::figures::REST_COLORS)
    )
    .into_bytes()
}

fn gzip(bytes: &[u8]) -> Option<Vec<u8>> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(bytes).ok()?;
    let out = enc.finish().ok()?;
    (out.len() < bytes.len()).then_some(out)
}

fn build() -> Assets {
    let mut all: Vec<(&'static str, Vec<u8>)> =
        FILES.iter().map(|(p, b)| (*p, b.to_vec())).collect();
    all.push(("presets.json", presets_json()));
    all.push(("palette.js", palette_js()));
    let mut version = FNV_OFFSET;
    let mut files = BTreeMap::new();
    for (path, bytes) in all {
        version = fnv1a(fnv1a(version, path.as_bytes()), &bytes);
        let etag = format!("\"{:016x}\"", fnv1a(FNV_OFFSET, &bytes));
        let gzip = gzip(&bytes);
        files.insert(path, Asset { media_type: media_type(path), etag, gzip, bytes });
    }
    Assets { version: format!("{:016x}", version), files }
}

static ASSETS: OnceLock<Assets> = OnceLock::new();

/// The assets, built (hashed and gzipped, about a tenth of a second) on first use.
pub fn assets() -> &'static Assets {
    ASSETS.get_or_init(build)
}

/// The assets without blocking the async runtime on their first use.
pub async fn assets_async() -> &'static Assets {
    if let Some(a) = ASSETS.get() {
        return a;
    }
    tokio::task::spawn_blocking(assets).await.unwrap_or_else(|_| assets())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_of_web_is_embedded_and_nothing_else() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("web");
        let mut on_disk = Vec::new();
        let mut stack = vec![root.clone()];
        while let Some(dir) = stack.pop() {
            for e in std::fs::read_dir(dir).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    let rel = p.strip_prefix(&root).unwrap().to_string_lossy().into_owned();
                    if rel != "index.html" {
                        on_disk.push(rel);
                    }
                }
            }
        }
        on_disk.sort();
        let mut embedded: Vec<String> = FILES.iter().map(|(p, _)| p.to_string()).collect();
        embedded.sort();
        assert_eq!(embedded, on_disk);
    }

    #[test]
    fn presets_are_the_files_of_configs_jobs_and_valid_jobs() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/jobs");
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path().file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let mut ours: Vec<String> = PRESETS.iter().map(|p| p.0.to_string()).collect();
        ours.sort();
        assert_eq!(ours, names);
        for (name, _, job) in PRESETS {
            let limits = crate::jobspec::Limits::default();
            assert!(crate::jobspec::JobSpec::from_json(job.as_bytes(), &limits).is_ok(), "{name}");
        }
    }

    /// The 3D view's colours are the figures' (one table, not two that drift).
    #[test]
    fn palette_js_holds_the_figures_colour_maps() {
        let text = String::from_utf8(assets().files["palette.js"].bytes.clone()).unwrap();
        let array = |name: &str| -> Vec<[u8; 3]> {
            let line =
                text.lines().find(|l| l.starts_with(&format!("export const {name} = "))).unwrap();
            let json = line.split_once(" = ").unwrap().1.trim_end_matches(';');
            serde_json::from_str(json).unwrap()
        };
        assert_eq!(array("VIRIDIS"), crate::figures::VIRIDIS);
        assert_eq!(array("VIRIDIS").len(), 9);
        assert_eq!(array("REST_COLORS"), crate::figures::REST_COLORS);
        assert_eq!(assets().files["palette.js"].media_type, "text/javascript; charset=utf-8");
    }

    #[test]
    fn the_version_and_tags_are_content_hashes() {
        let a = assets();
        assert_eq!(a.version.len(), 16);
        let three = &a.files["vendor/three/three.core.js"];
        assert_eq!(three.etag, format!("\"{:016x}\"", fnv1a(FNV_OFFSET, &three.bytes)));
        assert!(three.gzip.as_ref().is_some_and(|g| g.len() < three.bytes.len() / 3));
        assert!(
            std::str::from_utf8(&a.files["vendor/three/VERSION"].bytes)
                .unwrap()
                .contains(THREE_VERSION)
        );
        assert_eq!(a.files["app.js"].media_type, "text/javascript; charset=utf-8");
    }
}
