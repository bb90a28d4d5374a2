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
//! four a sphere. Cells grow upwards with the bed. Lateral indices wrap on a periodic bed
//! and are clamped between walls. The grid stores ids only; callers keep the centres.

use crate::math::{Real, Vec3, det, floor_i64};

const EMPTY: u32 = u32::MAX;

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
    /// First sphere of each cell, `(iz * ny + iy) * nx + ix`; grows in whole layers.
    head: Vec<u32>,
    /// Highest occupied layer index per column, `-1` when the column is empty.
    top: Vec<i32>,
    /// Largest radius stored on this level (0 while empty).
    r_max: Real,
    count: usize,
}

impl Level {
    fn layers(&self) -> usize {
        self.head.len() / (self.nx * self.ny)
    }
}

/// The hierarchical grid over a bed of `lx x ly` micrometres.
#[derive(Clone, Debug)]
pub struct HGrid {
    levels: Vec<Level>,
    /// `next[id]`: the sphere after `id` in its cell's list.
    next: Vec<u32>,
    d_max: Real,
    periodic: bool,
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

impl HGrid {
    /// A grid for diameters in `[d_min, d_max]` (micrometres) over `lx x ly`.
    pub fn new(lx: Real, ly: Real, d_min: Real, d_max: Real, periodic: bool) -> Self {
        let ratio = (d_max / d_min).max(1.0);
        let n_levels = (det::log2(ratio).floor() as usize + 1).min(24);
        let levels = (0..n_levels)
            .map(|k| {
                let s = d_max / (1u64 << k) as Real;
                let nx = ((lx / s).floor() as usize).max(1);
                let ny = ((ly / s).floor() as usize).max(1);
                Level {
                    nx,
                    ny,
                    inv_cx: nx as Real / lx,
                    inv_cy: ny as Real / ly,
                    cz: s,
                    inv_cz: 1.0 / s,
                    head: Vec::new(),
                    top: Vec::new(),
                    r_max: 0.0,
                    count: 0,
                }
            })
            .collect();
        Self { levels, next: Vec::new(), d_max, periodic }
    }

    fn level_of(&self, radius: Real) -> usize {
        let ratio = self.d_max / (2.0 * radius);
        let k = if ratio <= 1.0 { 0 } else { det::log2(ratio).floor() as usize };
        k.min(self.levels.len() - 1)
    }

    /// Inserts sphere `id` (ids must arrive as 0, 1, 2, ...) with centre `c` wrapped into the
    /// domain and radius `radius`.
    pub fn insert(&mut self, id: u32, c: Vec3, radius: Real) {
        debug_assert_eq!(id as usize, self.next.len());
        let k = self.level_of(radius);
        let l = &mut self.levels[k];
        if l.top.is_empty() {
            l.top = vec![-1; l.nx * l.ny];
        }
        let ix = ((c.x * l.inv_cx).floor() as usize).min(l.nx - 1);
        let iy = ((c.y * l.inv_cy).floor() as usize).min(l.ny - 1);
        let iz = ((c.z * l.inv_cz).floor().max(0.0)) as usize;
        let layer = l.nx * l.ny;
        if iz >= l.layers() {
            l.head.resize((iz + 1 + iz / 8) * layer, EMPTY);
        }
        let col = iy * l.nx + ix;
        let cell = iz * layer + col;
        self.next.push(l.head[cell]);
        l.head[cell] = id;
        l.top[col] = l.top[col].max(iz as i32);
        l.r_max = l.r_max.max(radius);
        l.count += 1;
    }

    /// Calls `f(id)` for every sphere that could lie within `reach` (the falling radius) of
    /// the box `[lo, hi]`: on each level, the box grows by `reach + R_k` and the cells it
    /// overlaps are visited. Coordinates may stray outside the domain on a periodic bed.
    pub fn for_each_near_box(&self, lo: Vec3, hi: Vec3, reach: Real, mut f: impl FnMut(u32)) {
        for l in &self.levels {
            if l.count == 0 {
                continue;
            }
            let g = reach + l.r_max;
            let xs = axis_cells(lo.x - g, hi.x + g, l.inv_cx, l.nx, self.periodic);
            let ys = axis_cells(lo.y - g, hi.y + g, l.inv_cy, l.ny, self.periodic);
            let z0 = floor_i64((lo.z - g) * l.inv_cz).max(0) as usize;
            let layers = l.layers();
            let z1f = floor_i64(((hi.z + g) * l.inv_cz).min(1e15));
            if z1f < 0 {
                continue;
            }
            let z1 = (z1f as usize).min(layers.saturating_sub(1));
            if layers == 0 || z0 > z1 {
                continue;
            }
            let layer = l.nx * l.ny;
            for &(ya, yb) in &ys {
                for iy in ya..yb {
                    for &(xa, xb) in &xs {
                        for ix in xa..xb {
                            let col = iy * l.nx + ix;
                            let top = l.top[col];
                            if top < z0 as i32 {
                                continue;
                            }
                            let zt = z1.min(top as usize);
                            for iz in z0..=zt {
                                let mut id = l.head[iz * layer + col];
                                while id != EMPTY {
                                    f(id);
                                    id = self.next[id as usize];
                                }
                            }
                        }
                    }
                }
            }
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
        let mut best = Real::NEG_INFINITY;
        for l in &self.levels {
            if l.count == 0 {
                continue;
            }
            let g = reach + l.r_max;
            let xs = axis_cells(x - g, x + g, l.inv_cx, l.nx, self.periodic);
            let ys = axis_cells(y - g, y + g, l.inv_cy, l.ny, self.periodic);
            let layer = l.nx * l.ny;
            let mut zt: i32 = -1;
            for &(ya, yb) in &ys {
                for iy in ya..yb {
                    for &(xa, xb) in &xs {
                        for ix in xa..xb {
                            zt = zt.max(l.top[iy * l.nx + ix]);
                        }
                    }
                }
            }
            let z_lim = (z_from + g) * l.inv_cz;
            if z_lim < (zt as Real) {
                zt = z_lim.floor() as i32;
            }
            let mut iz = zt;
            while iz >= 0 {
                // Every centre in layers below `iz` is below `iz * cz`: its hit is below
                // `iz * cz + reach + R_k`.
                for &(ya, yb) in &ys {
                    for iy in ya..yb {
                        for &(xa, xb) in &xs {
                            for ix in xa..xb {
                                let col = iy * l.nx + ix;
                                if l.top[col] < iz {
                                    continue;
                                }
                                let mut id = l.head[iz as usize * layer + col];
                                while id != EMPTY {
                                    best = best.max(f(id));
                                    id = self.next[id as usize];
                                }
                            }
                        }
                    }
                }
                if (iz as Real) * l.cz + g < best {
                    break;
                }
                iz -= 1;
            }
        }
    }

    /// Bytes held by the grid (for the benchmark's memory figure).
    pub fn heap_bytes(&self) -> usize {
        self.next.capacity() * 4
            + self
                .levels
                .iter()
                .map(|l| l.head.capacity() * 4 + l.top.capacity() * 4)
                .sum::<usize>()
    }
}

/// An upper bound of the bytes a grid over an `lx x ly` bed of diameters in `[d_min, d_max]`
/// holds resident at its peak, before any is built (for the job's memory budget): per level,
/// the column tops and every layer of cell heads up to `height` (micrometres) with the
/// eighth of growth slack that `insert` adds, and four bytes of link per sphere. Every level
/// is counted as if it were filled to the top. A `Vec`'s spare capacity is not counted: it is
/// never written, so it takes no memory.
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
    let mut bytes = 4.0 * spheres as f64;
    for k in 0..n_levels {
        let s = d_max / (1u64 << k) as Real;
        let cols = (lx / s).floor().max(1.0) * (ly / s).floor().max(1.0);
        let layers = (height / s).floor() + 2.0;
        bytes += 4.0 * cols + 4.0 * cols * layers * 1.125;
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let mut g = HGrid::new(40.0, 40.0, 1.0, 8.0, true);
        let pts = [
            (Vec3::new(1.0, 1.0, 4.0), 4.0),
            (Vec3::new(39.5, 20.0, 0.5), 0.5),
            (Vec3::new(20.0, 20.0, 30.0), 0.5),
        ];
        for (i, (c, r)) in pts.iter().enumerate() {
            g.insert(i as u32, *c, *r);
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
