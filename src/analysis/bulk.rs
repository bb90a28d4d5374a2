//! Bulk and apparent packing fraction from exact sphere-slab volumes (docs/model.md 5).

use super::slab_volume::sphere_slab_volume;
use crate::packing::Packing;

/// The bulk slab `[2 d_max, H - 2 d_max - 2 s_H]` [choice, docs/model.md 5]; `None` when empty.
pub(super) fn bulk_slab(d_max: f64, h: f64, s_h: f64) -> Option<[f64; 2]> {
    let lo = 2.0 * d_max;
    let hi = h - 2.0 * d_max - 2.0 * s_h;
    (hi > lo).then_some([lo, hi])
}

/// Solid fraction of the layer `lo <= z <= hi` over the whole domain: the exact volume of
/// every sphere inside it over `Lx Ly (hi - lo)`. Needs `hi > lo`.
pub(super) fn packing_fraction(p: &Packing, lo: f64, hi: f64) -> f64 {
    let solid: f64 =
        p.spheres.iter().map(|s| sphere_slab_volume(s.radius, s.center.z, lo, hi)).sum();
    solid / (p.lx * p.ly * (hi - lo))
}
