//! The canvas every figure shares and the memory that drawing any figure of a bed takes, for
//! the budget. Plain arithmetic: compiled with or without the `figures` feature.

use crate::packing::BedGeometry;

/// Canvas width of every figure, in SVG user units (= PNG pixels).
pub const WIDTH: u32 = 1600;
/// Canvas height of every figure, in SVG user units (= PNG pixels).
pub const HEIGHT: u32 = 1000;
/// Bytes of one sample of the impostor renderer's frame: depth (`f32`), sphere id (`u32`),
/// shade (`u8`).
pub const BYTES_PER_SAMPLE: u64 = 9;
/// Bytes per sphere of the impostor renderer's own list (projected, sorted by tile).
pub const BYTES_PER_SPHERE: u64 = 32;

/// An upper bound of the bytes that rendering any figure of `bed` allocates beyond the
/// packing and analysis themselves, for the memory budget of a job. Figures are drawn one at
/// a time, so the terms of different figures do not add up; each term is the worst figure's.
///
/// - The largest raster (the view's viewport, at most `WIDTH x HEIGHT`, or the surface's plot,
///   at most `WIDTH x 1200`) at 2 x 2 samples of [`BYTES_PER_SAMPLE`] bytes, its RGB
///   frame and that frame's PNG, base64 and SVG copies (each at most the frame plus a third).
/// - resvg's canvas (RGBA, at most `WIDTH x 2 HEIGHT`: `chart::canvas_height` clamps there)
///   and the embedded raster it decodes (RGBA).
/// - Per sphere, the renderer's sorted list ([`BYTES_PER_SPHERE`], twice: periodic
///   images).
/// - The section's discs, 192 bytes each (a `Disc` and its `<circle>` text): spheres cut by a
///   plane lie inside a slab `2 d_max` thick, so at most `2 d_max Lx H / v_min` of them (`v_min`
///   the smallest sphere's volume: spheres do not overlap), and never more than all of them.
/// - 16 MB for plotters' and resvg's own working sets.
pub fn peak_bytes(bed: &BedGeometry) -> u64 {
    let raster = u64::from(WIDTH) * u64::from(HEIGHT.max(1200));
    let canvas = u64::from(WIDTH) * 2 * u64::from(HEIGHT);
    let samples = 4 * raster * BYTES_PER_SAMPLE;
    let rgb = 3 * raster;
    let copies = rgb + rgb + rgb * 4 / 3 + rgb * 4 / 3;
    let resvg = 4 * canvas + 4 * raster;
    let fixed = samples + copies + resvg + (16 << 20);
    let v_min = std::f64::consts::PI / 6.0 * bed.d_min * bed.d_min * bed.d_min;
    let cut = (2.0 * bed.d_max * bed.lx * bed.height_um / v_min).min(bed.spheres as f64);
    let cut = if cut.is_finite() { cut.max(0.0) as u64 } else { bed.spheres };
    fixed + 2 * BYTES_PER_SPHERE * bed.spheres + 192 * cut
}
