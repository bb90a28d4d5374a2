//! The running mean surface height of the bed (docs/model.md 5): `floor(L / d_max)` columns per
//! axis, each as high as the highest sphere top among the centres in it; the job stops when
//! the mean reaches its layer height. Updated in O(1) per placed sphere.

use crate::math::Real;
use crate::packing::surface_columns;

#[derive(Clone, Debug)]
pub struct SurfaceTracker {
    nx: usize,
    ny: usize,
    inv_wx: Real,
    inv_wy: Real,
    heights: Vec<Real>,
    sum: Real,
}

impl SurfaceTracker {
    /// Columns over `lx x ly` for the largest diameter `d_max` (all micrometres).
    pub fn new(lx: Real, ly: Real, d_max: Real) -> Self {
        let nx = surface_columns(lx, d_max);
        let ny = surface_columns(ly, d_max);
        Self {
            nx,
            ny,
            inv_wx: nx as Real / lx,
            inv_wy: ny as Real / ly,
            heights: vec![0.0; nx * ny],
            sum: 0.0,
        }
    }

    /// Records a sphere of centre `(x, y, z)` (inside the domain) and radius `r`.
    pub fn add(&mut self, x: Real, y: Real, z: Real, r: Real) {
        let ix = ((x * self.inv_wx) as usize).min(self.nx - 1);
        let iy = ((y * self.inv_wy) as usize).min(self.ny - 1);
        let h = &mut self.heights[iy * self.nx + ix];
        let top = z + r;
        if top > *h {
            self.sum += top - *h;
            *h = top;
        }
    }

    /// Mean column height, micrometres.
    pub fn mean(&self) -> Real {
        self.sum / self.heights.len() as Real
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_counts_empty_columns_as_zero() {
        let mut s = SurfaceTracker::new(10.0, 10.0, 5.0);
        s.add(1.0, 1.0, 2.0, 1.0);
        assert_eq!(s.mean(), 3.0 / 4.0);
        s.add(1.5, 1.5, 1.0, 1.0); // lower: no change
        assert_eq!(s.mean(), 3.0 / 4.0);
        s.add(9.9, 9.9, 5.0, 1.0);
        assert_eq!(s.mean(), 9.0 / 4.0);
    }
}
