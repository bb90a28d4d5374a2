//! Neighbour search: a hierarchical grid (after MercuryDPM's HGrid).
//!
//! Level `k` has cubic-ish cells of edge at least `s_k = d_max / 2^k`; a sphere of diameter
//! `d` lives in the finest level whose cell edge is at least `d`, so `k = floor(log2(d_max /
//! d))`, clamped to the finest level (the one that still holds `d_min`). A query for a sphere
//! of radius `r` looking for touching partners visits, on each level, only the cells within
//! `r + R_k` of the query box (`R_k` the largest radius stored on that level): every cell holds
//! O(1) spheres whatever the size ratio, so the cost of a query is proportional to the
//! number of spheres that could touch, and O(1) per sphere on average as the bed grows. For
//! a monodisperse bed it is a single uniform grid of cell `d`.
//!
//! Cells are singly linked lists (`head` per cell, `next` per sphere): four bytes a cell and
//! four a sphere. Lateral indices wrap on a periodic bed and are clamped between walls. The
//! grid stores ids only; callers keep the centres.
//!
//! **Memory follows the spheres, not the box.** A level's cells are stored one of two ways
//! (`cells.rs`):
//! - *dense*: an array of column tops (`nx * ny`) and whole layers of cell heads, growing
//!   upwards with the bed: the fastest lookups, and for a bed that fills its box about one
//!   cell per sphere;
//! - *sparse*: a hash map from an occupied column to its occupied cells: a few tens of bytes
//!   per occupied column whatever the box, a hash lookup per column visited.
//!
//! A level is dense when its `nx * ny` columns are at most [`DENSE_COLUMNS_PER_SPHERE`] per
//! sphere the job will drop (or fewer than [`DENSE_COLUMNS_ALWAYS`]): a bed that reaches a
//! fraction of a layer. A ten-sphere job on a 10 cm x 10 cm bed of 1 um spheres (`10^10`
//! columns) is sparse and needs a few kilobytes. And since a dense level grows with the height
//! of its highest sphere, not with its count, the dense cells of all levels together may not
//! exceed [`DENSE_CELLS_PER_SPHERE`] per sphere (plus [`DENSE_CELLS_ALWAYS`]): a level that
//! would pass the budget (a few fine spheres scattered up a tall bed of coarse ones) moves to a
//! sparse store, keeping its lists. Neither choice changes a result: the descent does not
//! depend on the order in which candidates are visited (docs/model.md 3.1).

use super::EngineError;
use super::cells::{Cells, Dense, EMPTY, Sparse};
use crate::math::{Real, Vec3, det, floor_i64};

/// A level is dense when it has at most this many columns per sphere the job will drop.
pub const DENSE_COLUMNS_PER_SPHERE: u128 = 4;
/// ... or at most this many columns whatever the count (1 MB of column tops).
pub const DENSE_COLUMNS_ALWAYS: u128 = 1 << 18;
/// The dense cells of all levels may not exceed this many per sphere the job will drop ...
pub const DENSE_CELLS_PER_SPHERE: u128 = 64;
/// ... plus this many (4 MB of cell heads).
pub const DENSE_CELLS_ALWAYS: u128 = 1 << 20;
/// Cell indices along x and y are kept below this (a huge box gets wider cells), so that a
/// column fits a 64-bit key.
const MAX_CELLS_PER_AXIS: f64 = (1u64 << 31) as f64;
/// Layer indices are capped here before conversion to an integer (a query from `z = inf`).
const MAX_LAYER: Real = i32::MAX as Real;

#[derive(Clone, Debug)]
struct Level {
    /// Cell counts along x and y, `>= 1`; cell edges `cx = Lx / nx >= s_k`, `cy` likewise.
    nx: usize,
    ny: usize,
    inv_cx: Real,
    inv_cy: Real,
    /// Cell height along z (`s_k`), micrometres.
    cz: Real,
    inv_cz: Real,
    cells: Cells,
    /// Largest radius stored on this level (0 while empty).
    r_max: Real,
    count: usize,
}

/// The hierarchical grid over a bed of `lx x ly` micrometres.
#[derive(Clone, Debug)]
pub struct HGrid {
    levels: Vec<Level>,
    /// `next[id]`: the sphere after `id` in its cell's list.
    next: Vec<u32>,
    d_max: Real,
    periodic: bool,
    /// Dense cells all levels may hold together (see the module doc).
    dense_budget: u128,
}

/// Lateral index range of a level for a coordinate interval, as up to two contiguous runs
/// (a periodic range that crosses the seam splits in two).
fn axis_cells(lo: Real, hi: Real, inv_c: Real, n: usize, periodic: bool) -> [(usize, usize); 2] {
    let a = floor_i64(lo * inv_c);
    let b = floor_i64(hi * inv_c);
    let n_i = n as i64;
    if periodic {
        if b - a + 1 >= n_i {
            return [(0, n), (0, 0)];
        }
        let a_w = a.rem_euclid(n_i);
        let b_w = b.rem_euclid(n_i);
        if a_w <= b_w {
            [(a_w as usize, b_w as usize + 1), (0, 0)]
        } else {
            [(a_w as usize, n), (0, b_w as usize + 1)]
        }
    } else {
        let a_c = a.clamp(0, n_i - 1);
        let b_c = b.clamp(0, n_i - 1);
        if b < 0 || a >= n_i {
            [(0, 0), (0, 0)]
        } else {
            [(a_c as usize, b_c as usize + 1), (0, 0)]
        }
    }
}

/// Runs `$body` for every column `($ix, $iy)` of the runs `$xs` (along x) and `$ys`.
macro_rules! for_columns {
    ($xs:expr, $ys:expr, |$ix:ident, $iy:ident| $body:block) => {
        for &(ya, yb) in &$ys {
            for $iy in ya..yb {
                for &(xa, xb) in &$xs {
                    for $ix in xa..xb $body
                }
            }
        }
    };
}

/// The runs of columns along x and y a query visits.
type Runs = [(usize, usize); 2];

/// The head of cell `(ix, iy, iz)` of a sparse level (`EMPTY` if none).
#[inline(never)]
fn sparse_head(s: &Sparse, ix: usize, iy: usize, iz: usize) -> u32 {
    let Some(c) = s.column(ix, iy) else { return EMPTY };
    c.cells.iter().find(|&&(z, _)| z as usize == iz).map_or(EMPTY, |&(_, h)| h)
}

/// [`HGrid::for_each_below_line`] on a sparse level of layer height `cz` (`level` is
/// `(cz, 1 / cz, reach + R_k)`): every occupied cell of the columns, from the top layer
/// down, until no lower layer can beat `best`.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn sparse_below_line(
    s: &Sparse,
    next: &[u32],
    xs: Runs,
    ys: Runs,
    (cz, inv_cz, g): (Real, Real, Real),
    z_from: Real,
    best: &mut Real,
    f: &mut dyn FnMut(u32) -> Real,
) {
    // The occupied cells of the columns, highest layer first.
    let mut cells: Vec<(i32, u32)> = Vec::new();
    for_columns!(xs, ys, |ix, iy| {
        if let Some(c) = s.column(ix, iy) {
            cells.extend_from_slice(&c.cells);
        }
    });
    cells.sort_unstable_by_key(|c| std::cmp::Reverse(c.0));
    let z_lim = (z_from + g) * inv_cz;
    for (iz, head) in cells {
        if (iz as Real) > z_lim {
            continue;
        }
        // Every centre in this layer and below is below `(iz + 1) cz`: the dense loop stops
        // here too (after the layer above, empty or not).
        if (iz + 1) as Real * cz + g < *best {
            break;
        }
        let mut id = head;
        while id != EMPTY {
            *best = best.max(f(id));
            id = next[id as usize];
        }
    }
}

impl HGrid {
    /// A grid for diameters in `[d_min, d_max]` (micrometres) over `lx x ly`, for a job that
    /// will place about `spheres` spheres (it decides which levels are dense; any count is
    /// correct, a close one is fastest).
    pub fn new(lx: Real, ly: Real, d_min: Real, d_max: Real, periodic: bool, spheres: u64) -> Self {
        let ratio = (d_max / d_min).max(1.0);
        let n_levels = (det::log2(ratio).floor() as usize + 1).min(24);
        let n = spheres as u128;
        let levels = (0..n_levels)
            .map(|k| {
                let s = d_max / (1u64 << k) as Real;
                let (nx, ny) = (level_cells(lx, s), level_cells(ly, s));
                let cells = if dense_level(nx as u128 * ny as u128, spheres) {
                    Cells::Dense(Dense { nx, layer: nx * ny, head: Vec::new(), top: Vec::new() })
                } else {
                    Cells::Sparse(Sparse::default())
                };
                Level {
                    nx,
                    ny,
                    inv_cx: nx as Real / lx,
                    inv_cy: ny as Real / ly,
                    cz: s,
                    inv_cz: 1.0 / s,
                    cells,
                    r_max: 0.0,
                    count: 0,
                }
            })
            .collect();
        let dense_budget =
            DENSE_CELLS_PER_SPHERE.saturating_mul(n).saturating_add(DENSE_CELLS_ALWAYS);
        Self { levels, next: Vec::new(), d_max, periodic, dense_budget }
    }

    fn level_of(&self, radius: Real) -> usize {
        let ratio = self.d_max / (2.0 * radius);
        let k = if ratio <= 1.0 { 0 } else { det::log2(ratio).floor() as usize };
        k.min(self.levels.len() - 1)
    }

    /// Inserts sphere `id` (ids must arrive as 0, 1, 2, ...) with centre `c` wrapped into the
    /// domain and radius `radius`. Fails only when memory runs out.
    pub fn insert(&mut self, id: u32, c: Vec3, radius: Real) -> Result<(), EngineError> {
        debug_assert_eq!(id as usize, self.next.len());
        let k = self.level_of(radius);
        let l = &self.levels[k];
        let ix = ((c.x * l.inv_cx).floor() as usize).min(l.nx - 1);
        let iy = ((c.y * l.inv_cy).floor() as usize).min(l.ny - 1);
        let iz = (c.z * l.inv_cz).floor().clamp(0.0, MAX_LAYER) as usize;
        if let Cells::Dense(d) = &l.cells
            && (iz >= d.layers() || d.top.is_empty())
        {
            // The cells this insertion will allocate, against the budget of all levels.
            let layers = d.layers().max(iz + 1 + iz / 8);
            let grown = d.cells_with(layers) - (d.head.len() + d.top.len()) as u128;
            let held: u128 = self.levels.iter().map(|l| l.cells.dense_cells() as u128).sum();
            if held + grown > self.dense_budget {
                self.levels[k].cells.make_sparse()?;
            }
        }
        let l = &mut self.levels[k];
        l.cells.insert(ix, iy, iz, id, &mut self.next)?;
        l.r_max = l.r_max.max(radius);
        l.count += 1;
        Ok(())
    }

    /// Calls `f(id)` for every sphere that could lie within `reach` (the falling radius) of
    /// the box `[lo, hi]`: on each level, the box grows by `reach + R_k` and the cells it
    /// overlaps are visited. Coordinates may stray outside the domain on a periodic bed.
    pub fn for_each_near_box(&self, lo: Vec3, hi: Vec3, reach: Real, mut f: impl FnMut(u32)) {
        let next = &self.next;
        for l in &self.levels {
            if l.count == 0 {
                continue;
            }
            let g = reach + l.r_max;
            let xs = axis_cells(lo.x - g, hi.x + g, l.inv_cx, l.nx, self.periodic);
            let ys = axis_cells(lo.y - g, hi.y + g, l.inv_cy, l.ny, self.periodic);
            let z0 = floor_i64((lo.z - g) * l.inv_cz).max(0) as usize;
            let z1f = floor_i64(((hi.z + g) * l.inv_cz).min(MAX_LAYER));
            if z1f < 0 {
                continue;
            }
            // One loop for both stores, so that `f` has a single call site and inlines.
            let z_cap = match &l.cells {
                Cells::Dense(d) => d.layers().saturating_sub(1),
                Cells::Sparse(_) => MAX_LAYER as usize,
            };
            let z1 = (z1f as usize).min(z_cap);
            if z0 > z1 {
                continue;
            }
            for_columns!(xs, ys, |ix, iy| {
                let top = match &l.cells {
                    Cells::Dense(d) => d.top[iy * d.nx + ix],
                    Cells::Sparse(s) => s.column(ix, iy).map_or(-1, |c| c.top),
                };
                if top < z0 as i32 {
                    continue;
                }
                for iz in z0..=z1.min(top as usize) {
                    let mut id = match &l.cells {
                        Cells::Dense(d) => d.head[iz * d.layer + iy * d.nx + ix],
                        Cells::Sparse(s) => sparse_head(s, ix, iy, iz),
                    };
                    while id != EMPTY {
                        f(id);
                        id = next[id as usize];
                    }
                }
            });
        }
    }

    /// Free-fall query: visits the spheres whose centres lie within `reach + R_k` of the
    /// vertical line through `(x, y)`, layer by layer from the top down, on every level.
    /// `f(id)` returns the height of the best hit found so far (or `-inf`); a level stops
    /// once no lower layer can beat it (`layer top + reach + R_k < best`).
    /// Only layers that can hold a hit below `z_from` are visited.
    pub fn for_each_below_line(
        &self,
        x: Real,
        y: Real,
        z_from: Real,
        reach: Real,
        mut f: impl FnMut(u32) -> Real,
    ) {
        let next = &self.next;
        let mut best = Real::NEG_INFINITY;
        for l in &self.levels {
            if l.count == 0 {
                continue;
            }
            let g = reach + l.r_max;
            let xs = axis_cells(x - g, x + g, l.inv_cx, l.nx, self.periodic);
            let ys = axis_cells(y - g, y + g, l.inv_cy, l.ny, self.periodic);
            let d = match &l.cells {
                Cells::Dense(d) => d,
                Cells::Sparse(s) => {
                    let level = (l.cz, l.inv_cz, g);
                    sparse_below_line(s, next, xs, ys, level, z_from, &mut best, &mut f);
                    continue;
                }
            };
            let mut zt: i32 = -1;
            for_columns!(xs, ys, |ix, iy| {
                zt = zt.max(d.top[iy * d.nx + ix]);
            });
            let z_lim = (z_from + g) * l.inv_cz;
            if z_lim < (zt as Real) {
                zt = z_lim.floor() as i32;
            }
            let mut iz = zt;
            while iz >= 0 {
                // Every centre in layers below `iz` is below `iz * cz`: its hit is below
                // `iz * cz + reach + R_k`.
                for_columns!(xs, ys, |ix, iy| {
                    let col = iy * d.nx + ix;
                    if d.top[col] < iz {
                        continue;
                    }
                    let mut id = d.head[iz as usize * d.layer + col];
                    while id != EMPTY {
                        best = best.max(f(id));
                        id = next[id as usize];
                    }
                });
                if (iz as Real) * l.cz + g < best {
                    break;
                }
                iz -= 1;
            }
        }
    }

    /// Bytes held by the grid (for the benchmark's memory figure and the tests).
    pub fn heap_bytes(&self) -> usize {
        self.next.capacity() * 4 + self.levels.iter().map(|l| l.cells.heap_bytes()).sum::<usize>()
    }

    /// Whether level `k` stores its cells sparsely (tests).
    #[cfg(test)]
    fn is_sparse(&self, k: usize) -> bool {
        matches!(self.levels[k].cells, Cells::Sparse(_))
    }
}

/// Resident bytes, at most, that a sparse level holds per occupied column (there are at most
/// as many as spheres): its hash-map slot (a 40-byte key and column, held twice while the
/// table grows: 80), the control bytes of up to three tables (7) and, for a column of more
/// than two occupied cells, its spilled list of cells (at most 16 per sphere).
pub const SPARSE_COLUMN_BYTES: f64 = 112.0;

/// Whether a level of `columns` columns is stored densely for a job of `spheres` spheres.
fn dense_level(columns: u128, spheres: u64) -> bool {
    columns <= DENSE_COLUMNS_ALWAYS
        || columns <= DENSE_COLUMNS_PER_SPHERE.saturating_mul(spheres as u128)
}

/// Columns of level `k` along one side `l`: `floor(l / s_k)`, kept in `[1, 2^31]`.
fn level_cells(l: Real, s: Real) -> usize {
    (l / s).floor().clamp(1.0, MAX_CELLS_PER_AXIS) as usize
}

/// An upper bound of the bytes a grid over an `lx x ly` bed of diameters in `[d_min, d_max]`
/// holds resident at its peak, before any is built (for the job's memory budget): four bytes
/// of link per sphere; per dense level, the column tops and every layer of cell heads up to
/// `height` (micrometres) with the eighth of growth slack that `insert` adds, as if the level
/// were filled to the top, all dense levels together at most their budget of cells; and, if
/// a level is sparse or may become so, [`SPARSE_COLUMN_BYTES`] per sphere. A `Vec`'s spare
/// capacity is not counted: it is never written, so it takes no memory.
pub fn footprint_bytes(
    lx: Real,
    ly: Real,
    d_min: Real,
    d_max: Real,
    spheres: u64,
    height: Real,
) -> f64 {
    let ratio = (d_max / d_min).max(1.0);
    let n_levels = (det::log2(ratio).floor() as usize + 1).min(24);
    let mut dense_cells = 0.0;
    let mut sparse = false;
    for k in 0..n_levels {
        let s = d_max / (1u64 << k) as Real;
        let (nx, ny) = (level_cells(lx, s), level_cells(ly, s));
        if dense_level(nx as u128 * ny as u128, spheres) {
            let cols = nx as f64 * ny as f64;
            let layers = (height / s).floor() + 2.0;
            dense_cells += cols + cols * layers * 1.125;
        } else {
            sparse = true;
        }
    }
    let budget = DENSE_CELLS_PER_SPHERE as f64 * spheres as f64 + DENSE_CELLS_ALWAYS as f64;
    if dense_cells > budget {
        // A level that would pass the budget turns sparse instead of growing.
        dense_cells = budget;
        sparse = true;
    }
    let mut bytes = 4.0 * spheres as f64 + 4.0 * dense_cells;
    if sparse {
        bytes += SPARSE_COLUMN_BYTES * spheres as f64;
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator for the tests' points.
    fn lcg(state: &mut u64) -> Real {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*state >> 11) as Real / (1u64 << 53) as Real
    }

    #[test]
    fn sparse_and_dense_levels_visit_the_same_spheres() {
        // 200 spheres of diameters 1 to 4 in a 60 x 60 x 2 patch at the corner of a periodic
        // 1100 x 1100 box, stored once densely (a job of 400,000 spheres) and once sparsely
        // (a job of ten) on its two finer levels (more than DENSE_COLUMNS_ALWAYS columns).
        let (l, patch, n) = (1100.0, 60.0, 200);
        let mut dense = HGrid::new(l, l, 1.0, 4.0, true, 400_000);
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
            dense.for_each_near_box(lo, hi, 1.0, |id| a.push(id));
            sparse.for_each_near_box(lo, hi, 1.0, |id| b.push(id));
            a.sort();
            b.sort();
            assert_eq!(a, b);
            let (mut a, mut b) = (vec![], vec![]);
            dense.for_each_below_line(lo.x, lo.y, 30.0, 1.0, |id| {
                a.push(id);
                Real::NEG_INFINITY
            });
            sparse.for_each_below_line(lo.x, lo.y, 30.0, 1.0, |id| {
                b.push(id);
                Real::NEG_INFINITY
            });
            a.sort();
            b.sort();
            assert_eq!(a, b);
        }
        assert!(sparse.heap_bytes() < dense.heap_bytes());
    }

    #[test]
    fn a_dense_level_over_its_budget_turns_sparse_and_keeps_its_spheres() {
        // Budget: 64 cells per sphere of a ten-sphere job plus DENSE_CELLS_ALWAYS; a sphere
        // high up a 300 x 300 box of cell 1 would need more layers than that.
        let mut g = HGrid::new(300.0, 300.0, 1.0, 1.0, true, 10);
        assert!(!g.is_sparse(0));
        g.insert(0, Vec3::new(5.0, 5.0, 0.5), 0.5).unwrap();
        assert!(!g.is_sparse(0));
        g.insert(1, Vec3::new(5.2, 5.0, 80.0), 0.5).unwrap();
        assert!(g.is_sparse(0));
        let mut seen = vec![];
        g.for_each_near_box(Vec3::new(5.0, 5.0, 0.0), Vec3::new(5.0, 5.0, 81.0), 0.5, |id| {
            seen.push(id)
        });
        seen.sort();
        assert_eq!(seen, vec![0, 1]);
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
        assert_eq!(axis_cells(-0.5, 0.5, 1.0, 10, true), [(9, 10), (0, 1)]);
        assert_eq!(axis_cells(-5.0, 5.0, 1.0, 10, true), [(0, 10), (0, 0)]);
        assert_eq!(axis_cells(2.2, 3.7, 1.0, 10, true), [(2, 4), (0, 0)]);
        assert_eq!(axis_cells(-0.5, 0.5, 1.0, 10, false), [(0, 1), (0, 0)]);
        assert_eq!(axis_cells(10.5, 11.0, 1.0, 10, false), [(0, 0), (0, 0)]);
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
        g.for_each_near_box(Vec3::new(-0.1, 0.0, 0.0), Vec3::new(0.1, 21.0, 5.0), 0.5, |id| {
            seen.push(id)
        });
        seen.sort();
        assert_eq!(seen, vec![0, 1]);
        let mut hits = vec![];
        g.for_each_below_line(20.0, 20.0, Real::INFINITY, 0.5, |id| {
            hits.push(id);
            30.0
        });
        assert_eq!(hits, vec![2]);
    }
}
