//! The grid queries of a speculative descent, as it records them for the conflict test of
//! `parallel`: each [`Query`] (its box, reach and slack) kept compact as a [`QueryBox`], and
//! the lateral [`Region`] they span, gathered by a [`Sweep`] while the descent runs. The
//! serial path records nothing.

use crate::math::{Real, Vec3};
use smallvec::SmallVec;

/// The lateral region a descent's grid queries read: the union of their boxes, each grown by
/// the query's reach (the falling radius), in the descent's unwrapped coordinates. A grid
/// query visits, on a level whose largest radius is `R_k`, the columns that overlap its
/// region grown by `R_k` more; `parallel` turns that into a test against a newer sphere.
/// Empty (`lo > hi`) until the first query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    pub lo: [Real; 2],
    pub hi: [Real; 2],
}

impl Region {
    pub const EMPTY: Self = Self { lo: [Real::INFINITY; 2], hi: [Real::NEG_INFINITY; 2] };

    /// Whether the region holds a query (and no infinite or NaN bound).
    pub fn is_finite(&self) -> bool {
        self.lo.iter().chain(&self.hi).all(|v| v.is_finite()) && self.lo[0] <= self.hi[0]
    }

    /// The union with the box `[lo, hi]` grown by `reach` laterally.
    #[inline]
    pub fn with(self, lo: &Vec3, hi: &Vec3, reach: Real) -> Self {
        Self {
            lo: [self.lo[0].min(lo.x - reach), self.lo[1].min(lo.y - reach)],
            hi: [self.hi[0].max(hi.x + reach), self.hi[1].max(hi.y + reach)],
        }
    }
}

/// One grid query of a descent, as its closure tests the spheres it visits: a sphere of
/// radius `R` centred at `c` can change what the query finds only if `c` lies within
/// `(R + reach) (1 + rel)` of the box `[lo, hi]` (unwrapped coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Query {
    pub lo: Vec3,
    pub hi: Vec3,
    pub reach: Real,
    pub rel: Real,
}

/// A [`Query`] as a speculative descent keeps it: the box in `f32` (28 bytes instead of 64:
/// the descents are handed from thread to thread), the reach left out (every query of a
/// descent reaches by its falling radius). [`QueryBox::bounds`] gives a box that holds the
/// query's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QueryBox {
    lo: [f32; 3],
    hi: [f32; 3],
    rel: f32,
}

impl QueryBox {
    /// `q`'s box and `rel`, each to the nearest `f32` (a plain conversion: this runs at
    /// every query of a speculative descent).
    #[inline]
    pub fn of(q: &Query) -> Self {
        Self {
            lo: [q.lo.x as f32, q.lo.y as f32, q.lo.z as f32],
            hi: [q.hi.x as f32, q.hi.y as f32, q.hi.z as f32],
            rel: q.rel as f32,
        }
    }

    /// A box that holds the query's: each bound moved outwards by an `f32` ulp of itself
    /// (twice the rounding); and `rel` (rounded by a relative `2^-24` at most).
    pub fn bounds(&self) -> ([Real; 3], [Real; 3], Real) {
        const ULP: Real = 1.0 / (1u32 << 23) as Real;
        let out = |v: f32, sign: Real| {
            let v = Real::from(v);
            v + sign * v.abs() * ULP
        };
        (self.lo.map(|v| out(v, -1.0)), self.hi.map(|v| out(v, 1.0)), Real::from(self.rel))
    }
}

/// The queries of a speculative descent (inline for a descent of a few segments).
pub type Queries = SmallVec<[QueryBox; 8]>;

/// The recorder of a speculative descent's [`Region`] and [`Query`]s.
#[derive(Debug)]
pub struct Sweep {
    region: std::cell::Cell<Region>,
    queries: std::cell::RefCell<Queries>,
}

impl Default for Sweep {
    fn default() -> Self {
        Self { region: std::cell::Cell::new(Region::EMPTY), queries: Default::default() }
    }
}

impl Sweep {
    pub fn region(&self) -> Region {
        self.region.get()
    }

    /// The queries recorded, in order.
    pub fn into_queries(self) -> Queries {
        self.queries.into_inner()
    }

    #[inline]
    pub fn add(&self, q: Query) {
        self.region.set(self.region.get().with(&q.lo, &q.hi, q.reach));
        self.queries.borrow_mut().push(QueryBox::of(&q));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::lcg;

    #[test]
    fn a_query_box_holds_its_query() {
        let mut st = 3u64;
        let mut q = |scale: Real| {
            let lo = Vec3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st)) * scale;
            let hi = lo + Vec3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st)) * 30.0;
            Query { lo: lo - Vec3::repeat(scale / 2.0), hi, reach: 1.0, rel: 1e-6 * lcg(&mut st) }
        };
        for scale in [1.0, 5000.0, 1e7] {
            for _ in 0..1000 {
                let q = q(scale);
                let (lo, hi, rel) = QueryBox::of(&q).bounds();
                for k in 0..3 {
                    assert!(lo[k] <= q.lo[k] && hi[k] >= q.hi[k], "{q:?}");
                    // Within a few f32 ulps.
                    assert!(q.lo[k] - lo[k] <= 4e-7 * q.lo[k].abs().max(1e-30));
                    assert!(hi[k] - q.hi[k] <= 4e-7 * q.hi[k].abs().max(1e-30));
                }
                assert!((rel - q.rel).abs() <= 1e-7 * q.rel);
            }
        }
        let fall = Query {
            lo: Vec3::zeros(),
            hi: Vec3::new(0.0, 0.0, Real::INFINITY),
            reach: 1.0,
            rel: 0.0,
        };
        assert_eq!(QueryBox::of(&fall).bounds().1, [0.0, 0.0, Real::INFINITY]);
    }
}
