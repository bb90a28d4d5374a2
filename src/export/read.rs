//! Reading a finished run back: the packing from `packing.csv` (exact: the CSV's floats are
//! shortest round-trip decimals, so every coordinate reads back to the same bits), the box
//! from `summary.json`, the job from `job.json`, a spread run's layers from `layers.json`. `powderbed export` and `powderbed figures`
//! work from this, without rerunning the job.
//!
//! The CSV does not carry what each sphere rests on, so a packing read back has
//! [`NO_SUPPORT`] in every `supports` slot; nothing downstream of the engine reads them.

use super::{ResultFile, Summary, packing_csv_header};
use crate::analysis::LayerRow;
use crate::jobspec::{JobSpec, Limits};
use crate::math::Vec3;
use crate::packing::{NO_SUPPORT, Packing, RestKind, Sphere};
use std::io::{self, BufRead};
use std::path::{Path, PathBuf};

/// Why a run directory could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: io::Error,
    },
    /// A CSV file holds a bad row.
    #[error("{path}, line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The line, from 1.
        line: u64,
        /// What is wrong with it.
        message: String,
    },
    /// A JSON file is not what the run directory holds.
    #[error("{path}: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// A finished run as read from its directory.
#[derive(Clone, Debug)]
pub struct RunDir {
    /// The bed, from `packing.csv`.
    pub packing: Packing,
    /// The figures, from `summary.json`.
    pub summary: Summary,
    /// The job, from `job.json`; `None` for a directory written before `job.json` existed.
    pub job: Option<JobSpec>,
    /// A spread run's layers, from `layers.json`; `None` for a poured bed (no such file).
    pub layers: Option<Vec<LayerRow>>,
}

/// Reads `packing.csv`, `summary.json` and (if present) `job.json` and `layers.json` of
/// `dir`.
pub fn read_run_dir(dir: &Path) -> Result<RunDir, ReadError> {
    let path = dir.join(ResultFile::Summary.name());
    let bytes =
        std::fs::read(&path).map_err(|source| ReadError::Io { path: path.clone(), source })?;
    let summary: Summary = serde_json::from_slice(&bytes)
        .map_err(|e| ReadError::Json { path: path.clone(), message: e.to_string() })?;
    let path = dir.join(ResultFile::Job.name());
    let job = match std::fs::read(&path) {
        Ok(bytes) => Some(
            // The job ran, so it passed the limits of its day; do not judge it by today's.
            JobSpec::from_json(&bytes, &Limits { max_particles: u64::MAX, ..Limits::default() })
                .map_err(|e| ReadError::Json { path: path.clone(), message: e.to_string() })?,
        ),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(source) => return Err(ReadError::Io { path, source }),
    };
    let path = dir.join(ResultFile::LayersJson.name());
    let layers = match std::fs::read(&path) {
        Ok(bytes) => Some(
            serde_json::from_slice(&bytes)
                .map_err(|e| ReadError::Json { path: path.clone(), message: e.to_string() })?,
        ),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(source) => return Err(ReadError::Io { path, source }),
    };
    let path = dir.join(ResultFile::PackingCsv.name());
    let file = std::fs::File::open(&path)
        .map_err(|source| ReadError::Io { path: path.clone(), source })?;
    let mut packing = Packing::new(
        summary.box_um.x,
        summary.box_um.y,
        summary.boundary,
        Vec::with_capacity(usize::try_from(summary.particles).unwrap_or(0).min(1 << 26)),
    );
    (packing.spheres, packing.layers) =
        read_packing_csv(io::BufReader::with_capacity(1 << 16, file)).map_err(
            |(line, message)| match message {
                CsvProblem::Io(source) => ReadError::Io { path: path.clone(), source },
                CsvProblem::Bad(message) => ReadError::Csv { path: path.clone(), line, message },
            },
        )?;
    packing.substrate_um = summary.substrate_um.unwrap_or(0.0);
    Ok(RunDir { packing, summary, job, layers })
}

/// What went wrong on a line of the CSV.
pub enum CsvProblem {
    /// The file could not be read.
    Io(io::Error),
    /// The line is not a valid row; the sentence says why.
    Bad(String),
}

/// Parses the packing CSV (its header, then one row per sphere, ids `0, 1, ...` in order)
/// into spheres and, for a spread bed's CSV (with `layer`), their layers (else empty); on
/// failure the 1-based line number and the problem.
pub fn read_packing_csv(mut r: impl BufRead) -> Result<(Vec<Sphere>, Vec<u32>), (u64, CsvProblem)> {
    let mut line = String::new();
    let mut n = 0u64;
    let mut next = |line: &mut String, n: &mut u64| -> Result<bool, (u64, CsvProblem)> {
        line.clear();
        *n += 1;
        match r.read_line(line) {
            Ok(0) => Ok(false),
            Ok(_) => Ok(true),
            Err(e) => Err((*n, CsvProblem::Io(e))),
        }
    };
    let poured = Packing::new(1.0, 1.0, Default::default(), Vec::new());
    let mut spread = poured.clone();
    spread.layers.push(1);
    let (plain, layered) = (packing_csv_header(&poured), packing_csv_header(&spread));
    if !next(&mut line, &mut n)? || (line != plain && line != layered) {
        return Err((1, CsvProblem::Bad(format!("header must be {plain:?} or {layered:?}"))));
    }
    let with_layers = line == layered;
    let mut spheres = Vec::new();
    let mut layers = Vec::new();
    while next(&mut line, &mut n)? {
        let bad = |m: String| (n, CsvProblem::Bad(m));
        let row = line.strip_suffix('\n').ok_or_else(|| bad("row without a newline".into()))?;
        let mut fields = row.split(',');
        let mut field = |what: &str| fields.next().ok_or_else(|| bad(format!("no {what}")));
        let id: usize = field("id")?.parse().map_err(|e| bad(format!("id: {e}")))?;
        if id != spheres.len() {
            return Err(bad(format!("id {id} out of order (expected {})", spheres.len())));
        }
        let mut num = |what: &str| -> Result<f64, (u64, CsvProblem)> {
            let t = field(what)?;
            t.parse::<f64>().map_err(|e| bad(format!("{what} `{t}`: {e}")))
        };
        let (x, y, z, radius) = (num("x_um")?, num("y_um")?, num("z_um")?, num("radius_um")?);
        let rest_name = field("rest")?;
        let rest = RestKind::ALL
            .into_iter()
            .find(|k| k.as_str() == rest_name)
            .ok_or_else(|| bad(format!("unknown rest kind `{rest_name}`")))?;
        let contacts: u16 =
            field("contacts")?.parse().map_err(|e| bad(format!("contacts: {e}")))?;
        if with_layers {
            layers.push(field("layer")?.parse().map_err(|e| bad(format!("layer: {e}")))?);
        }
        if fields.next().is_some() {
            return Err(bad(format!("more than {} fields", 7 + usize::from(with_layers))));
        }
        spheres.push(Sphere {
            center: Vec3::new(x, y, z),
            radius,
            rest,
            supports: [NO_SUPPORT; 3],
            contacts,
        });
    }
    Ok((spheres, layers))
}
