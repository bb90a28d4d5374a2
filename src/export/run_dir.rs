//! A run directory: every result file of one job, each written atomically.

use super::{
    Axis, Summary, write_atomic, write_packing_csv, write_packing_json, write_porosity_csv,
    write_porosity_json,
};
use crate::analysis::Analysis;
use crate::packing::Packing;
use std::io::{self, Write};
use std::path::Path;

/// A file of a run directory: its name and its media type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResultFile {
    PackingCsv,
    Summary,
    PorosityJson,
    PorosityZ,
    PorosityX,
    /// The packing as JSON: written by the service (`write_results`), not by `write_run_dir`.
    PackingJson,
}

/// The files [`write_run_dir`] writes, in the order it writes them: the summary last, with
/// the time the others took.
pub const RUN_DIR_FILES: [ResultFile; 5] = [
    ResultFile::PackingCsv,
    ResultFile::PorosityJson,
    ResultFile::PorosityZ,
    ResultFile::PorosityX,
    ResultFile::Summary,
];

impl ResultFile {
    /// The file's name in the run directory.
    pub fn name(self) -> &'static str {
        match self {
            ResultFile::PackingCsv => "packing.csv",
            ResultFile::PackingJson => "packing.json",
            ResultFile::Summary => "summary.json",
            ResultFile::PorosityJson => "porosity.json",
            ResultFile::PorosityZ => "porosity_z.csv",
            ResultFile::PorosityX => "porosity_x.csv",
        }
    }

    /// Its media type.
    pub fn media_type(self) -> &'static str {
        match self {
            ResultFile::PackingCsv | ResultFile::PorosityZ | ResultFile::PorosityX => {
                "text/csv; charset=utf-8"
            }
            ResultFile::PackingJson | ResultFile::Summary | ResultFile::PorosityJson => {
                "application/json"
            }
        }
    }
}

/// Creates `dir` (and its parents) if needed and writes [`RUN_DIR_FILES`] into it:
/// the packing CSV, the porosity document, the z and x profiles and the summary (pretty
/// JSON), whose `timings_s.write` is its own value (time already spent on other files) plus
/// the seconds this call spent on the others. Each file is replaced atomically; a failure
/// leaves the files written so far in place.
pub fn write_run_dir(
    dir: &Path,
    packing: &Packing,
    analysis: &Analysis,
    summary: &Summary,
) -> io::Result<()> {
    let started = std::time::Instant::now();
    std::fs::create_dir_all(dir)?;
    let mut summary = summary.clone();
    for file in RUN_DIR_FILES {
        if file == ResultFile::Summary {
            summary.timings_s.write += started.elapsed().as_secs_f64();
        }
        let summary = &summary;
        write_atomic(&dir.join(file.name()), |w| match file {
            ResultFile::PackingCsv => write_packing_csv(packing, w),
            ResultFile::Summary => {
                serde_json::to_writer_pretty(&mut *w, summary)?;
                w.write_all(b"\n")
            }
            ResultFile::PorosityJson => write_porosity_json(analysis, w),
            ResultFile::PorosityZ => write_porosity_csv(analysis, Axis::Z, w),
            ResultFile::PorosityX => write_porosity_csv(analysis, Axis::X, w),
            ResultFile::PackingJson => write_packing_json(packing, w),
        })?;
    }
    Ok(())
}
