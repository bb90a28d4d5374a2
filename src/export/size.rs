//! The most bytes the result files of a job can hold, estimated before the bed exists (the
//! disk figure of `crate::budget::Footprint`): from the bed's geometry (spheres, box, sizes)
//! and the analysis's estimate (its bins and cubes), each file as its rows times the widest
//! row its writer prints.
//!
//! A float is at most 17 significant digits: printed by `Display` (the CSV files, the
//! packing's JSON) without exponent it also carries its leading zeros, which the smallest
//! radius decides (coordinates below it are rare enough not to matter over a file); printed
//! by `ryu` or serde_json (the viewer formats, the porosity JSON) at most 24 characters.
//!
//! The figures are bounded by their frames: a shaded figure's PNG by its raw pixels, which a
//! real drawing compresses to a tenth or less, so with figures the bound is far above a small
//! bed's real directory (never below it).

use crate::analysis::AnalysisFootprint;
use crate::packing::BedGeometry;

/// The widest float `ryu` and serde_json print (`-1.2345678901234567e-100`).
const RYU_CHARS: f64 = 24.0;
/// Slack for a coordinate a few digits finer than the smallest radius.
const FINER_DIGITS: f64 = 3.0;
/// The summary (`summary.json`, pretty): its fixed fields, with room for every float.
const SUMMARY_BYTES: f64 = 1536.0;
/// The porosity document's fixed fields (`surface`, the scalars, the segments' sizes).
const POROSITY_FIXED_BYTES: f64 = 512.0;
/// A viewer format's header (the VTK XML around its arrays, the LAMMPS and XYZ heads).
const HEADER_BYTES: f64 = 4096.0;
/// The raw frame of a shaded figure (the view, at most 1600 x 1000, and the surface, at most
/// 1600 x 1200, RGB): its PNG is at most the frame (deflate never grows a filtered frame by
/// more than a fraction of a percent, counted in the header slack), its SVG embeds that PNG
/// in base64 (four thirds).
const SHADED_FRAME_BYTES: f64 = 3.0 * 1600.0 * 1200.0;
/// A chart's PNG (the size distribution, the profiles, the segments, the section): resvg's
/// rendering of white plots with lines, compressed; measured at most 0.17 MB (the section of
/// 400,000 spheres, `tests/it/budget.rs`), bounded at 0.5 MB, and its SVG's axes and labels.
const CHART_PNG_BYTES: f64 = 512e3;
const CHART_SVG_BYTES: f64 = 64e3;
/// Per row of a chart's polyline or rectangle (a profile bin, a cube of the segments' row),
/// and per disc of the section, in the SVG.
const FIGURE_ROW_BYTES: f64 = 64.0;
const FIGURE_DISC_BYTES: f64 = 192.0;

/// Upper bounds of a job's result files, bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResultSizes {
    /// What every run directory holds: packing.csv, job.json, summary.json, porosity.json,
    /// porosity_z.csv, porosity_x.csv.
    pub run_dir: f64,
    /// The packing's other formats (json, vtp, lammps, xyz, f32), all of them.
    pub formats: f64,
    /// The figures, every one as SVG and PNG.
    pub figures: f64,
}

/// The decimal digits of `x` before the point (at least 1).
fn int_digits(x: f64) -> f64 {
    if x >= 10.0 { x.log10().floor() + 1.0 } else { 1.0 }
}

/// The sizes for `bed`, analysed as `a` estimates, with a `job_json` of this many bytes.
pub fn result_sizes(bed: &BedGeometry, a: &AnalysisFootprint, job_json: f64) -> ResultSizes {
    let n = bed.spheres as f64;
    let id = int_digits(n);
    // `Display`: the integer digits, the point, the leading zeros of the smallest radius.
    let zeros = (-(bed.d_min / 2.0).log10()).ceil().max(0.0);
    let int = int_digits(bed.lx.max(bed.ly).max(bed.height_um));
    let display = int.max(1.0) + 1.0 + 17.0 + zeros + FINER_DIGITS;
    // rest ("floor"), contacts (a u16), the separators.
    let tail = 5.0 + 5.0;
    let csv = 64.0 + n * (id + 4.0 * display + tail + 6.0);
    let bins = a.bins_z + a.bins_x;
    let porosity_json = POROSITY_FIXED_BYTES
        + bins * (3.0 * RYU_CHARS + 40.0)
        + a.cubes * (RYU_CHARS + 1.0)
        + a.cubes_row * (3.0 * RYU_CHARS + 40.0);
    let porosity_csv = 2.0 * 32.0 + bins * (3.0 * display + 3.0);
    let run_dir = csv + job_json + SUMMARY_BYTES + porosity_json + porosity_csv;

    let json = 32.0 + n * (id + 4.0 * display + tail + 70.0);
    // Eight arrays of at most 8 bytes a sphere (points three), in base64.
    let vtp = HEADER_BYTES + n * (8.0 * 8.0 + 16.0) * 4.0 / 3.0;
    let lammps = HEADER_BYTES + n * (id + 2.0 + 5.0 * RYU_CHARS + tail + 9.0);
    let xyz = HEADER_BYTES + n * (2.0 + 4.0 * RYU_CHARS + id + tail + 8.0);
    let f32 = HEADER_BYTES + n * 20.0;
    let formats = json + vtp + lammps + xyz + f32;

    // Seven figures, each an SVG and a PNG: two shaded, five charts; the section's discs lie
    // in a slab 2 d_max thick.
    let v_min = std::f64::consts::PI / 6.0 * bed.d_min.powi(3);
    let discs = (2.0 * bed.d_max * bed.lx * bed.height_um / v_min).min(n);
    let rows = bins + a.cubes_row * (1.0 + a.height_mean_um / a.segment_um.max(f64::MIN_POSITIVE));
    let shaded = 2.0 * (SHADED_FRAME_BYTES * (1.0 + 4.0 / 3.0) + HEADER_BYTES + CHART_SVG_BYTES);
    let charts = 5.0 * (CHART_PNG_BYTES + CHART_SVG_BYTES);
    let figures = shaded + charts + FIGURE_ROW_BYTES * rows + FIGURE_DISC_BYTES * discs;
    ResultSizes { run_dir, formats, figures }
}
