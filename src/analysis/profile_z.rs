//! Porosity along z in bins, from exact sphere-slab volumes (docs/model.md 5).

use super::bins::{Bins, ZBin};
use super::slab_volume::sphere_slab_volume;
use crate::machine::{OutOfMemory, try_with_capacity, try_zeroed};
use crate::packing::Packing;

/// Bins of width `bin` from `z = 0` to the top of the highest sphere; each bin's porosity is
/// `1 - V / (Lx Ly (z_hi - z_lo))` with `V` the exact volume of every sphere inside it. Each
/// sphere touches only the bins it overlaps. Empty for an empty bed.
pub(super) fn profile_z(p: &Packing, bin: f64) -> Result<Vec<ZBin>, OutOfMemory> {
    let top = p.spheres.iter().map(|s| s.center.z + s.radius).fold(0.0, f64::max);
    let bins = Bins::new(bin, top);
    let mut solid: Vec<f64> = try_zeroed(bins.n, "the z profile's bins")?;
    for s in &p.spheres {
        let (c, r) = (s.center.z, s.radius);
        if let Some((i0, i1)) = bins.range(c - r, c + r) {
            for (i, v) in solid.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                *v += sphere_slab_volume(r, c, bins.lo(i), bins.hi(i));
            }
        }
    }
    let area = p.lx * p.ly;
    let mut rows = try_with_capacity(bins.n, "the z profile's rows")?;
    rows.extend(solid.iter().enumerate().map(|(i, v)| {
        let (lo, hi) = (bins.lo(i), bins.hi(i));
        ZBin { z_lo_um: lo, z_hi_um: hi, porosity: 1.0 - v / (area * (hi - lo)) }
    }));
    Ok(rows)
}
