//! What the analysis of a bed allocates at its peak and how much work it does, estimated
//! from the bed's geometry and the analysis parameters alone (for the job's budget,
//! `crate::budget`). Upper bounds: the bin width and the segment edge default to fractions
//! of the packing's largest diameter, which can be as small as the distribution's `d_min`.

use super::{DEFAULT_BIN_PER_DMAX, DEFAULT_SEGMENT_PER_DMAX};
use crate::packing::{BedGeometry, surface_columns};
use crate::spec::AnalysisParams;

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
}

/// Bytes per profile bin: its accumulated volume and its row (`ZBin`/`XBin`, three `f64`).
const BYTES_PER_BIN: f64 = 32.0;
/// Bytes per segment cube: its solid volume and its porosity.
const BYTES_PER_CUBE: f64 = 16.0;

/// The footprint of analysing `bed` with `params`.
pub fn footprint(bed: &BedGeometry, params: &AnalysisParams) -> AnalysisFootprint {
    let n = bed.spheres as f64;
    let bin = params.bin_um.unwrap_or(DEFAULT_BIN_PER_DMAX * bed.d_min);
    let edge = params.segment_um.unwrap_or(DEFAULT_SEGMENT_PER_DMAX * bed.d_min);
    let cols =
        surface_columns(bed.lx, bed.d_min) as f64 * surface_columns(bed.ly, bed.d_min) as f64;
    let surface =
        if cols <= super::surface::dense_limit(bed.spheres) as f64 { 8.0 * cols } else { 16.0 * n };
    let bins_z = (bed.height_um / bin).ceil() + 1.0;
    let bins_x = (bed.lx / bin).ceil() + 1.0;
    let cubes = (bed.lx / edge).floor() * (bed.ly / edge).floor() * (bed.height_um / edge).floor();
    // A sphere of diameter d crosses at most d / bin + 2 bins; the x profile also tries its
    // two periodic images.
    let per_sphere = bed.d_max / bin + 2.0;
    AnalysisFootprint {
        surface,
        profile_z: BYTES_PER_BIN * bins_z,
        profile_x: BYTES_PER_BIN * bins_x,
        segments: BYTES_PER_CUBE * cubes + BYTES_PER_BIN * (bed.lx / edge).floor(),
        crossings: 4.0 * n * per_sphere,
    }
}
