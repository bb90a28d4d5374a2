//! Porosity along x in bins over the layer `0 <= z <= H` (docs/model.md 5).

use super::ball_cut::sphere_slab_below_volume;
use super::bins::{Bins, XBin};
use crate::machine::{OutOfMemory, try_with_capacity, try_zeroed};
use crate::packing::{Boundary, Packing};

/// Bins of width `bin` over `[0, Lx)`, each the box `x_lo..x_hi` by `0..Ly` by `0..h`; its
/// porosity is `1 - V / ((x_hi - x_lo) Ly h)` with `V` the exact volume of sphere material in
/// the box (material above `h`, the surface peaks, is not counted, so the profile's
/// width-weighted mean equals the apparent porosity).
///
/// Periodic: a sphere crossing `x = 0` or `x = Lx` also fills the bins on the other side, through
/// its images at `x -+ Lx` (one image suffices: `Lx > 4 d_max`). Walls: no sphere crosses.
/// Empty when `h <= 0`.
pub(super) fn profile_x(p: &Packing, bin: f64, h: f64) -> Result<Vec<XBin>, OutOfMemory> {
    if h <= 0.0 || !h.is_finite() {
        return Ok(Vec::new());
    }
    let bins = Bins::new(bin, p.lx);
    let mut solid: Vec<f64> = try_zeroed(bins.n, "the x profile's bins")?;
    let shifts: &[f64] = match p.boundary {
        Boundary::Periodic => &[-1.0, 0.0, 1.0],
        Boundary::Walls => &[0.0],
    };
    for s in &p.spheres {
        let (r, z) = (s.radius, s.center.z);
        if z - r >= h {
            continue;
        }
        for &k in shifts {
            let c = s.center.x + k * p.lx;
            if let Some((i0, i1)) = bins.range(c - r, c + r) {
                for (i, v) in solid.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                    *v += sphere_slab_below_volume(r, c, z, bins.lo(i), bins.hi(i), h);
                }
            }
        }
    }
    let mut rows = try_with_capacity(bins.n, "the x profile's rows")?;
    rows.extend(solid.iter().enumerate().map(|(i, v)| {
        let (lo, hi) = (bins.lo(i), bins.hi(i));
        XBin { x_lo_um: lo, x_hi_um: hi, porosity: 1.0 - v / ((hi - lo) * p.ly * h) }
    }));
    Ok(rows)
}
