//! The conflict test of a speculative descent: whether a sphere committed after its snapshot
//! (earlier in the same batch) could change it. The spheres committed in a batch are listed
//! by coarse tile ([`Stamps`]), so that a descent reads a few tiles near its region; a sphere
//! found there conflicts when its column is one the descent's queries may have visited and it
//! lies within the reach of one of them ([`reaches`]). See the module doc of `parallel` for
//! why a descent that passes is exact.

use crate::engine::grid::ColumnId;
use crate::engine::query_record::{QueryBox, Region};
use crate::math::{Real, Vec3, floor_i64, max2, min_image};

/// The coarse tiles of the bed: about two largest diameters wide (at most about one per
/// sphere of the job, so a small job on a huge bed does not pay for its area). The
/// [`Stamps`] list the spheres committed in the current batch by tile, so that checking a
/// descent reads a few tiles and the spheres in them, not every sphere of the batch.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tiles {
    n: [usize; 2],
    /// Tiles per micrometre along x and y.
    inv: [Real; 2],
    periodic: bool,
}

/// The tiles a region grown by a margin overlaps, `[a, b]` along each axis (unwrapped on a
/// periodic bed); `None` for every tile.
#[derive(Clone, Copy, Debug)]
pub(super) struct TileRect(Option<[(i64, i64); 2]>);

impl Tiles {
    pub(super) fn new(lx: Real, ly: Real, d_max: Real, periodic: bool, spheres: u64) -> Self {
        let most = spheres.clamp(1 << 12, 1 << 22) as f64;
        let mut side = 2.0 * d_max;
        let count = |side: Real| (lx / side).floor().max(1.0) * (ly / side).floor().max(1.0);
        while count(side) > most {
            side *= 2.0;
        }
        let n = [(lx / side).floor().max(1.0) as usize, (ly / side).floor().max(1.0) as usize];
        Self { n, inv: [n[0] as Real / lx, n[1] as Real / ly], periodic }
    }

    fn tile(&self, x: Real, axis: usize) -> usize {
        ((x * self.inv[axis]).floor().max(0.0) as usize).min(self.n[axis] - 1)
    }

    /// The tiles within `margin` of `region` (a region without a query: all).
    pub(super) fn rect(&self, region: &Region, margin: [Real; 2]) -> TileRect {
        if !region.is_finite() {
            return TileRect(None);
        }
        let range = |axis: usize| {
            let eps = 1e-6 / self.inv[axis];
            let n = self.n[axis] as i64;
            let a = floor_i64((region.lo[axis] - margin[axis] - eps) * self.inv[axis]);
            let b = floor_i64((region.hi[axis] + margin[axis] + eps) * self.inv[axis]);
            if a > b || (self.periodic && b - a + 1 >= n) {
                (0, n - 1)
            } else if self.periodic {
                (a, b)
            } else {
                (a.max(0), b.min(n - 1))
            }
        };
        TileRect(Some([range(0), range(1)]))
    }
}

/// A sphere committed in the current batch, as the conflict test reads it: its column,
/// centre (wrapped) and radius.
#[derive(Clone, Copy, Debug)]
pub(super) struct Mark {
    pub(super) column: ColumnId,
    pub(super) center: Vec3,
    pub(super) r: Real,
    /// The previous mark of its tile in this batch ([`NO_MARK`]: none).
    next: u32,
}

const NO_MARK: u32 = u32::MAX;

/// The spheres committed in the current batch, listed by tile.
pub(super) struct Stamps {
    tiles: Tiles,
    /// Per tile (`iy * nx + ix`): the batch that last had a sphere committed in it (0:
    /// never), and its latest mark in that batch.
    stamp: Vec<(u32, u32)>,
    batch: u32,
    marks: Vec<Mark>,
}

impl Stamps {
    pub(super) fn new(tiles: Tiles) -> Self {
        let stamp = vec![(0, NO_MARK); tiles.n[0] * tiles.n[1]];
        Self { tiles, stamp, batch: 0, marks: Vec::new() }
    }

    pub(super) fn next_batch(&mut self) {
        self.marks.clear();
        self.batch = self.batch.wrapping_add(1);
        if self.batch == 0 {
            self.stamp.fill((0, NO_MARK));
            self.batch = 1;
        }
    }

    /// Records a sphere committed in this batch in `column`, centred at `center` (wrapped),
    /// of radius `r`.
    pub(super) fn mark(&mut self, column: ColumnId, center: Vec3, r: Real) {
        let t = &self.tiles;
        let i = t.tile(center.y, 1) * t.n[0] + t.tile(center.x, 0);
        let (batch, head) = self.stamp[i];
        let next = if batch == self.batch { head } else { NO_MARK };
        self.stamp[i] = (self.batch, self.marks.len() as u32);
        self.marks.push(Mark { column, center, r, next });
    }

    /// Whether `hit` holds for a sphere committed in this batch in a tile of `rect` (for
    /// any of them, when `rect` is every tile); only those are read.
    pub(super) fn any_near(&self, rect: &TileRect, mut hit: impl FnMut(&Mark) -> bool) -> bool {
        let Some([(xa, xb), (ya, yb)]) = rect.0 else { return self.marks.iter().any(hit) };
        // Wrapped once at the start of each range, then stepped (no division per tile).
        let [nx, ny] = self.tiles.n;
        let x0 = xa.rem_euclid(nx as i64) as usize;
        let mut ty = ya.rem_euclid(ny as i64) as usize;
        for _ in ya..=yb {
            let row = &self.stamp[ty * nx..(ty + 1) * nx];
            let mut tx = x0;
            for _ in xa..=xb {
                let (batch, mut k) = row[tx];
                if batch == self.batch {
                    while k != NO_MARK {
                        let m = &self.marks[k as usize];
                        if hit(m) {
                            return true;
                        }
                        k = m.next;
                    }
                }
                tx += 1;
                if tx == nx {
                    tx = 0;
                }
            }
            ty += 1;
            if ty == ny {
                ty = 0;
            }
        }
        false
    }
}

/// Relative slack of [`reaches`] over the queries' own tests, against the last bits of
/// their arithmetic (the images and distances are computed another way here).
const REACH_SLACK: Real = 1e-6;

/// Whether a sphere of radius `big_r` centred at `c` (wrapped) lies where one of `queries`
/// of a descent of falling radius `r` could have seen it ([`Query`]), on a bed of periods
/// `(px, py)` (infinite between walls). A query too wide for the minimum image to be the
/// only image near it, or any NaN, counts as reached.
///
/// [`Query`]: crate::engine::query_record::Query
pub(super) fn reaches(
    queries: &[QueryBox],
    r: Real,
    c: &Vec3,
    big_r: Real,
    (px, py): (Real, Real),
) -> bool {
    queries.iter().any(|q| {
        let (lo, hi, rel) = q.bounds();
        let lim = (big_r + r) * (1.0 + rel) * (1.0 + REACH_SLACK);
        let (hx, hy) = (0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]));
        if !(hx + lim < 0.25 * px && hy + lim < 0.25 * py) {
            return true;
        }
        let dx = max2(min_image(c.x - 0.5 * (lo[0] + hi[0]), px).abs() - hx, 0.0);
        let dy = max2(min_image(c.y - 0.5 * (lo[1] + hi[1]), py).abs() - hy, 0.0);
        let dz = max2(max2(lo[2] - c.z, c.z - hi[2]), 0.0);
        let d2 = dx * dx + dy * dy + dz * dz;
        d2 <= lim * lim || d2.is_nan()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::grid::HGrid;
    use crate::engine::lcg;
    use crate::engine::query_record::Query;

    #[test]
    fn a_sphere_reaches_a_query_within_the_sum_of_radii_of_its_box() {
        let q = Query {
            lo: Vec3::new(0.0, 0.0, 0.0),
            hi: Vec3::new(1.0, 0.0, 0.0),
            reach: 0.5,
            rel: 0.0,
        };
        let walls = (Real::INFINITY, Real::INFINITY);
        let at = |x: Real, y: Real, z: Real| Vec3::new(x, y, z);
        let reached =
            |q: &Query, c: Vec3, p: (Real, Real)| reaches(&[QueryBox::of(q)], q.reach, &c, 0.5, p);
        // A sphere of radius 0.5 at distance 1 from the box touches its reach; a little
        // farther, along any axis, it does not.
        assert!(reached(&q, at(2.0, 0.0, 0.0), walls));
        assert!(!reached(&q, at(2.001, 0.0, 0.0), walls));
        assert!(!reached(&q, at(0.5, 0.7, 0.8), walls));
        assert!(reached(&q, at(0.5, 0.6, 0.8), walls));
        // `rel` widens the reach: (0.5 + 0.5) (1 + 0.01).
        assert!(reached(&Query { rel: 0.01, ..q }, at(2.009, 0.0, 0.0), walls));
        assert!(!reached(&Query { rel: 0.01, ..q }, at(2.011, 0.0, 0.0), walls));
        // Across the seam of a periodic bed (x = 9.5 is 0.5 from the box) but not between
        // walls.
        assert!(reached(&q, at(9.5, 0.0, 0.0), (10.0, 10.0)));
        assert!(!reached(&q, at(9.5, 0.0, 0.0), walls));
        // A fall from infinitely high reaches everything above its landing point.
        let fall = Query { hi: Vec3::new(0.0, 0.0, Real::INFINITY), ..q };
        assert!(reached(&fall, at(0.0, 0.5, 1e9), walls));
        assert!(!reached(&fall, at(0.0, 0.5, -1.0), walls));
        // A query wider than a quarter period, a NaN centre: reached, to be safe.
        assert!(reached(&q, at(2.0, 2.0, 0.0), (4.0, 40.0)));
        assert!(reached(&q, at(Real::NAN, 0.0, 0.0), walls));
        assert!(!reaches(&[], 0.5, &at(0.0, 0.0, 0.0), 0.5, walls));
    }

    #[test]
    fn the_stamps_never_filter_out_a_column_the_exact_test_would_report() {
        // Diameters 1 to 8 on periodic and walled beds; spheres committed in a batch and
        // regions anywhere (across the seams too): the spheres of the tiles near a region
        // include every committed sphere whose column `may_visit` reports for it; and most
        // regions have none near.
        for periodic in [true, false] {
            let (lx, ly) = (400.0, 300.0);
            let mut g = HGrid::new(lx, ly, 1.0, 8.0, periodic, 1000);
            let mut st = 5u64;
            let sphere = |st: &mut u64| {
                let c = Vec3::new(lcg(st) * lx, lcg(st) * ly, lcg(st) * 10.0);
                (c, 0.5 + 3.5 * lcg(st) * lcg(st))
            };
            for id in 0..300 {
                let (c, r) = sphere(&mut st);
                g.insert(id, c, r).unwrap();
            }
            let tiles = Tiles::new(lx, ly, g.d_max(), periodic, 1000);
            let mut stamps = Stamps::new(tiles);
            let (mut hits, mut filtered) = (0, 0);
            for _ in 0..40 {
                stamps.next_batch();
                let margin = g.visit_margin();
                for _ in 0..8 {
                    let (c, r) = sphere(&mut st);
                    stamps.mark(g.column_of(&c, r), c, r);
                }
                for _ in 0..50 {
                    let lo = Vec3::new(lcg(&mut st) * (lx + 20.0) - 10.0, lcg(&mut st) * ly, 0.0);
                    let hi = lo + Vec3::new(6.0 * lcg(&mut st), 6.0 * lcg(&mut st), 0.0);
                    let region = Region::EMPTY.with(&lo, &hi, 0.5 + 3.0 * lcg(&mut st));
                    let visits = |m: &Mark| g.may_visit(&region, &m.column);
                    let exact = stamps.marks.iter().any(visits);
                    let rect = tiles.rect(&region, margin);
                    assert_eq!(stamps.any_near(&rect, visits), exact, "{region:?}");
                    let near = stamps.any_near(&rect, |_| true);
                    hits += exact as usize;
                    filtered += !near as usize;
                }
            }
            assert!(hits > 20 && filtered > 1000, "{hits} {filtered}");
        }
    }
}
