//! Porosity along x in bins over the layer `0 <= z <= H` (docs/model.md 5).

use super::ball_cut::sphere_slab_below_volume;
use super::bins::{Bins, XBin};
use crate::memory::{OutOfMemory, try_with_capacity, try_zeroed};
use crate::packing::{Boundary, Packing, Sphere};

/// The x profile, filled sphere by sphere: bins of width `bin` over `[0, Lx)`, each the box
/// `x_lo..x_hi` by `0..Ly` by `0..h`; its porosity is `1 - V / ((x_hi - x_lo) Ly h)` with `V`
/// the exact volume of sphere material in the box (material above `h`, the surface peaks,
/// is not counted, so the profile's width-weighted mean equals the apparent porosity).
///
/// Periodic: a sphere crossing `x = 0` or `x = Lx` also fills the bins on the other side,
/// through its images at `x -+ Lx` (one image suffices: `Lx > 4 d_max`). Walls: no sphere
/// crosses. Empty when `h <= 0`.
pub(super) struct ProfileX {
    bins: Bins,
    solid: Vec<f64>,
    lx: f64,
    ly: f64,
    h: f64,
    shifts: &'static [f64],
}

impl ProfileX {
    pub fn new(p: &Packing, bin: f64, h: f64) -> Result<Self, OutOfMemory> {
        let ok = h > 0.0 && h.is_finite();
        let bins = if ok { Bins::new(bin, p.lx) } else { Bins::new(0.0, 0.0) };
        let shifts: &[f64] = match p.boundary {
            Boundary::Periodic => &[-1.0, 0.0, 1.0],
            Boundary::Walls => &[0.0],
        };
        Ok(ProfileX {
            solid: try_zeroed(bins.n, "the x profile's bins")?,
            bins,
            lx: p.lx,
            ly: p.ly,
            h,
            shifts,
        })
    }

    #[inline]
    pub fn add(&mut self, s: &Sphere) {
        let (r, z) = (s.radius, s.center.z);
        if self.bins.n == 0 || z - r >= self.h {
            return;
        }
        for &k in self.shifts {
            let c = s.center.x + k * self.lx;
            if let Some((i0, i1)) = self.bins.range(c - r, c + r) {
                for (i, v) in self.solid.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                    *v +=
                        sphere_slab_below_volume(r, c, z, self.bins.lo(i), self.bins.hi(i), self.h);
                }
            }
        }
    }

    pub fn finish(self) -> Result<Vec<XBin>, OutOfMemory> {
        if self.bins.n == 0 {
            return Ok(Vec::new());
        }
        let (bins, ly, h) = (self.bins, self.ly, self.h);
        let mut rows = try_with_capacity(bins.n, "the x profile's rows")?;
        rows.extend(self.solid.iter().enumerate().map(|(i, v)| {
            let (lo, hi) = (bins.lo(i), bins.hi(i));
            XBin { x_lo_um: lo, x_hi_um: hi, porosity: 1.0 - v / ((hi - lo) * ly * h) }
        }));
        Ok(rows)
    }
}
