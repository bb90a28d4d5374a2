//! The grid's queries: the spheres near a box (an arc's sweep, a coordination) and the
//! spheres below a vertical line (a free fall), level by level and column by column, each
//! column read from the top down as one contiguous run (see the module doc of `grid`).

use super::columns::{Column, Columns, Entry};
use super::layout::{HGrid, Level};
use crate::math::{Real, Vec3, floor_i64, max2};
use smallvec::SmallVec;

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

impl HGrid {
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
