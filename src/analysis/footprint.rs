//! What the analysis of a bed allocates at its peak and how much work it does, estimated
//! from the bed's geometry and the analysis parameters alone (for the job's budget,
//! `crate::budget`). Upper bounds that follow the choices [`try_analyse`](super::try_analyse)
//! makes at run time:
//!
//! - the bin width and the segment edge default to fractions of the packing's largest
//!   diameter, which lies between `d_max_least` (the caller's lower bound) and `bed.d_max`;
//! - the surface columns are a dense array or the touched columns (`surface::dense_limit`),
//!   whichever the packing's column count picks;
//! - the segment cubes lie under the mean surface height `H`, and `H` is at most the bed's
//!   top times the fraction of columns a centre can touch (a column's height is that of the
//!   highest centre in it, 0 for an empty one): a sparse bed has no whole cube at all;
//! - the x profile and the segments' row exist only when the bed (the grid) is not empty.

use super::{DEFAULT_BIN_PER_DMAX, DEFAULT_SEGMENT_PER_DMAX};
use crate::jobspec::AnalysisParams;
use crate::packing::{BedGeometry, surface_columns};

/// Peak heap bytes of the analysis's arrays, and its work.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AnalysisFootprint {
    /// The surface columns.
    pub surface: f64,
    /// The z profile (a solid volume and a row per bin).
    pub profile_z: f64,
    /// The x profile.
    pub profile_x: f64,
    /// The segment cubes.
    pub segments: f64,
    /// Sphere-bin crossings of both profiles: the exact volume kernel runs once per crossing.
    pub crossings: f64,
    /// The bin width and the segment edge the estimate assumed (the smallest the job can
    /// take), micrometres.
    pub bin_um: f64,
    /// The segment cube edge assumed, micrometres.
    pub segment_um: f64,
    /// The upper bound of the mean surface height `H` the cubes were counted under.
    pub height_mean_um: f64,
    /// Upper bounds of the rows the analysis reports: z bins, x bins, segment cubes and the
    /// cubes of the segments' x-profile row (what the porosity files hold).
    pub bins_z: f64,
    /// Upper bound of the x bins.
    pub bins_x: f64,
    /// Upper bound of the segment cubes.
    pub cubes: f64,
    /// Upper bound of the cubes of the segments' x-profile row.
    pub cubes_row: f64,
}

/// Bytes per profile bin: its accumulated volume and its row (`ZBin`/`XBin`, three `f64`).
const BYTES_PER_BIN: f64 = 32.0;
/// Bytes per segment cube: its solid volume and its porosity.
const BYTES_PER_CUBE: f64 = 16.0;
/// Bytes per sphere of the sparse surface: its `(column, height)` pair.
const SPARSE_SURFACE_BYTES: f64 = 16.0;

/// The footprint of analysing `bed` with `params`, for a packing whose largest diameter is at
/// least `d_max_least` (in `[bed.d_min, bed.d_max]`).
pub fn footprint(
    bed: &BedGeometry,
    params: &AnalysisParams,
    d_max_least: f64,
) -> AnalysisFootprint {
    let n = bed.spheres as f64;
    let d_least = d_max_least.clamp(bed.d_min, bed.d_max);
    let bin = params.bin_um.unwrap_or(DEFAULT_BIN_PER_DMAX * d_least);
    let edge = params.segment_um.unwrap_or(DEFAULT_SEGMENT_PER_DMAX * d_least);
    let columns = |d: f64| surface_columns(bed.lx, d) as f64 * surface_columns(bed.ly, d) as f64;
    // The packing's column count lies between these (more columns for smaller spheres).
    let (cols_most, cols_fewest) = (columns(d_least), columns(bed.d_max));
    let limit = super::surface::dense_limit(bed.spheres) as f64;
    let dense = if cols_fewest <= limit { 8.0 * cols_most.min(limit) } else { 0.0 };
    let sparse = if cols_most > limit { SPARSE_SURFACE_BYTES * n } else { 0.0 };
    let surface = dense.max(sparse);
    // At most `n` columns hold a centre, each at most the bed's top high.
    let height_mean = bed.height_um * (n / cols_fewest).min(1.0);
    let bins_z = (bed.height_um / bin).ceil() + 1.0;
    let bins_x = if n > 0.0 { (bed.lx / bin).ceil() + 1.0 } else { 0.0 };
    let row = (bed.lx / edge).floor();
    let cubes = row * (bed.ly / edge).floor() * (height_mean / edge).floor();
    let (cubes, row) = if cubes >= 1.0 { (cubes, row) } else { (0.0, 0.0) };
    let segments = BYTES_PER_CUBE * cubes + BYTES_PER_BIN * row;
    // A sphere of diameter d crosses at most d / bin + 2 bins; the x profile also tries its
    // two periodic images.
    let per_sphere = bed.d_max / bin + 2.0;
    AnalysisFootprint {
        surface,
        profile_z: BYTES_PER_BIN * bins_z,
        profile_x: BYTES_PER_BIN * bins_x,
        segments,
        crossings: 4.0 * n * per_sphere,
        bin_um: bin,
        segment_um: edge,
        height_mean_um: height_mean,
        bins_z,
        bins_x,
        cubes,
        cubes_row: row,
    }
}
