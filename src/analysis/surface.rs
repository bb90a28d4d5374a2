//! The column surface of a bed (docs/model.md 5): its mean height and roughness.

use crate::packing::Packing;
use serde::{Deserialize, Serialize};

/// The bed's surface seen as a grid of columns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    /// Columns per axis, `floor(L / d_max)` (at least 1), so a column is at least `d_max`
    /// wide; 1 by 1 for an empty bed.
    pub columns_x: usize,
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

pub(super) fn surface(p: &Packing, d_max: f64) -> Surface {
    let nx = columns(p.lx, d_max);
    let ny = columns(p.ly, d_max);
    let (wx, wy) = (p.lx / nx as f64, p.ly / ny as f64);
    let mut top = vec![0.0f64; nx * ny];
    for s in &p.spheres {
        let i = column_of(s.center.x, wx, nx) + nx * column_of(s.center.y, wy, ny);
        top[i] = top[i].max(s.center.z + s.radius);
    }
    let n = top.len() as f64;
    let mean = top.iter().sum::<f64>() / n;
    let var = top.iter().map(|t| (t - mean) * (t - mean)).sum::<f64>() / n;
    Surface { columns_x: nx, columns_y: ny, height_mean_um: mean, roughness_um: var.sqrt() }
}
