//! The columns that a descent's recorded queries may have visited, as the conflict test of
//! `parallel` reads them: per level, the column ranges of the queries' [`Region`] grown by
//! the level's largest radius ([`HGrid::visit_ranges`]), and the margin beyond a region that
//! they may reach ([`HGrid::visit_margin`]).

use super::layout::{ColumnId, HGrid, Level};
use crate::engine::query_record::Region;
use crate::math::{Real, floor_i64};
use smallvec::SmallVec;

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
///
/// [`MAX_CELLS_PER_AXIS`]: super::layout::MAX_CELLS_PER_AXIS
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

impl HGrid {
    /// The largest distance, along x and y, beyond a region at which
    /// [`HGrid::visit_ranges`] may still report a column as visited: over the levels, the
    /// largest radius and a column side and a little more (1.001 times).
    pub fn visit_margin(&self) -> [Real; 2] {
        let m = |inv_c: Real, l: &Level| l.r_max + 1.001 / inv_c;
        self.levels
            .iter()
            .fold([0.0; 2], |a, l| [a[0].max(m(l.inv_cx, l)), a[1].max(m(l.inv_cy, l))])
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
    ///
    /// [`axis_cells`]: super::queries::axis_cells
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::lcg;
    use crate::math::Vec3;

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
}
