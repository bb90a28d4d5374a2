//! Neighbour search: a hierarchical grid (after MercuryDPM's HGrid).
//!
//! Level `k` has square columns of side at least `s_k = d_max / 2^k`; a sphere of diameter
//! `d` lives in the finest level whose side is at least `d`, so `k = floor(log2(d_max / d))`,
//! clamped to the finest level (the one that still holds `d_min`). A query for a sphere of
//! radius `r` looking for touching partners visits, on each level, only the columns within
//! `r + R_k` of the query box (`R_k` the largest radius stored on that level), and in each
//! column only the spheres whose centres lie within `r + R_k` of the box in height: the cost
//! of a query is proportional to the number of spheres that could touch, and O(1) per sphere
//! on average as the bed grows. For a monodisperse bed it is a single grid of columns of
//! side `d`.
//!
//! **Layout.** A column is a vector of [`Entry`]s (centre, radius, id: 40 bytes) sorted by
//! height. A query reads each column it visits as one contiguous run, from the top down to
//! the lowest height that matters; the bed grows upwards, so an insertion is nearly always an
//! append. The candidates of one descent were placed at random times, but they sit together
//! in a few column tails, so the memory a query touches follows the bed's geometry, not the
//! drop order. Lateral indices wrap on a periodic bed and are clamped between walls.
//!
//! **Memory follows the spheres, not the box.** A level's columns are stored one of two ways
//! (`columns.rs`):
//! - *dense*: a vector of all `nx * ny` columns (32 bytes each: the vector and the column's
//!   top height) allocated on the level's first insertion: the fastest lookups;
//! - *sparse*: a hash map from an occupied column to its vector: a few tens of bytes per
//!   occupied column whatever the box, a hash lookup per column visited.
//!
//! A level is dense when its columns are at most [`DENSE_COLUMNS_PER_SPHERE`] per sphere the
//! job will drop, or fewer than [`DENSE_COLUMNS_ALWAYS`]. A ten-sphere job on a 10 cm x 10 cm
//! bed of 1 um spheres (`10^10` columns) is sparse and needs a few kilobytes. Beyond the
//! column vectors, memory is 40 bytes per sphere (and the vectors' growth slack) on either
//! store. Neither choice changes a result: the descent does not depend on the order in which
//! candidates are visited (docs/model.md 3.1).

use super::EngineError;
pub use super::columns::Entry;
use super::columns::{Column, Columns, Dense, Sparse, capacity_hint};
use super::descent::Region;
use crate::math::{Real, Vec3, det, floor_i64, max2};
use smallvec::SmallVec;

/// A level is dense when it has at most this many columns per sphere the job will drop ...
pub const DENSE_COLUMNS_PER_SPHERE: u128 = 4;
/// ... or at most this many columns whatever the count (2 MB of column vectors).
pub const DENSE_COLUMNS_ALWAYS: u128 = 1 << 16;
/// Column indices along x and y are kept below this (a huge box gets wider columns), so that
/// a column fits a 64-bit key.
const MAX_CELLS_PER_AXIS: f64 = (1u64 << 31) as f64;

#[derive(Clone, Debug)]
struct Level {
    /// Column counts along x and y, `>= 1`; column sides `cx = Lx / nx >= s_k`, `cy` likewise.
    nx: usize,
    ny: usize,
    inv_cx: Real,
    inv_cy: Real,
    /// `s_k`, micrometres: the height of the bands in which a free-fall query descends.
    cz: Real,
    columns: Columns,
    /// Largest radius stored on this level (0 while empty).
    r_max: Real,
    count: usize,
}

/// The hierarchical grid over a bed of `lx x ly` micrometres.
#[derive(Clone, Debug)]
pub struct HGrid {
    levels: Vec<Level>,
    d_max: Real,
    periodic: bool,
    /// The bed's sides, micrometres.
    lx: Real,
    ly: Real,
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

/// The column ranges of [`HGrid::visit_ranges`], per level and axis (inline up to eight
/// levels, a size ratio of 128: a speculative descent carries them, `parallel`).
#[derive(Clone, Debug)]
pub struct VisitRanges {
    levels: SmallVec<[[AxisRange; 2]; 8]>,
}

impl VisitRanges {
    /// Whether `column` lies in the ranges of its level.
    #[inline]
    pub fn contains(&self, column: &ColumnId) -> bool {
        let [x, y] = &self.levels[column.level];
        x.contains(column.ix) && y.contains(column.iy)
    }
}

/// Column indices `start, start + 1, ...` (`len` of them), wrapped at `n` (at most
/// `2^31` columns an axis, [`MAX_CELLS_PER_AXIS`], so 32 bits hold them).
#[derive(Clone, Copy, Debug)]
struct AxisRange {
    start: u32,
    len: u32,
    n: u32,
}

impl AxisRange {
    const ALL: AxisRange = AxisRange { start: 0, len: u32::MAX, n: u32::MAX };

    /// Columns `a..=b` (`0 <= a`, `a <= b + 1`, `b - a < n`) of an axis of `n`, from
    /// `a mod n` on.
    fn new(a: i64, b: i64, n: usize) -> Self {
        let n_i = n as i64;
        AxisRange { start: a.rem_euclid(n_i) as u32, len: (b - a + 1) as u32, n: n as u32 }
    }

    /// Whether index `i` (in `[0, n)`) is in the range (no division: `i` is first wrapped
    /// relative to `start`).
    #[inline]
    fn contains(&self, i: usize) -> bool {
        let (i, start) = (i as u32, self.start);
        let offset = if i >= start { i - start } else { i + (self.n - start) };
        offset < self.len
    }
}

/// A run of columns along one axis, `[start, end)`, and whether the images of its spheres
/// in the query's range are the stored positions themselves (no period to add).
type Run = (usize, usize, bool);

/// Lateral index range of a level for a coordinate interval, as up to two runs (a periodic
/// range that crosses the seam splits in two).
fn axis_cells(lo: Real, hi: Real, inv_c: Real, n: usize, periodic: bool) -> [Run; 2] {
    let a = floor_i64(lo * inv_c);
    let b = floor_i64(hi * inv_c);
    let n_i = n as i64;
    const NONE: Run = (0, 0, true);
    if a >= 0 && b < n_i {
        // Inside the domain: one run, periodic or not (the common case).
        return [(a as usize, b as usize + 1, true), NONE];
    }
    if periodic {
        if b - a + 1 >= n_i {
            return [(0, n, false), NONE];
        }
        let a_w = a.rem_euclid(n_i);
        let b_w = b.rem_euclid(n_i);
        if a_w <= b_w {
            [(a_w as usize, b_w as usize + 1, a_w == a), NONE]
        } else {
            [(a_w as usize, n, a_w == a), (0, b_w as usize + 1, b_w == b)]
        }
    } else {
        let a_c = a.clamp(0, n_i - 1);
        let b_c = b.clamp(0, n_i - 1);
        if b < 0 || a >= n_i {
            [NONE, NONE]
        } else {
            [(a_c as usize, b_c as usize + 1, true), NONE]
        }
    }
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
        let n_levels = (det::log2(ratio).floor() as usize + 1).min(24);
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
        let k = if ratio <= 1.0 { 0 } else { det::log2(ratio).floor() as usize };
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

    /// The largest distance, along x and y, beyond a region at which
    /// [`HGrid::visit_ranges`] may still report a column as visited: over the levels, the
    /// largest radius and a column side and a little more (1.001 times).
    pub fn visit_margin(&self) -> [Real; 2] {
        let m = |inv_c: Real, l: &Level| l.r_max + 1.001 / inv_c;
        self.levels
            .iter()
            .fold([0.0; 2], |a, l| [a[0].max(m(l.inv_cx, l)), a[1].max(m(l.inv_cy, l))])
    }

    /// The largest diameter the grid was built for, micrometres.
    pub fn d_max(&self) -> Real {
        self.d_max
    }

    /// Whether queries whose boxes grown by their reach lie in `region` may have visited
    /// `column`: see [`HGrid::visit_ranges`], which answers it for many columns at once.
    #[cfg(test)]
    pub fn may_visit(&self, region: &Region, column: &ColumnId) -> bool {
        self.visit_ranges(region).contains(column)
    }

    /// The columns, on every level, that queries whose boxes grown by their reach lie in
    /// `region` may have visited: the column ranges of the region grown by the level's
    /// largest radius, as [`axis_cells`] computes them (wrapped on a periodic bed), widened
    /// by a millionth of a column against rounding. Exact while the levels' largest radii
    /// stay as they are. A region without a query (or a broken one) counts as visiting all.
    pub fn visit_ranges(&self, region: &Region) -> VisitRanges {
        let finite = region.is_finite();
        let axis = |lo: Real, hi: Real, r_max: Real, inv_c: Real, n: usize| {
            let eps = 1e-6 / inv_c;
            let a = floor_i64((lo - r_max - eps) * inv_c);
            let b = floor_i64((hi + r_max + eps) * inv_c);
            let n_i = n as i64;
            if !finite || a > b || (self.periodic && b - a + 1 >= n_i) {
                AxisRange::ALL
            } else if self.periodic {
                AxisRange::new(a, b, n)
            } else {
                let (a, b) = (a.max(0), b.min(n_i - 1));
                // Beyond a wall: no column (`a = b + 1`).
                AxisRange::new(a, b.max(a - 1), n)
            }
        };
        let levels = self
            .levels
            .iter()
            .map(|l| {
                [
                    axis(region.lo[0], region.hi[0], l.r_max, l.inv_cx, l.nx),
                    axis(region.lo[1], region.hi[1], l.r_max, l.inv_cy, l.ny),
                ]
            })
            .collect();
        VisitRanges { levels }
    }

    /// Whether a query over `[lo, hi]` (grown by `g`) on level `l` is narrow enough that a
    /// run's "no period to add" is the minimum image, relative to any point within `d_max` of
    /// the query, of every sphere visited: the query with its columns spans less than `0.45`
    /// of a period on both axes (always between walls).
    #[inline]
    fn narrow(&self, l: &Level, lo: &Vec3, hi: &Vec3, g: Real) -> bool {
        let span = |lo: Real, hi: Real, inv_c: Real| hi - lo + 2.0 * (g + 1.0 / inv_c + self.d_max);
        !self.periodic
            || (span(lo.x, hi.x, l.inv_cx) < 0.45 * self.lx
                && span(lo.y, hi.y, l.inv_cy) < 0.45 * self.ly)
    }

    /// Calls `f(e, plain)` with every sphere `e` that could lie within `reach` (the falling
    /// radius) of the box `[lo, hi]`: on each level, the box grows by `reach + R_k`; the
    /// columns it overlaps are visited, and in each the entries within its height. `plain`
    /// says that the minimum image of `e`, relative to any point within `d_max` of the box,
    /// is its stored position (no period to add: `min_image` would return the difference
    /// unchanged). Coordinates may stray outside the domain on a periodic bed.
    #[inline]
    pub fn for_each_near_box(
        &self,
        lo: Vec3,
        hi: Vec3,
        reach: Real,
        mut f: impl FnMut(&Entry, bool),
    ) {
        for l in &self.levels {
            if l.count == 0 {
                continue;
            }
            let g = reach + l.r_max;
            let xs = axis_cells(lo.x - g, hi.x + g, l.inv_cx, l.nx, self.periodic);
            let ys = axis_cells(lo.y - g, hi.y + g, l.inv_cy, l.ny, self.periodic);
            let (z0, z1) = (lo.z - g, hi.z + g);
            let narrow = self.narrow(l, &lo, &hi, g);
            // One loop for both stores, so that `f` has a single call site and inlines.
            for &(ya, yb, plain_y) in &ys {
                for iy in ya..yb {
                    for &(xa, xb, plain_x) in &xs {
                        let plain = narrow && plain_x && plain_y;
                        for ix in xa..xb {
                            let col: &[Entry] = match &l.columns {
                                Columns::Dense(d) => {
                                    let i = iy * d.nx + ix;
                                    if d.top[i] < z0 {
                                        continue;
                                    }
                                    &d.columns[i]
                                }
                                Columns::Sparse(s) => match s.column(ix, iy) {
                                    Some(c) => c,
                                    None => continue,
                                },
                            };
                            // The entries with `z0 <= z <= z1`, highest first.
                            let above = col.iter().rev().take_while(|e| e.z > z1).count();
                            for e in col[..col.len() - above].iter().rev() {
                                if e.z < z0 {
                                    break;
                                }
                                f(e, plain);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Free-fall query: visits the spheres whose centres lie within `g = (reach + R_k)
    /// (1 + rel)` of the vertical line through `(x, y)`, from the top down, on every level.
    /// `f` returns the height of the best hit found so far (or `-inf`); a level stops once
    /// no lower sphere can beat it or lie within `g` of it (its centre more than `g` below
    /// the best). Only spheres that can be hit below `z_from` are visited. With `rel` the
    /// closure's own relative slack, every sphere within `(reach + e.r) (1 + rel)` of the
    /// line down to the landing point is visited, wherever the bands of the descent fall:
    /// what the query finds does not depend on the spheres farther away (`parallel` relies
    /// on it).
    pub fn for_each_below_line(
        &self,
        x: Real,
        y: Real,
        z_from: Real,
        (reach, rel): (Real, Real),
        mut f: impl FnMut(&Entry, bool) -> Real,
    ) {
        let mut best = Real::NEG_INFINITY;
        for l in &self.levels {
            if l.count == 0 {
                continue;
            }
            let g = (reach + l.r_max) * (1.0 + rel);
            let xs = axis_cells(x - g, x + g, l.inv_cx, l.nx, self.periodic);
            let ys = axis_cells(y - g, y + g, l.inv_cy, l.ny, self.periodic);
            let z_lim = z_from + g;
            let at = Vec3::new(x, y, 0.0);
            let narrow = self.narrow(l, &at, &at, g);
            // The columns near the line, each with a cursor below `z_lim`.
            let mut cursors: SmallVec<[(&[Entry], usize, bool); 16]> = SmallVec::new();
            for &(ya, yb, plain_y) in &ys {
                for iy in ya..yb {
                    for &(xa, xb, plain_x) in &xs {
                        let plain = narrow && plain_x && plain_y;
                        for ix in xa..xb {
                            let col: &Column = match &l.columns {
                                Columns::Dense(d) => {
                                    // An empty column is known by its top alone (the
                                    // heights are 8 bytes a column, the vectors 24).
                                    let i = iy * d.nx + ix;
                                    if d.top[i] == Real::NEG_INFINITY {
                                        continue;
                                    }
                                    &d.columns[i]
                                }
                                Columns::Sparse(s) => match s.column(ix, iy) {
                                    Some(c) => c,
                                    None => continue,
                                },
                            };
                            let mut i = col.len();
                            while i > 0 && col[i - 1].z > z_lim {
                                i -= 1;
                            }
                            if i > 0 {
                                cursors.push((col.as_slice(), i, plain));
                            }
                        }
                    }
                }
            }
            // Down in bands of the level's side: after each band, stop when every centre
            // left is too low to beat the best hit.
            while let Some(zt) =
                cursors.iter().filter(|c| c.1 > 0).map(|c| c.0[c.1 - 1].z).reduce(max2)
            {
                let band_lo = zt - l.cz;
                for (col, i, plain) in cursors.iter_mut() {
                    while *i > 0 && col[*i - 1].z > band_lo {
                        best = max2(best, f(&col[*i - 1], *plain));
                        *i -= 1;
                    }
                }
                if band_lo + g < best {
                    break;
                }
            }
        }
    }

    /// Bytes held by the grid (for the benchmark's memory figure and the tests).
    pub fn heap_bytes(&self) -> usize {
        self.levels.capacity() * std::mem::size_of::<Level>()
            + self.levels.iter().map(|l| l.columns.heap_bytes()).sum::<usize>()
    }

    /// Whether level `k` stores its columns sparsely (tests).
    #[cfg(test)]
    fn is_sparse(&self, k: usize) -> bool {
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
    let n_levels = (det::log2(ratio).floor() as usize + 1).min(24);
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
    use crate::engine::lcg;
    use crate::math::min_image;

    #[test]
    fn sparse_and_dense_levels_visit_the_same_spheres() {
        // 200 spheres of diameters 1 to 4 in a 60 x 60 x 2 patch at the corner of a periodic
        // 600 x 600 box, stored once densely (a job of 100,000 spheres) and once sparsely
        // (a job of ten) on its two finer levels (more than DENSE_COLUMNS_ALWAYS columns).
        let (l, patch, n) = (600.0, 60.0, 200);
        let mut dense = HGrid::new(l, l, 1.0, 4.0, true, 100_000);
        let mut sparse = HGrid::new(l, l, 1.0, 4.0, true, 10);
        assert!((0..3).all(|k| !dense.is_sparse(k)));
        assert!(!sparse.is_sparse(0) && sparse.is_sparse(1) && sparse.is_sparse(2));
        let mut st = 7u64;
        for id in 0..n {
            let c = Vec3::new(lcg(&mut st) * patch, lcg(&mut st) * patch, lcg(&mut st) * 2.0);
            let r = 0.5 + 1.5 * lcg(&mut st);
            dense.insert(id, c, r).unwrap();
            sparse.insert(id, c, r).unwrap();
        }
        for _ in 0..50 {
            // Boxes over the patch, some across the seam at x = 0.
            let lo =
                Vec3::new(lcg(&mut st) * patch - 5.0, lcg(&mut st) * patch, lcg(&mut st) * 20.0);
            let hi = lo + Vec3::new(3.0, 2.0, 4.0);
            let (mut a, mut b) = (vec![], vec![]);
            dense.for_each_near_box(lo, hi, 1.0, |e, _| a.push(e.id));
            sparse.for_each_near_box(lo, hi, 1.0, |e, _| b.push(e.id));
            a.sort();
            b.sort();
            assert_eq!(a, b);
            let (mut a, mut b) = (vec![], vec![]);
            dense.for_each_below_line(lo.x, lo.y, 30.0, (1.0, 0.0), |e, _| {
                a.push(e.id);
                Real::NEG_INFINITY
            });
            sparse.for_each_below_line(lo.x, lo.y, 30.0, (1.0, 0.0), |e, _| {
                b.push(e.id);
                Real::NEG_INFINITY
            });
            a.sort();
            b.sort();
            assert_eq!(a, b);
        }
        assert!(sparse.heap_bytes() < dense.heap_bytes());
    }

    #[test]
    fn may_visit_covers_every_column_a_query_visits() {
        // Diameters 1 to 8 (four levels) on a periodic and a walled 60 x 40 bed; query
        // boxes anywhere, across the seams too: every sphere a query visits sits in a
        // column `may_visit` reports for the query's region, and far columns are not.
        for periodic in [true, false] {
            let (lx, ly) = (60.0, 40.0);
            let mut g = HGrid::new(lx, ly, 1.0, 8.0, periodic, 400);
            let mut st = 11u64;
            for id in 0..400 {
                let c = Vec3::new(lcg(&mut st) * lx, lcg(&mut st) * ly, lcg(&mut st) * 20.0);
                g.insert(id, c, 0.5 + 3.5 * lcg(&mut st) * lcg(&mut st)).unwrap();
            }
            let (mut visited, mut spared) = (0, 0);
            for _ in 0..300 {
                let lo = Vec3::new(
                    lcg(&mut st) * (lx + 10.0) - 5.0,
                    lcg(&mut st) * (ly + 10.0) - 5.0,
                    lcg(&mut st) * 20.0,
                );
                let hi = lo + Vec3::new(4.0 * lcg(&mut st), 4.0 * lcg(&mut st), 3.0);
                let reach = 0.5 + 3.0 * lcg(&mut st);
                let mut seen = std::collections::HashSet::new();
                let region = Region::EMPTY.with(&lo, &hi, reach);
                g.for_each_near_box(lo, hi, reach, |e, _| {
                    seen.insert(e.id);
                    let col = g.column_of(&Vec3::new(e.x, e.y, e.z), e.r);
                    assert!(g.may_visit(&region, &col), "{e:?} outside {region:?}");
                });
                let line = Region::EMPTY.with(&lo, &lo, reach);
                g.for_each_below_line(lo.x, lo.y, Real::INFINITY, (reach, 0.0), |e, _| {
                    let col = g.column_of(&Vec3::new(e.x, e.y, e.z), e.r);
                    assert!(g.may_visit(&line, &col), "{e:?} outside {line:?}");
                    Real::NEG_INFINITY
                });
                visited += seen.len();
                // A sphere of the finest level half the bed away is not visited.
                let far = Vec3::new(
                    (0.5 * (lo.x + hi.x) + 0.5 * lx).rem_euclid(lx),
                    (0.5 * (lo.y + hi.y) + 0.5 * ly).rem_euclid(ly),
                    0.0,
                );
                spared += !g.may_visit(&region, &g.column_of(&far, 0.5)) as usize;
            }
            assert!(visited > 300, "{visited}");
            assert_eq!(spared, 300);
        }
    }

    #[test]
    fn a_fall_query_visits_every_sphere_near_its_line_whatever_its_bands() {
        // Spheres of diameter 2 (each as large as its level's largest, so no column has
        // room to spare), a slack of a tenth (far above the engine's, so that the edges of
        // the columns and the bands matter): every sphere within `(reach + e.r) (1 + rel)`
        // of the line from the start down to the best hit is visited.
        let (lx, ly, rel) = (30.0, 30.0, 0.1);
        let mut g = HGrid::new(lx, ly, 2.0, 2.0, true, 600);
        let mut st = 17u64;
        let mut all = Vec::new();
        for id in 0..600 {
            let c = Vec3::new(lcg(&mut st) * lx, lcg(&mut st) * ly, lcg(&mut st) * 40.0);
            g.insert(id, c, 1.0).unwrap();
            all.push((c, 1.0));
        }
        for _ in 0..200 {
            let (x, y) = (lcg(&mut st) * lx, lcg(&mut st) * ly);
            let (reach, z_from) = (0.5 + lcg(&mut st), 20.0 + 30.0 * lcg(&mut st));
            let mut seen = std::collections::HashSet::new();
            let mut best = Real::NEG_INFINITY;
            g.for_each_below_line(x, y, z_from, (reach, rel), |e, _| {
                seen.insert(e.id);
                let (dx, dy) = (min_image(e.x - x, lx), min_image(e.y - y, ly));
                let rho2 = dx * dx + dy * dy;
                let d = e.r + reach;
                if rho2 <= d * d {
                    let z = e.z + (d * d - rho2).sqrt();
                    if z <= z_from {
                        best = best.max(z);
                    }
                }
                best
            });
            let low = best.max(0.0);
            for (id, (c, r)) in all.iter().enumerate() {
                let (dx, dy) = (min_image(c.x - x, lx), min_image(c.y - y, ly));
                let dz = (low - c.z).max(c.z - z_from).max(0.0);
                let lim = (reach + r) * (1.0 + rel);
                if dx * dx + dy * dy + dz * dz <= lim * lim {
                    assert!(seen.contains(&(id as u32)), "sphere {id} near the line not visited");
                }
            }
        }
    }

    #[test]
    fn an_impossible_dense_level_is_out_of_memory() {
        // A job of 2^64 spheres over a box of 10^12 um: dense columns past any address space.
        let mut g = HGrid::new(1e12, 1e12, 1.0, 1.0, true, u64::MAX);
        let e = g.insert(0, Vec3::new(1.0, 1.0, 0.5), 0.5).unwrap_err();
        assert!(
            matches!(e, EngineError::OutOfMemory { what: "the neighbour grid", bytes } if bytes > 1 << 60),
            "{e:?}"
        );
    }

    #[test]
    fn periodic_ranges_split_at_the_seam_and_cover_all_when_wide() {
        assert_eq!(axis_cells(-0.5, 0.5, 1.0, 10, true), [(9, 10, false), (0, 1, true)]);
        assert_eq!(axis_cells(-5.0, 5.0, 1.0, 10, true), [(0, 10, false), (0, 0, true)]);
        assert_eq!(axis_cells(2.2, 3.7, 1.0, 10, true), [(2, 4, true), (0, 0, true)]);
        assert_eq!(axis_cells(9.5, 10.5, 1.0, 10, true), [(9, 10, true), (0, 1, false)]);
        assert_eq!(axis_cells(-0.5, 0.5, 1.0, 10, false), [(0, 1, true), (0, 0, true)]);
        assert_eq!(axis_cells(10.5, 11.0, 1.0, 10, false), [(0, 0, true), (0, 0, true)]);
    }

    #[test]
    fn box_query_finds_every_sphere_near_the_box_across_levels() {
        // Spheres of diameter 8 and 1 on a periodic 40 x 40 bed: two levels at least.
        let mut g = HGrid::new(40.0, 40.0, 1.0, 8.0, true, 3);
        let pts = [
            (Vec3::new(1.0, 1.0, 4.0), 4.0),
            (Vec3::new(39.5, 20.0, 0.5), 0.5),
            (Vec3::new(20.0, 20.0, 30.0), 0.5),
        ];
        for (i, (c, r)) in pts.iter().enumerate() {
            g.insert(i as u32, *c, *r).unwrap();
        }
        let mut seen = vec![];
        // A box around x = 0 (the seam) reaches both the big sphere and the small one at 39.5.
        g.for_each_near_box(Vec3::new(-0.1, 0.0, 0.0), Vec3::new(0.1, 21.0, 5.0), 0.5, |e, _| {
            seen.push(e.id)
        });
        seen.sort();
        assert_eq!(seen, vec![0, 1]);
        let mut hits = vec![];
        g.for_each_below_line(20.0, 20.0, Real::INFINITY, (0.5, 0.0), |e, _| {
            hits.push(e.id);
            30.0
        });
        assert_eq!(hits, vec![2]);
    }
}
