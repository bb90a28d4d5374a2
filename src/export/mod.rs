//! Writers for a finished job: the packing (CSV, JSON, and for viewers and simulators VTK
//! XML PolyData, a LAMMPS dump, extended XYZ), the porosity profiles (JSON, CSV), the run
//! summary, the job as given, and a run directory holding them all; and the reader that
//! loads a run directory back. The CLI and the HTTP service share them.
//!
//! Every writer takes an `impl std::io::Write` and streams: nothing builds a whole file in one
//! `String`. The packing writers also come as chunk functions (a header, rows for a range of
//! sphere ids, a tail) so the service can stream a million-row body chunk by chunk; the whole
//! writers are exactly header + chunks + tail.
//!
//! Numbers: floats are printed with Rust's `Display` for `f64`, the shortest decimal that parses
//! back to the same bits, and never in exponent form (`1e-7` prints as `0.0000001`, `1.0` as
//! `1`), so every coordinate round-trips exactly through any correct parser.
//!
//! The viewer formats print floats with `ryu` (shortest round trip too, exponent allowed:
//! every reader of those formats parses it) because `Display` is slow over a million rows.
//!
//! `f32` writes the packing as little-endian binary records for the web page's 3D viewer.
//!
//! Files, one idea each: `packing_csv`, `packing_json`, `vtp`, `lammps`, `xyz`, `f32` (one writer
//! per format, each with its grammar and specification in its doc), `porosity` (profiles),
//! `summary`, `atomic` (write-to-temp, fsync, rename), `run_dir`, `read` (a run directory
//! back into memory), `size` (the most bytes each file can hold, before the bed exists).

mod atomic;
mod decimal;
mod f32;
mod lammps;
mod layers;
mod packing_csv;
mod packing_json;
mod porosity;
mod read;
mod run_dir;
mod size;
mod summary;
#[cfg(test)]
mod tests;
mod vtp;
mod xyz;

pub use atomic::write_atomic;
pub use f32::{F32_MAGIC, F32_RECORD_BYTES, F32Field, F32Header, write_f32};
pub use lammps::write_lammps;
pub use layers::{write_layers_csv, write_layers_json};
pub use packing_csv::{packing_csv_header, packing_csv_rows, write_packing_csv};
pub use packing_json::{
    packing_json_head, packing_json_rows, packing_json_tail, write_packing_json,
};
pub use porosity::{Axis, write_porosity_csv, write_porosity_json};
pub use read::{CsvProblem, ReadError, RunDir, read_packing_csv, read_run_dir};
pub use run_dir::{
    PACKING_FORMATS, RUN_DIR_FILES, ResultFile, write_packing_file, write_run_dir, write_run_file,
};
pub use size::{ResultSizes, result_sizes};
pub use summary::{Summary, Timings};
pub use vtp::write_vtp;
pub use xyz::{XYZ_PROPERTIES, XYZ_PROPERTIES_LAYERS, write_xyz};

/// Height of the box the viewer formats declare, micrometres: the top of the highest sphere
/// (`max z + r`); 1 um for an empty bed, so that no reader meets a flat cell.
pub fn bed_top_um(p: &crate::packing::Packing) -> f64 {
    let top = p.spheres.iter().map(|s| s.center.z + s.radius).fold(0.0, f64::max);
    if top > 0.0 { top } else { 1.0 }
}

/// Rows the whole-file packing writers render per buffer before handing it to the writer:
/// large enough to amortise the `write_all`, small enough to stay in cache (~0.5 MB).
pub const PACKING_CHUNK_ROWS: usize = 8192;

/// Writes the rows of every sphere through `rows` (a `packing_*_rows` renderer), a chunk of
/// [`PACKING_CHUNK_ROWS`] at a time, into `w`.
fn write_rows_in_chunks(
    p: &crate::packing::Packing,
    w: &mut impl std::io::Write,
    bytes_per_row: usize,
    rows: fn(&crate::packing::Packing, std::ops::Range<usize>, &mut Vec<u8>),
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(PACKING_CHUNK_ROWS * bytes_per_row);
    let n = p.spheres.len();
    for start in (0..n).step_by(PACKING_CHUNK_ROWS) {
        buf.clear();
        rows(p, start..(start + PACKING_CHUNK_ROWS).min(n), &mut buf);
        w.write_all(&buf)?;
    }
    Ok(())
}
