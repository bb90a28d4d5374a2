//! The grid's layout: its levels (column counts and sides, the store of their columns, the
//! largest radius each holds), where a sphere goes and its insertion, the bytes the grid
//! holds and the estimate of them before any is built (see the module doc of `grid`).

use super::columns::{Columns, Dense, Entry, Sparse, capacity_hint};
use crate::engine::EngineError;
use crate::math::{Real, Vec3, portable};

/// A level is dense when it has at most this many columns per sphere the job will drop ...
pub const DENSE_COLUMNS_PER_SPHERE: u128 = 4;
/// ... or at most this many columns whatever the count (2 MB of column vectors).
pub const DENSE_COLUMNS_ALWAYS: u128 = 1 << 16;
/// Column indices along x and y are kept below this (a huge box gets wider columns), so that
/// a column fits a 64-bit key.
pub(super) const MAX_CELLS_PER_AXIS: f64 = (1u64 << 31) as f64;

#[derive(Clone, Debug)]
pub(super) struct Level {
    /// Column counts along x and y, `>= 1`; column sides `cx = Lx / nx >= s_k`, `cy` likewise.
    pub(super) nx: usize,
    pub(super) ny: usize,
    pub(super) inv_cx: Real,
    pub(super) inv_cy: Real,
    /// `s_k`, micrometres: the height of the bands in which a free-fall query descends.
    pub(super) cz: Real,
    pub(super) columns: Columns,
    /// Largest radius stored on this level (0 while empty).
    pub(super) r_max: Real,
    pub(super) count: usize,
}

/// The hierarchical grid over a bed of `lx x ly` micrometres.
#[derive(Clone, Debug)]
pub struct HGrid {
    pub(super) levels: Vec<Level>,
    pub(super) d_max: Real,
    pub(super) periodic: bool,
    /// The bed's sides, micrometres.
    pub(super) lx: Real,
    pub(super) ly: Real,
    /// Spheres inserted (ids must arrive as 0, 1, 2, ...).
    count: u32,
}

/// A column of one level: level `level`, indices `(ix, iy)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnId {
    pub level: usize,
    pub ix: usize,
    pub iy: usize,
}

/// Whether a level of `columns` columns is stored densely for a job of `spheres` spheres.
fn dense_level(columns: u128, spheres: u64) -> bool {
    columns <= DENSE_COLUMNS_ALWAYS
        || columns <= DENSE_COLUMNS_PER_SPHERE.saturating_mul(spheres as u128)
}

/// Columns of level `k` along one side `l`: `floor(l / s_k)`, kept in `[1, 2^31]`.
fn level_cells(l: Real, s: Real) -> usize {
    (l / s).floor().clamp(1.0, MAX_CELLS_PER_AXIS) as usize
}

impl HGrid {
    /// A grid for diameters in `[d_min, d_max]` (micrometres) over `lx x ly`, for a job that
    /// will place about `spheres` spheres (it decides which levels are dense; any count is
    /// correct, a close one is fastest).
    pub fn new(lx: Real, ly: Real, d_min: Real, d_max: Real, periodic: bool, spheres: u64) -> Self {
        let ratio = (d_max / d_min).max(1.0);
        let n_levels = (portable::log2(ratio).floor() as usize + 1).min(24);
        let levels = (0..n_levels)
            .map(|k| {
                let s = d_max / (1u64 << k) as Real;
                let (nx, ny) = (level_cells(lx, s), level_cells(ly, s));
                let count = nx as u128 * ny as u128;
                let columns = if dense_level(count, spheres) {
                    let hint = capacity_hint(spheres, count);
                    Columns::Dense(Dense { nx, count: nx * ny, hint, ..Dense::default() })
                } else {
                    Columns::Sparse(Sparse::default())
                };
                Level {
                    nx,
                    ny,
                    inv_cx: nx as Real / lx,
                    inv_cy: ny as Real / ly,
                    cz: s,
                    columns,
                    r_max: 0.0,
                    count: 0,
                }
            })
            .collect();
        Self { levels, d_max, periodic, lx, ly, count: 0 }
    }

    fn level_of(&self, radius: Real) -> usize {
        let ratio = self.d_max / (2.0 * radius);
        let k = if ratio <= 1.0 { 0 } else { portable::log2(ratio).floor() as usize };
        k.min(self.levels.len() - 1)
    }

    /// Inserts sphere `id` (ids must arrive as 0, 1, 2, ...) with centre `c` wrapped into the
    /// domain and radius `radius`. Fails only when memory runs out.
    pub fn insert(&mut self, id: u32, c: Vec3, radius: Real) -> Result<(), EngineError> {
        self.insert_at(self.column_of(&c, radius), id, c, radius)
    }

    /// [`HGrid::insert`] into `at`, the sphere's [`HGrid::column_of`] (worked out ahead).
    pub fn insert_at(
        &mut self,
        at: ColumnId,
        id: u32,
        c: Vec3,
        radius: Real,
    ) -> Result<(), EngineError> {
        debug_assert_eq!(id, self.count);
        debug_assert_eq!(at, self.column_of(&c, radius));
        let l = &mut self.levels[at.level];
        l.columns.insert(at.ix, at.iy, Entry { x: c.x, y: c.y, z: c.z, r: radius, id })?;
        l.r_max = l.r_max.max(radius);
        l.count += 1;
        self.count += 1;
        Ok(())
    }

    /// Takes sphere `id` (centre `c` and `radius` as inserted) out of the grid: a spread
    /// layer's strike-off and releases (docs/model.md 7.2). Its level's largest radius stays
    /// as it was (an upper bound, so queries still visit every sphere that could touch).
    /// Returns whether it was there.
    pub fn remove(&mut self, id: u32, c: &Vec3, radius: Real) -> bool {
        let at = self.column_of(c, radius);
        let l = &mut self.levels[at.level];
        let removed = l.columns.remove(at.ix, at.iy, id);
        if removed {
            l.count -= 1;
        }
        removed
    }

    /// Puts sphere `id`, taken out by [`HGrid::remove`], back with centre `c` (wrapped).
    pub fn reinsert(&mut self, id: u32, c: Vec3, radius: Real) -> Result<(), EngineError> {
        let at = self.column_of(&c, radius);
        let l = &mut self.levels[at.level];
        l.columns.insert(at.ix, at.iy, Entry { x: c.x, y: c.y, z: c.z, r: radius, id })?;
        l.r_max = l.r_max.max(radius);
        l.count += 1;
        Ok(())
    }

    /// The grid with its next id set to `first` (a spread layer poured on a fresh grid keeps
    /// the job's drop indices as ids, docs/model.md 7.2).
    pub fn starting_at(mut self, first: u32) -> Self {
        self.count = first;
        self
    }

    /// Whether inserting a sphere of `radius` into `at` (its [`HGrid::column_of`]) would
    /// raise the largest radius of its level (or make the level non-empty): every query
    /// would then reach further (`parallel`).
    pub fn raises_r_max(&self, at: &ColumnId, radius: Real) -> bool {
        radius > self.levels[at.level].r_max
    }

    /// Where a sphere of `radius` centred at `c` (wrapped) is stored: its level and
    /// column, as [`HGrid::visit_ranges`] tests them.
    pub fn column_of(&self, c: &Vec3, radius: Real) -> ColumnId {
        let k = self.level_of(radius);
        let l = &self.levels[k];
        let ix = ((c.x * l.inv_cx).floor() as usize).min(l.nx - 1);
        let iy = ((c.y * l.inv_cy).floor() as usize).min(l.ny - 1);
        ColumnId { level: k, ix, iy }
    }

    /// The largest diameter the grid was built for, micrometres.
    pub fn d_max(&self) -> Real {
        self.d_max
    }

    /// Bytes held by the grid (for the benchmark's memory figure and the tests).
    pub fn heap_bytes(&self) -> usize {
        self.levels.capacity() * std::mem::size_of::<Level>()
            + self.levels.iter().map(|l| l.columns.heap_bytes()).sum::<usize>()
    }

    /// Whether level `k` stores its columns sparsely (tests).
    #[cfg(test)]
    pub(super) fn is_sparse(&self, k: usize) -> bool {
        matches!(self.levels[k].columns, Columns::Sparse(_))
    }
}

/// Resident bytes, at most, per sphere beyond a dense level's column vectors: its 40-byte
/// entry in a column sized half as much again as its share and two more (`capacity_hint`),
/// and the allocator's header of a column of one or two.
pub const ENTRY_BYTES: f64 = 96.0;
/// Resident bytes, at most, that a sparse level holds per occupied column (there are at most
/// as many as spheres): its hash-map slot (an 8-byte key and a 24-byte vector, held twice
/// while the table grows: 64) and the control bytes of up to three tables (7).
pub const SPARSE_COLUMN_BYTES: f64 = 72.0;

/// Upper bounds of the bytes a grid over an `lx x ly` bed of diameters in `[d_min, d_max]`
/// holds resident at its peak, before any is built (for the job's memory budget), as
/// `(columns, entries)`: the columns are what the box drives, 32 bytes a column of every
/// dense level (its vector and its top height) and, if a level is sparse,
/// [`SPARSE_COLUMN_BYTES`] per sphere; the entries are what the count drives,
/// [`ENTRY_BYTES`] per sphere. The bed's height does not enter: the columns hold spheres, not
/// layers.
pub fn footprint_bytes(lx: Real, ly: Real, d_min: Real, d_max: Real, spheres: u64) -> (f64, f64) {
    let ratio = (d_max / d_min).max(1.0);
    let n_levels = (portable::log2(ratio).floor() as usize + 1).min(24);
    let n = spheres as f64;
    let mut bytes = 0.0;
    let mut sparse = false;
    for k in 0..n_levels {
        let s = d_max / (1u64 << k) as Real;
        let (nx, ny) = (level_cells(lx, s), level_cells(ly, s));
        if dense_level(nx as u128 * ny as u128, spheres) {
            bytes += 32.0 * nx as f64 * ny as f64;
        } else {
            sparse = true;
        }
    }
    if sparse {
        bytes += SPARSE_COLUMN_BYTES * n;
    }
    (bytes, ENTRY_BYTES * n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_dense_level_is_out_of_memory() {
        // A job of 2^64 spheres over a box of 10^12 um: dense columns past any address space.
        let mut g = HGrid::new(1e12, 1e12, 1.0, 1.0, true, u64::MAX);
        let e = g.insert(0, Vec3::new(1.0, 1.0, 0.5), 0.5).unwrap_err();
        assert!(
            matches!(e, EngineError::OutOfMemory(crate::memory::OutOfMemory { what: "the neighbour grid", bytes }) if bytes > 1 << 60),
            "{e:?}"
        );
    }
}
