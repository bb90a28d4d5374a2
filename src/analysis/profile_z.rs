//! Porosity along z in bins, from exact sphere-slab volumes (docs/model.md 5).

use super::bins::{Bins, ZBin};
use super::slab_volume::sphere_slab_volume;
use crate::memory::{OutOfMemory, try_with_capacity, try_zeroed};
use crate::packing::Sphere;

/// The z profile, filled sphere by sphere: bins of width `bin` from `z = 0` to the top of the
/// highest sphere; each bin's porosity is `1 - V / (Lx Ly (z_hi - z_lo))` with `V` the exact
/// volume of every sphere inside it. Each sphere touches only the bins it overlaps. Empty for
/// an empty bed.
pub(super) struct ProfileZ {
    bins: Bins,
    solid: Vec<f64>,
    area: f64,
}

impl ProfileZ {
    /// Bins up to `top` (the highest sphere's top) over a bed of `area` square micrometres.
    pub fn new(bin: f64, top: f64, area: f64) -> Result<Self, OutOfMemory> {
        let bins = Bins::new(bin, top);
        Ok(ProfileZ { solid: try_zeroed(bins.n, "the z profile's bins")?, bins, area })
    }

    #[inline]
    pub fn add(&mut self, s: &Sphere) {
        let (c, r) = (s.center.z, s.radius);
        if let Some((i0, i1)) = self.bins.range(c - r, c + r) {
            for (i, v) in self.solid.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                *v += sphere_slab_volume(r, c, self.bins.lo(i), self.bins.hi(i));
            }
        }
    }

    pub fn finish(self) -> Result<Vec<ZBin>, OutOfMemory> {
        let (bins, area) = (self.bins, self.area);
        let mut rows = try_with_capacity(bins.n, "the z profile's rows")?;
        rows.extend(self.solid.iter().enumerate().map(|(i, v)| {
            let (lo, hi) = (bins.lo(i), bins.hi(i));
            ZBin { z_lo_um: lo, z_hi_um: hi, porosity: 1.0 - v / (area * (hi - lo)) }
        }));
        Ok(rows)
    }
}
