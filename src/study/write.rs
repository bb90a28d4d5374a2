//! A finished study's files, written into its directory: `study.csv`, `study.json` (the
//! same rows, with the resolved request), a fit's `fit.json`, and `figures/study.svg` and
//! `study.png`. Each file is written atomically (`export::write_atomic`), so a reader sees
//! the old file or the new, never half of one. The command line (`powderbed study`) and the
//! service (`server::study_driver`) both write through here: the same files, but for the
//! table's `jobs` column (run directories' names there, job ids here).
//!
//! The one file of `study` that touches the disk; it needs the `figures` feature.

use super::fit::FitOutcome;
use super::spec::Study;
use super::table::Table;
use crate::export::write_atomic;
use serde_json::Value;
use std::io::Write;
use std::path::Path;

/// Writes the study's files into `dir` (created if missing). The error names the file.
pub fn write_results(
    dir: &Path,
    study: &Study,
    table: &Table,
    fit: Option<&FitOutcome>,
) -> Result<(), String> {
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures)
        .map_err(|e| format!("cannot create {}: {e}", figures.display()))?;
    let io = |path: &Path, e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let json = |path: &Path, v: &Value| {
        write_atomic(path, |w| {
            serde_json::to_writer_pretty(&mut *w, v)?;
            w.write_all(b"\n")
        })
        .map_err(|e| io(path, e))
    };
    let csv = dir.join("study.csv");
    write_atomic(&csv, |w| table.write_csv(w)).map_err(|e| io(&csv, e))?;
    let mut doc = table.to_json();
    if let Some(m) = doc.as_object_mut() {
        m.insert("request".into(), study.request.clone());
    }
    json(&dir.join("study.json"), &doc)?;
    if let Some(f) = fit {
        json(&dir.join("fit.json"), &serde_json::json!(f))?;
    }
    let layout = super::figure_layout(study, table, fit);
    let img = crate::figures::render_study(&layout).map_err(|e| format!("study figure: {e}"))?;
    for (ext, bytes) in [("svg", img.svg.as_bytes()), ("png", img.png.as_slice())] {
        let path = figures.join(format!("study.{ext}"));
        write_atomic(&path, |w| w.write_all(bytes)).map_err(|e| io(&path, e))?;
    }
    Ok(())
}
