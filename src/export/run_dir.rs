//! A run directory: every result file of one job, each written atomically. [`ResultFile`] is
//! the one list of result files, their names and media types (the service serves by it).

use super::{
    Axis, Summary, write_atomic, write_f32, write_lammps, write_layers_csv, write_layers_json,
    write_packing_csv, write_packing_json, write_porosity_csv, write_porosity_json, write_vtp,
    write_xyz,
};
use crate::analysis::{Analysis, LayerRow};
use crate::jobspec::JobRequest;
use crate::packing::Packing;
use std::io::{self, Write};
use std::path::Path;

/// A file of a run directory: its name and its media type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResultFile {
    /// `packing.csv`: every sphere.
    PackingCsv,
    /// The job as given, with the seed it ran with (`JobSpec::to_request`): what makes a run
    /// directory self-describing for `powderbed export` and `powderbed figures`.
    Job,
    /// `summary.json`: the bed's figures.
    Summary,
    /// `porosity.json`: both profiles.
    PorosityJson,
    /// `porosity_z.csv`.
    PorosityZ,
    /// `porosity_x.csv`.
    PorosityX,
    /// The packing as JSON: written by the service (`write_results`), not by `write_run_dir`.
    PackingJson,
    /// The packing for viewers and simulators (`export::vtp`, `lammps`, `xyz`): written on
    /// request (`powderbed run --format`, `powderbed export`, the service on first request).
    PackingVtp,
    /// `packing.lammps`: a LAMMPS dump.
    PackingLammps,
    /// `packing.xyz`: extended XYZ.
    PackingXyz,
    /// The packing as binary float32 records (`export::f32`), for the web page's viewer.
    PackingF32,
    /// A spread job's layers (`export::layers`): written with the run directory when the
    /// job spreads layers.
    LayersCsv,
    /// `layers.json`.
    LayersJson,
}

/// The files [`write_run_dir`] writes, in the order it writes them: the summary last, with
/// the time the others took.
pub const RUN_DIR_FILES: [ResultFile; 6] = [
    ResultFile::PackingCsv,
    ResultFile::Job,
    ResultFile::PorosityJson,
    ResultFile::PorosityZ,
    ResultFile::PorosityX,
    ResultFile::Summary,
];

/// Every format of the packing, in the order the docs list them; each one's name is
/// [`ResultFile::format_name`] (`--format`, `?f=`).
pub const PACKING_FORMATS: [ResultFile; 6] = [
    ResultFile::PackingCsv,
    ResultFile::PackingJson,
    ResultFile::PackingVtp,
    ResultFile::PackingLammps,
    ResultFile::PackingXyz,
    ResultFile::PackingF32,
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
            ResultFile::Job => "job.json",
            ResultFile::PackingVtp => "packing.vtp",
            ResultFile::PackingLammps => "packing.dump",
            ResultFile::PackingXyz => "packing.xyz",
            ResultFile::PackingF32 => "packing.f32",
            ResultFile::LayersCsv => "layers.csv",
            ResultFile::LayersJson => "layers.json",
        }
    }

    /// The packing format's name in `--format` and `?f=`; `None` for files that are not a
    /// format of the packing.
    pub fn format_name(self) -> Option<&'static str> {
        match self {
            ResultFile::PackingCsv => Some("csv"),
            ResultFile::PackingJson => Some("json"),
            ResultFile::PackingVtp => Some("vtp"),
            ResultFile::PackingLammps => Some("lammps"),
            ResultFile::PackingXyz => Some("xyz"),
            ResultFile::PackingF32 => Some("f32"),
            _ => None,
        }
    }

    /// The packing format named `name` (`csv`, `json`, `vtp`, `lammps`, `xyz`).
    pub fn packing_format(name: &str) -> Option<ResultFile> {
        PACKING_FORMATS.into_iter().find(|f| f.format_name() == Some(name))
    }

    /// The names of every packing format, comma-separated (for messages).
    pub fn packing_format_names() -> String {
        PACKING_FORMATS.map(|f| f.format_name().unwrap_or_default()).join(", ")
    }

    /// The file's extension (after the last dot of its name).
    pub fn extension(self) -> &'static str {
        let name = self.name();
        name.rsplit_once('.').map_or(name, |(_, ext)| ext)
    }

    /// Writes the packing in this format; `None` when this file is not a packing format.
    pub fn write_packing(self, packing: &Packing, w: impl Write) -> Option<io::Result<()>> {
        Some(match self {
            ResultFile::PackingCsv => write_packing_csv(packing, w),
            ResultFile::PackingJson => write_packing_json(packing, w),
            ResultFile::PackingVtp => write_vtp(packing, w),
            ResultFile::PackingLammps => write_lammps(packing, w),
            ResultFile::PackingXyz => write_xyz(packing, w),
            ResultFile::PackingF32 => write_f32(packing, w),
            _ => return None,
        })
    }

    /// Its media type.
    pub fn media_type(self) -> &'static str {
        match self {
            ResultFile::PackingCsv
            | ResultFile::PorosityZ
            | ResultFile::PorosityX
            | ResultFile::LayersCsv => "text/csv; charset=utf-8",
            ResultFile::PackingJson
            | ResultFile::LayersJson
            | ResultFile::Summary
            | ResultFile::PorosityJson
            | ResultFile::Job => "application/json",
            // VTK XML has no registered media type of its own.
            ResultFile::PackingVtp => "application/xml",
            ResultFile::PackingLammps | ResultFile::PackingXyz => "text/plain; charset=utf-8",
            ResultFile::PackingF32 => "application/octet-stream",
        }
    }
}

/// Creates `dir` (and its parents) if needed and writes [`RUN_DIR_FILES`] into it:
/// the packing CSV, the job (`job`, pretty JSON), the porosity document, the z and x
/// profiles, a spread job's `layers` (`layers.csv`, `layers.json`) and the summary (pretty
/// JSON), whose `timings_s.write` is its own value (time already spent on other files) plus
/// the seconds this call spent on the others. Each file is replaced atomically; a failure
/// leaves the files written so far in place.
pub fn write_run_dir(
    dir: &Path,
    job: &JobRequest,
    packing: &Packing,
    analysis: &Analysis,
    summary: &Summary,
    layers: Option<&[LayerRow]>,
) -> io::Result<()> {
    let started = std::time::Instant::now();
    std::fs::create_dir_all(dir)?;
    let mut summary = summary.clone();
    for file in RUN_DIR_FILES {
        if file == ResultFile::Summary {
            if let Some(rows) = layers {
                write_atomic(&dir.join(ResultFile::LayersCsv.name()), |w| {
                    write_layers_csv(rows, w)
                })?;
                write_atomic(&dir.join(ResultFile::LayersJson.name()), |w| {
                    write_layers_json(rows, w)
                })?;
            }
            summary.timings_s.write += started.elapsed().as_secs_f64();
        }
        write_run_file(dir, file, job, packing, analysis, &summary)?;
    }
    Ok(())
}

/// Writes one file of a run directory into `dir`, atomically, as [`write_run_dir`] does.
pub fn write_run_file(
    dir: &Path,
    file: ResultFile,
    job: &JobRequest,
    packing: &Packing,
    analysis: &Analysis,
    summary: &Summary,
) -> io::Result<()> {
    write_atomic(&dir.join(file.name()), |w| match file {
        ResultFile::Job => {
            serde_json::to_writer_pretty(&mut *w, job)?;
            w.write_all(b"\n")
        }
        ResultFile::Summary => {
            serde_json::to_writer_pretty(&mut *w, summary)?;
            w.write_all(b"\n")
        }
        ResultFile::PorosityJson => write_porosity_json(analysis, w),
        ResultFile::PorosityZ => write_porosity_csv(analysis, Axis::Z, w),
        ResultFile::PorosityX => write_porosity_csv(analysis, Axis::X, w),
        packing_file => packing_file
            .write_packing(packing, w)
            .unwrap_or_else(|| Err(io::Error::other("not a run directory file"))),
    })
}

/// Writes the packing in `format` (one of [`PACKING_FORMATS`]) into `dir`, atomically.
pub fn write_packing_file(dir: &Path, format: ResultFile, packing: &Packing) -> io::Result<()> {
    write_atomic(&dir.join(format.name()), |w| {
        format.write_packing(packing, w).unwrap_or_else(|| {
            Err(io::Error::new(io::ErrorKind::InvalidInput, "not a packing format"))
        })
    })
}
