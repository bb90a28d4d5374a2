//! The running mean surface height of the bed (docs/model.md 5): `floor(L / d_max)` columns per
//! axis, each as high as the highest sphere top among the centres in it; the job stops when
//! the mean reaches its layer height. Updated in O(1) per placed sphere.
//!
//! The column heights are stored densely (an array over all columns) unless the columns
//! outnumber the spheres the job will drop by far ([`DENSE_COLUMNS_PER_SPHERE`]): then only
//! the columns a sphere has touched are kept, in a hash map, and an absent column is 0. The
//! mean is the same either way, to the bit: it is the running sum of the height increases
//! (in drop order) over the count of all columns.

use super::EngineError;
use super::cell_hash::CellHash;
use crate::math::Real;
use crate::memory::{map_bytes, reserve_entry, reserve_exact};
use crate::packing::surface_columns;
use std::collections::HashMap;

/// Dense storage when there are at most this many columns per sphere the job will drop ...
pub const DENSE_COLUMNS_PER_SPHERE: u128 = 4;
/// ... or at most this many columns whatever the count (512 kB).
pub const DENSE_COLUMNS_ALWAYS: u128 = 1 << 16;

/// What the surface's allocations are reported as.
const WHAT: &str = "the surface height map";

/// Resident bytes, at most, per touched column of a sparse surface (a 16-byte slot, held
/// twice while the table grows, and the control bytes of up to three tables).
pub const SPARSE_COLUMN_BYTES: f64 = 48.0;

/// Columns along x, along y and in all over `lx x ly` for `d_max`. At most 2^31 per axis,
/// so a column fits a 64-bit key (a wider bed's columns would be narrower than `d_max`
/// only beyond 2^31 diameters).
fn columns(lx: Real, ly: Real, d_max: Real) -> (usize, usize, u128) {
    let nx = surface_columns(lx, d_max).min(1 << 31);
    let ny = surface_columns(ly, d_max).min(1 << 31);
    (nx, ny, nx as u128 * ny as u128)
}

/// Whether `count` columns are stored densely for a job of `spheres` spheres.
fn is_dense(count: u128, spheres: u64) -> bool {
    count <= DENSE_COLUMNS_ALWAYS
        || count <= DENSE_COLUMNS_PER_SPHERE.saturating_mul(spheres as u128)
}

/// An upper bound of the bytes the surface holds resident over `lx x ly` for `d_max`
/// with `spheres` spheres (for the job's memory budget).
pub fn footprint_bytes(lx: Real, ly: Real, d_max: Real, spheres: u64) -> f64 {
    let (_, _, count) = columns(lx, ly, d_max);
    if is_dense(count, spheres) { 8.0 * count as f64 } else { SPARSE_COLUMN_BYTES * spheres as f64 }
}

#[derive(Clone, Debug)]
enum Heights {
    /// Every column, `iy * nx + ix`.
    Dense(Vec<Real>),
    /// Only the touched columns, keyed `iy << 32 | ix`.
    Sparse(HashMap<u64, Real, CellHash>),
}

#[derive(Clone, Debug)]
pub struct SurfaceTracker {
    nx: usize,
    ny: usize,
    inv_wx: Real,
    inv_wy: Real,
    heights: Heights,
    /// `nx * ny` as a float: the denominator of the mean.
    columns: Real,
    /// Sum of the column heights, micrometres.
    sum: Real,
    /// The height every column must reach for [`SurfaceTracker::covered`] (a spread layer's
    /// pour, docs/model.md 7.2); `+inf` when no pour asks.
    cover: Real,
    /// Columns lower than `cover`.
    below: u128,
}

impl SurfaceTracker {
    /// Columns over `lx x ly` for the largest diameter `d_max` (all micrometres), for a job
    /// that will drop about `spheres` spheres.
    pub fn new(lx: Real, ly: Real, d_max: Real, spheres: u64) -> Result<Self, EngineError> {
        let (nx, ny, count) = columns(lx, ly, d_max);
        let heights = if is_dense(count, spheres) {
            let mut v = Vec::new();
            reserve_exact(&mut v, count as usize, WHAT)?;
            v.resize(count as usize, 0.0);
            Heights::Dense(v)
        } else {
            Heights::Sparse(HashMap::default())
        };
        Ok(Self {
            nx,
            ny,
            inv_wx: nx as Real / lx,
            inv_wy: ny as Real / ly,
            heights,
            columns: count as Real,
            sum: 0.0,
            cover: Real::INFINITY,
            below: count,
        })
    }

    /// From now on, [`SurfaceTracker::covered`] says whether every column stands at least
    /// `target` high (micrometres). O(columns) once.
    pub fn set_cover(&mut self, target: Real) {
        let total = self.nx as u128 * self.ny as u128;
        let reached = match &self.heights {
            Heights::Dense(v) => v.iter().filter(|&&h| h >= target).count(),
            Heights::Sparse(m) => m.values().filter(|&&h| h >= target).count(),
        };
        self.cover = target;
        self.below = total - reached as u128;
    }

    /// Whether every column stands at least as high as [`SurfaceTracker::set_cover`]'s
    /// target (never before it is set).
    pub fn covered(&self) -> bool {
        self.below == 0 && self.cover.is_finite()
    }

    /// Records a sphere of centre `(x, y, z)` (inside the domain) and radius `r`.
    pub fn add(&mut self, x: Real, y: Real, z: Real, r: Real) -> Result<(), EngineError> {
        let ix = ((x * self.inv_wx) as usize).min(self.nx - 1);
        let iy = ((y * self.inv_wy) as usize).min(self.ny - 1);
        let h = match &mut self.heights {
            Heights::Dense(v) => &mut v[iy * self.nx + ix],
            Heights::Sparse(m) => {
                reserve_entry(m, WHAT)?;
                m.entry(((iy as u64) << 32) | ix as u64).or_insert(0.0)
            }
        };
        let top = z + r;
        if top > *h {
            if *h < self.cover && top >= self.cover {
                self.below -= 1;
            }
            self.sum += top - *h;
            *h = top;
        }
        Ok(())
    }

    /// Mean column height, micrometres.
    pub fn mean(&self) -> Real {
        self.sum / self.columns
    }

    /// Bytes held (for the engine's memory figure).
    pub fn heap_bytes(&self) -> usize {
        match &self.heights {
            Heights::Dense(v) => v.capacity() * std::mem::size_of::<Real>(),
            Heights::Sparse(m) => map_bytes(m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_counts_empty_columns_as_zero() {
        let mut s = SurfaceTracker::new(10.0, 10.0, 5.0, 3).unwrap();
        s.add(1.0, 1.0, 2.0, 1.0).unwrap();
        assert_eq!(s.mean(), 3.0 / 4.0);
        s.add(1.5, 1.5, 1.0, 1.0).unwrap(); // lower: no change
        assert_eq!(s.mean(), 3.0 / 4.0);
        s.add(9.9, 9.9, 5.0, 1.0).unwrap();
        assert_eq!(s.mean(), 9.0 / 4.0);
    }

    #[test]
    fn cover_counts_the_columns_below_the_target() {
        // Four columns of 5 um; a target of 3 um.
        let mut s = SurfaceTracker::new(10.0, 10.0, 5.0, 3).unwrap();
        s.add(1.0, 1.0, 2.5, 1.0).unwrap();
        s.set_cover(3.0);
        assert!(!s.covered());
        for (x, y) in [(6.0, 1.0), (1.0, 6.0)] {
            s.add(x, y, 2.0, 1.0).unwrap();
        }
        assert!(!s.covered(), "one column is still empty");
        s.add(6.0, 6.0, 1.5, 1.0).unwrap();
        assert!(!s.covered(), "2.5 is below the target");
        s.add(9.0, 9.0, 2.0, 1.0).unwrap();
        assert!(s.covered());
        // Sparse columns count the same.
        let mut sparse = SurfaceTracker::new(100_000.0, 1.0, 1.0, 1).unwrap();
        assert!(matches!(sparse.heights, Heights::Sparse(_)));
        sparse.set_cover(0.5);
        for i in 0..100_000 {
            assert!(!sparse.covered());
            sparse.add(i as Real + 0.5, 0.5, 0.5, 0.5).unwrap();
        }
        assert!(sparse.covered());
    }

    #[test]
    fn sparse_columns_give_the_dense_mean_to_the_bit() {
        // 10^6 columns: dense for a job of a million spheres, sparse for a job of ten.
        let mut dense = SurfaceTracker::new(1000.0, 1000.0, 1.0, 1_000_000).unwrap();
        let mut sparse = SurfaceTracker::new(1000.0, 1000.0, 1.0, 10).unwrap();
        assert!(matches!(dense.heights, Heights::Dense(_)));
        assert!(matches!(sparse.heights, Heights::Sparse(_)));
        let pts = [(3.3, 4.4, 0.7), (3.9, 4.1, 1.9), (999.5, 0.2, 0.3), (500.0, 500.0, 0.1)];
        for &(x, y, z) in &pts {
            dense.add(x, y, z, 0.5).unwrap();
            sparse.add(x, y, z, 0.5).unwrap();
            assert_eq!(dense.mean().to_bits(), sparse.mean().to_bits());
        }
        assert!(sparse.heap_bytes() < 1000, "{}", sparse.heap_bytes());
    }
}
