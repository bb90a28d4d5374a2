//! The column surface of a bed (docs/model.md 5): its mean height and roughness.

use crate::memory::{OutOfMemory, try_with_capacity, try_zeroed};
use crate::packing::{Packing, Sphere};
use serde::{Deserialize, Serialize};

/// The bed's surface seen as a grid of columns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    /// Columns per axis, `floor(L / d_max)` (at least 1), so a column is at least `d_max`
    /// wide; 1 by 1 for an empty bed.
    pub columns_x: usize,
    /// Columns along y.
    pub columns_y: usize,
    /// Mean column height `H`, micrometres. A column's height is the highest sphere top
    /// `z + r` among the centres in it, 0 for an empty column.
    pub height_mean_um: f64,
    /// Population standard deviation `s_H` of the column heights, micrometres.
    pub roughness_um: f64,
}

use crate::packing::surface_columns as columns;

/// The column of coordinate `x` on a side split into `n` columns of width `w`; a centre on
/// or past the far edge (walls, round-off) goes to the last column.
#[inline]
pub(super) fn column_of(x: f64, w: f64, n: usize) -> usize {
    let i = (x / w).floor();
    if i <= 0.0 { 0 } else { (i as usize).min(n - 1) }
}

/// Column counts above which a bed is analysed column by touched column rather than as a
/// dense array: more than this many columns per sphere (plus a floor below which the array
/// costs nothing). A 10 cm bed of a few micron spheres has 10^10 columns and a handful of
/// spheres.
const SPARSE_COLUMNS_PER_SPHERE: usize = 8;
const DENSE_COLUMNS_ALWAYS: usize = 1 << 20;

/// The most columns a bed of `spheres` spheres is analysed with as a dense array.
pub(super) fn dense_limit(spheres: u64) -> u64 {
    (DENSE_COLUMNS_ALWAYS as u64).max((SPARSE_COLUMNS_PER_SPHERE as u64).saturating_mul(spheres))
}

/// The surface's columns, filled sphere by sphere: a dense array, or the touched columns of
/// a sparse bed.
pub(super) struct SurfaceColumns {
    nx: usize,
    ny: usize,
    wx: f64,
    wy: f64,
    cols: Columns,
}

enum Columns {
    /// Every column's height, `iy * nx + ix`.
    Dense(Vec<f64>),
    /// `(column, height)` of every sphere, reduced in [`SurfaceColumns::finish`].
    Sparse(Vec<(u64, f64)>),
}

impl SurfaceColumns {
    /// The columns of `p` for the largest diameter `d_max`.
    pub fn new(p: &Packing, d_max: f64) -> Result<Self, OutOfMemory> {
        let nx = columns(p.lx, d_max);
        let ny = columns(p.ly, d_max);
        let n_cols = nx as f64 * ny as f64;
        let cols = if n_cols <= dense_limit(p.spheres.len() as u64) as f64 {
            Columns::Dense(try_zeroed(nx * ny, "the surface columns")?)
        } else {
            Columns::Sparse(try_with_capacity(p.spheres.len(), "the surface columns")?)
        };
        Ok(SurfaceColumns { nx, ny, wx: p.lx / nx as f64, wy: p.ly / ny as f64, cols })
    }

    #[inline]
    pub fn add(&mut self, s: &Sphere) {
        let i = column_of(s.center.x, self.wx, self.nx) as u64
            + self.nx as u64 * column_of(s.center.y, self.wy, self.ny) as u64;
        let top = s.center.z + s.radius;
        match &mut self.cols {
            Columns::Dense(h) => h[i as usize] = h[i as usize].max(top),
            Columns::Sparse(v) => v.push((i, top)),
        }
    }

    pub fn finish(self) -> Surface {
        let n_cols = self.nx as f64 * self.ny as f64;
        let (mean, var) = match self.cols {
            Columns::Dense(top) => {
                let n = top.len() as f64;
                let mean = top.iter().sum::<f64>() / n;
                (mean, top.iter().map(|t| (t - mean) * (t - mean)).sum::<f64>() / n)
            }
            Columns::Sparse(mut touched) => {
                // The touched columns in column order (so the sum adds the same terms in the
                // same order as the dense array, whose other terms are zeros); every untouched
                // column is 0 high and adds `mean^2` to the variance.
                touched.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
                touched.dedup_by_key(|c| c.0);
                let mean = touched.iter().map(|c| c.1).sum::<f64>() / n_cols;
                let dev = touched.iter().map(|c| (c.1 - mean) * (c.1 - mean)).sum::<f64>();
                let empty = n_cols - touched.len() as f64;
                (mean, (dev + empty * mean * mean) / n_cols)
            }
        };
        Surface {
            columns_x: self.nx,
            columns_y: self.ny,
            height_mean_um: mean,
            roughness_um: var.sqrt(),
        }
    }
}
