//! A run directory: every result file of one job, each written atomically.

use super::{
    Axis, Summary, write_atomic, write_packing_csv, write_porosity_csv, write_porosity_json,
};
use crate::analysis::Analysis;
use crate::packing::Packing;
use std::io::{self, Write};
use std::path::Path;

/// The files [`write_run_dir`] writes, in the order it writes them.
pub const RUN_DIR_FILES: [&str; 5] =
    ["packing.csv", "summary.json", "porosity.json", "porosity_z.csv", "porosity_x.csv"];

/// Creates `dir` (and its parents) if needed and writes [`RUN_DIR_FILES`] into it:
/// the packing CSV, the summary (pretty JSON), the porosity document and the z and x profiles.
/// Each file is replaced atomically; a failure leaves the files written so far in place.
pub fn write_run_dir(
    dir: &Path,
    packing: &Packing,
    analysis: &Analysis,
    summary: &Summary,
) -> io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join("packing.csv"), |w| write_packing_csv(packing, w))?;
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, summary)?;
        w.write_all(b"\n")
    })?;
    write_atomic(&dir.join("porosity.json"), |w| write_porosity_json(analysis, w))?;
    write_atomic(&dir.join("porosity_z.csv"), |w| write_porosity_csv(analysis, Axis::Z, w))?;
    write_atomic(&dir.join("porosity_x.csv"), |w| write_porosity_csv(analysis, Axis::X, w))
}
