//! Bulk and apparent packing fraction from exact sphere-slab volumes (docs/model.md 5).

use super::slab_volume::sphere_slab_volume;
use crate::packing::Sphere;

/// The bulk slab `[2 d_max, H - 2 d_max - 2 s_H]` [choice, docs/model.md 5]; `None` when empty.
pub(super) fn bulk_slab(d_max: f64, h: f64, s_h: f64) -> Option<[f64; 2]> {
    let lo = 2.0 * d_max;
    let hi = h - 2.0 * d_max - 2.0 * s_h;
    (hi > lo).then_some([lo, hi])
}

/// The solid fraction of the layer `lo <= z <= hi` over the whole domain, added sphere by
/// sphere: the exact volume of every sphere inside it over `Lx Ly (hi - lo)`. Needs `hi > lo`.
pub(super) struct SlabSolid {
    lo: f64,
    hi: f64,
    solid: f64,
}

impl SlabSolid {
    pub fn new(lo: f64, hi: f64) -> Self {
        SlabSolid { lo, hi, solid: 0.0 }
    }

    #[inline]
    pub fn add(&mut self, s: &Sphere) {
        self.solid += sphere_slab_volume(s.radius, s.center.z, self.lo, self.hi);
    }

    /// The packing fraction over a bed of `area` square micrometres.
    pub fn fraction(&self, area: f64) -> f64 {
        self.solid / (area * (self.hi - self.lo))
    }
}
