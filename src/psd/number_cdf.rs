//! The tabulated number CDF every continuous kind is sampled from.
//!
//! Nodes: on each smooth piece of the density, the union of a grid uniform in `d` and a grid
//! uniform in `ln d`, each with about `GRID_INTERVALS` intervals over the whole support, plus
//! the piece ends (bin edges) exactly. The uniform grid resolves narrow distributions, the
//! geometric one the small-`d` end of wide ones where `q0 ~ d^-3` varies fastest.
//!
//! Mass: each interval's number mass, volume mass and first moment are integrated with
//! 5-point Gauss-Legendre (exact for polynomials of degree 9; the relative error on an
//! interval this narrow is far below `1e-12`), so the CDF at the nodes is accurate to
//! rounding. Sums run sequentially: identical bits everywhere.
//!
//! Inversion: inside an interval the density is taken linear between its one-sided end
//! values, scaled to the interval's exact mass; the quadratic CDF this gives is inverted
//! exactly, in a form whose every operation is monotone, so `sample` is nondecreasing in `u`
//! to the last bit. The error this shape makes is third order in the interval width.

use super::shape::{Basis, Shape};

/// Intervals of each of the two grids over the whole support.
pub const GRID_INTERVALS: usize = 4096;
/// Two nodes closer than this fraction of `d` are one node.
const NODE_MERGE_REL: f64 = 1e-12;

/// 5-point Gauss-Legendre abscissae and weights on `[-1, 1]`.
const GL_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
const GL_W: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];

/// Steps of `Table::guide` (a power of two, so that `k / GUIDE_STEPS` and `u * GUIDE_STEPS`
/// are exact).
const GUIDE_STEPS: usize = 4096;

/// No piece: the interval is a gap between bins.
const GAP: u32 = u32::MAX;

/// A tabulated number distribution. Invariants: `d` strictly increasing (but for the point
/// masses of a mixture's table, intervals of zero width); `cdf` and
/// `volume_cdf` nondecreasing from exactly 0 to exactly 1; `number_total > 0`.
#[derive(Clone, PartialEq)]
pub(crate) struct Table {
    /// Nodes, micrometres.
    d: Vec<f64>,
    /// Number CDF at the nodes.
    cdf: Vec<f64>,
    /// Volume CDF at the nodes.
    volume_cdf: Vec<f64>,
    /// One-sided number density at the left and right end of each interval (unnormalised).
    f_lo: Vec<f64>,
    f_hi: Vec<f64>,
    /// The piece each interval lies in, or `GAP`.
    piece: Vec<u32>,
    /// For each `k < GUIDE_STEPS`, the last interval whose CDF starts at or below
    /// `k / GUIDE_STEPS`: where `sample`'s search for a `u` in that step starts (a step or
    /// two instead of a binary search over thousands of nodes; the same interval).
    guide: Vec<u32>,
    /// Unnormalised integrals of `q0`, `d q0` and `d^3 q0` over the support.
    number_total: f64,
    first_moment: f64,
    third_moment: f64,
}

/// A summary: the nodes would print thousands of numbers into every log line of a spec.
impl std::fmt::Debug for Table {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Table")
            .field("nodes", &self.d.len())
            .field("d_min", &self.d_min())
            .field("d_max", &self.d_max())
            .field("mean_d", &self.mean_d())
            .finish_non_exhaustive()
    }
}

/// `integral of f over [a, b]` by 5-point Gauss-Legendre.
fn gauss5(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = 0.0;
    for k in 0..5 {
        s += GL_W[k] * f(m + h * GL_X[k]);
    }
    s * h
}

/// Nodes of piece `[a, b]` of a support `[lo, hi]`.
fn piece_nodes(a: f64, b: f64, lo: f64, hi: f64) -> Vec<f64> {
    use crate::math::portable;
    // Intervals for a piece of `share = num / den` of the support. For sizes near f64::MAX
    // (a job of 1e307 um spheres) `GRID_INTERVALS * num` overflows to infinity, and an
    // infinite count would ask for `usize::MAX` nodes: then the share is taken first. (Not
    // always: that would round differently and move the nodes of ordinary jobs.) A piece
    // lies inside `[lo, hi]`, so no count exceeds `GRID_INTERVALS`.
    let count = |num: f64, den: f64| {
        let n = GRID_INTERVALS as f64 * num / den;
        let n = if n.is_finite() { n } else { GRID_INTERVALS as f64 * (num / den) };
        (n.ceil() as usize).clamp(1, GRID_INTERVALS)
    };
    let n_lin = count(b - a, hi - lo);
    let log_span = portable::ln(hi / lo);
    let piece_log = portable::ln(b / a);
    let n_geo = count(piece_log, log_span);
    let mut x: Vec<f64> = Vec::with_capacity(n_lin + n_geo + 2);
    x.extend((1..n_lin).map(|k| a + (b - a) * (k as f64 / n_lin as f64)));
    x.extend((1..n_geo).map(|k| a * portable::exp(piece_log * (k as f64 / n_geo as f64))));
    x.sort_by(f64::total_cmp);
    let mut out = Vec::with_capacity(x.len() + 2);
    out.push(a);
    for v in x {
        let last = *out.last().unwrap_or(&a);
        if v > last * (1.0 + NODE_MERGE_REL) && v < b * (1.0 - NODE_MERGE_REL) {
            out.push(v);
        }
    }
    out.push(b);
    out
}

impl Table {
    /// Tabulates `shape` on `basis`. `None` when the density holds no finite positive mass.
    pub fn build(shape: &Shape, basis: Basis) -> Option<Table> {
        let (lo, hi) = shape.support();
        if !(lo > 0.0 && hi > lo && hi.is_finite()) {
            return None;
        }
        let mut t = Table {
            d: vec![],
            cdf: vec![0.0],
            volume_cdf: vec![0.0],
            f_lo: vec![],
            f_hi: vec![],
            piece: vec![],
            guide: vec![],
            number_total: 0.0,
            first_moment: 0.0,
            third_moment: 0.0,
        };
        let (mut n_sum, mut v_sum) = (0.0, 0.0);
        for (p, (a, b)) in shape.pieces().into_iter().enumerate() {
            let (a, b) = (a.max(lo), b.min(hi));
            if b <= a {
                continue;
            }
            match t.d.last() {
                None => t.d.push(a),
                Some(&last) if a > last => {
                    // A gap between bins: one interval of zero mass.
                    t.d.push(a);
                    t.f_lo.push(0.0);
                    t.f_hi.push(0.0);
                    t.piece.push(GAP);
                    t.cdf.push(n_sum);
                    t.volume_cdf.push(v_sum);
                }
                Some(_) => {}
            }
            let q = |x: f64| shape.number_density(basis, p, x);
            let nodes = piece_nodes(a, b, lo, hi);
            for w in nodes.windows(2) {
                let (x0, x1) = (w[0], w[1]);
                n_sum += gauss5(x0, x1, q);
                v_sum += gauss5(x0, x1, |x| x * x * x * q(x));
                t.first_moment += gauss5(x0, x1, |x| x * q(x));
                t.d.push(x1);
                t.f_lo.push(q(x0));
                t.f_hi.push(q(x1));
                t.piece.push(p as u32);
                t.cdf.push(n_sum);
                t.volume_cdf.push(v_sum);
            }
        }
        t.finish(n_sum, v_sum)
    }

    /// A table given by its intervals (a mixture's, `mixture_table.rs`): nodes `d`
    /// nondecreasing, interval `i` from `d[i]` to `d[i + 1]` with number mass `mass[i] >= 0`
    /// and a density linear from `f_lo[i]` to `f_hi[i]` (any common scale: only their ratio
    /// shapes the interval). An interval of zero width is a point mass (a monodisperse
    /// component): `sample` returns its diameter for every `u` in its step. Such a table
    /// has no `Shape`: its CDFs are the caller's, not `cdf_at`'s. `None` when it holds no
    /// finite positive mass.
    pub fn from_intervals(
        d: Vec<f64>,
        mass: &[f64],
        f_lo: Vec<f64>,
        f_hi: Vec<f64>,
    ) -> Option<Table> {
        debug_assert!(d.len() == mass.len() + 1 && f_lo.len() == mass.len());
        let mut t = Table {
            cdf: Vec::with_capacity(d.len()),
            volume_cdf: Vec::with_capacity(d.len()),
            piece: mass.iter().map(|&m| if m > 0.0 { 0 } else { GAP }).collect(),
            d,
            f_lo,
            f_hi,
            guide: vec![],
            number_total: 0.0,
            first_moment: 0.0,
            third_moment: 0.0,
        };
        let (mut n_sum, mut v_sum) = (0.0, 0.0);
        t.cdf.push(0.0);
        t.volume_cdf.push(0.0);
        for (i, &m) in mass.iter().enumerate() {
            let (x0, x1) = (t.d[i], t.d[i + 1]);
            let (first, third) = if x1 > x0 {
                // The density the interval is sampled with, scaled to its mass.
                let w = x1 - x0;
                let s = 0.5 * (t.f_lo[i] + t.f_hi[i]) * w;
                let (a, b) = (t.f_lo[i], t.f_hi[i]);
                let q = |x: f64| {
                    if s > 0.0 && s.is_finite() {
                        m * (a + (b - a) * ((x - x0) / w)) / s
                    } else {
                        m / w
                    }
                };
                (gauss5(x0, x1, |x| x * q(x)), gauss5(x0, x1, |x| x * x * x * q(x)))
            } else {
                (m * x0, m * x0 * x0 * x0)
            };
            n_sum += m;
            v_sum += third;
            t.first_moment += first;
            t.cdf.push(n_sum);
            t.volume_cdf.push(v_sum);
        }
        t.finish(n_sum, v_sum)
    }

    /// Normalises the CDFs accumulated to `n_sum` and `v_sum`, trims the empty ends and
    /// builds the guide.
    fn finish(mut self, n_sum: f64, v_sum: f64) -> Option<Table> {
        let t = &mut self;
        if !(n_sum > 0.0 && n_sum.is_finite() && v_sum > 0.0 && v_sum.is_finite()) {
            return None;
        }
        t.number_total = n_sum;
        t.third_moment = v_sum;
        for c in &mut t.cdf {
            *c /= n_sum;
        }
        for c in &mut t.volume_cdf {
            *c /= v_sum;
        }
        let n = t.d.len() - 1;
        t.cdf[n] = 1.0;
        t.volume_cdf[n] = 1.0;
        t.trim();
        t.guide =
            (0..GUIDE_STEPS).map(|k| t.interval_at(k as f64 / GUIDE_STEPS as f64) as u32).collect();
        Some(self)
    }

    /// The last interval `i` with `cdf[i] <= u`, by binary search (`u` in `[0, 1)`).
    fn interval_at(&self, u: f64) -> usize {
        self.cdf.partition_point(|&c| c <= u) - 1
    }

    /// Drops leading and trailing intervals of zero number mass, so the ends are attained.
    fn trim(&mut self) {
        let first = self.cdf.partition_point(|&c| c <= 0.0).saturating_sub(1);
        let last = self.cdf.partition_point(|&c| c < 1.0).min(self.d.len() - 1);
        if first == 0 && last == self.d.len() - 1 {
            return;
        }
        self.d = self.d[first..=last].to_vec();
        self.cdf = self.cdf[first..=last].to_vec();
        self.volume_cdf = self.volume_cdf[first..=last].to_vec();
        self.f_lo = self.f_lo[first..last].to_vec();
        self.f_hi = self.f_hi[first..last].to_vec();
        self.piece = self.piece[first..last].to_vec();
        let n = self.d.len() - 1;
        self.volume_cdf[0] = 0.0;
        self.volume_cdf[n] = 1.0;
    }

    /// The nodes, micrometres (nondecreasing; strictly increasing but for a mixture's
    /// point masses).
    pub fn nodes(&self) -> &[f64] {
        &self.d
    }

    /// The density `sample` draws interval `i` with (`d[i]` to `d[i + 1]`), at `x` in it:
    /// linear between the interval's one-sided end values, scaled to its number mass, per
    /// micrometre of the normalised number distribution (uniform when the end values are
    /// not usable, as `invert_linear_density` falls back to). Zero in a gap.
    pub fn sampled_density(&self, i: usize, x: f64) -> f64 {
        let (x0, x1) = (self.d[i], self.d[i + 1]);
        let m = self.cdf[i + 1] - self.cdf[i];
        let w = x1 - x0;
        if !(m > 0.0 && w > 0.0) {
            return 0.0;
        }
        let (a, b) = (self.f_lo[i], self.f_hi[i]);
        let s = 0.5 * (a + b);
        if !(s > 0.0 && s.is_finite()) {
            return m / w;
        }
        m * (a + (b - a) * ((x - x0) / w)) / (s * w)
    }

    pub fn d_min(&self) -> f64 {
        self.d[0]
    }
    pub fn d_max(&self) -> f64 {
        self.d[self.d.len() - 1]
    }
    /// Number-weighted `E[d]`, micrometres.
    pub fn mean_d(&self) -> f64 {
        self.first_moment / self.number_total
    }
    /// Number-weighted `E[d^3]`, um^3.
    pub fn mean_d3(&self) -> f64 {
        self.third_moment / self.number_total
    }

    /// The diameter at number-CDF value `u` (clamped to `[0, 1]`; NaN gives `d_min`).
    pub fn sample(&self, u: f64) -> f64 {
        let n = self.d.len() - 1;
        if u.is_nan() || u <= 0.0 {
            return self.d[0];
        }
        if u >= 1.0 {
            return self.d[n];
        }
        // The interval with cdf[i] <= u < cdf[i + 1] (it has positive mass): the last with
        // cdf[i] <= u, found forward from the guide's start for u's step (`cdf[n] = 1 > u`
        // ends the search).
        let mut i = self.guide[(u * GUIDE_STEPS as f64) as usize] as usize;
        while self.cdf[i + 1] <= u {
            i += 1;
        }
        let (c0, c1) = (self.cdf[i], self.cdf[i + 1]);
        let g = (u - c0) / (c1 - c0);
        let t = invert_linear_density(self.f_lo[i], self.f_hi[i], g);
        let (x0, x1) = (self.d[i], self.d[i + 1]);
        (x0 + t * (x1 - x0)).clamp(x0, x1)
    }

    /// Number CDF (`volume = false`) or volume CDF at `d`, integrated exactly (Gauss-Legendre)
    /// from the interval's node, not through the sampling interpolant.
    pub fn cdf_at(&self, shape: &Shape, basis: Basis, d: f64, volume: bool) -> f64 {
        let n = self.d.len() - 1;
        if d.is_nan() || d <= self.d[0] {
            return 0.0;
        }
        if d >= self.d[n] {
            return 1.0;
        }
        let i = self.d.partition_point(|&x| x <= d) - 1;
        let (table, total) = if volume {
            (&self.volume_cdf, self.third_moment)
        } else {
            (&self.cdf, self.number_total)
        };
        let p = self.piece[i];
        if p == GAP {
            return table[i];
        }
        let q = |x: f64| shape.number_density(basis, p as usize, x);
        let part = if volume {
            gauss5(self.d[i], d, |x| x * x * x * q(x))
        } else {
            gauss5(self.d[i], d, q)
        };
        (table[i] + part / total).clamp(table[i], table[i + 1])
    }
}

/// The `t` in `[0, 1]` where the normalised CDF of a density linear from `fa` (at `t = 0`)
/// to `fb` (at `t = 1`) reaches `g` in `[0, 1]`.
///
/// A decreasing (or flat) density uses `t = 2 g s / (fa + sqrt(fa^2 + 2 (fb - fa) s g))`
/// with `s = (fa + fb) / 2`: the numerator grows and the denominator shrinks with `g`, and
/// each correctly rounded operation is monotone, so `t` is nondecreasing in `g` bit for bit
/// (and free of cancellation). An increasing density is the mirror image of a decreasing one.
fn invert_linear_density(fa: f64, fb: f64, g: f64) -> f64 {
    let s = 0.5 * (fa + fb);
    if !(s > 0.0 && s.is_finite()) {
        return g;
    }
    let t = if fb <= fa { decreasing(fa, fb, s, g) } else { 1.0 - decreasing(fb, fa, s, 1.0 - g) };
    t.clamp(0.0, 1.0)
}

fn decreasing(fa: f64, fb: f64, s: f64, g: f64) -> f64 {
    let k = 2.0 * (fb - fa) * s;
    (2.0 * s * g) / (fa + (fa * fa + k * g).max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guided_search_finds_the_binary_search_s_interval() {
        // A lognormal (thousands of nodes) and a table with a gap between its bins: at the
        // guide's steps, at every node's CDF and just beside it, and at random points,
        // `sample` starts from the interval the binary search finds.
        let shapes = [
            Shape::LogNormal { mu: 7.9f64.ln(), sigma: 0.5, lo: 1.0, hi: 16.0 },
            Shape::Bins { bins: vec![(1.0, 1.2, 4.5), (19.0, 20.0, 0.1)] },
        ];
        for shape in &shapes {
            let t = Table::build(shape, Basis::Number).unwrap();
            let mut us: Vec<f64> =
                (0..GUIDE_STEPS).map(|k| k as f64 / GUIDE_STEPS as f64).collect();
            for &c in &t.cdf {
                us.extend([c, c.next_down(), c.next_up()]);
            }
            let mut st = 1u64;
            us.extend((0..10_000).map(|_| {
                st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (st >> 11) as f64 / (1u64 << 53) as f64
            }));
            for u in us.into_iter().filter(|u| *u > 0.0 && *u < 1.0) {
                let i = t.interval_at(u);
                let mut j = t.guide[(u * GUIDE_STEPS as f64) as usize] as usize;
                assert!(j <= i, "u {u}: guide {j} past {i}");
                while t.cdf[j + 1] <= u {
                    j += 1;
                }
                assert_eq!(i, j, "u {u}");
            }
        }
    }

    #[test]
    fn linear_density_inverse_solves_the_quadratic() {
        for &(fa, fb) in &[(1.0, 1.0), (1.0, 3.0), (3.0, 1.0), (0.0, 2.0), (2.0, 0.0)] {
            let s = 0.5 * (fa + fb);
            for k in 0..=20 {
                let g = k as f64 / 20.0;
                let t = invert_linear_density(fa, fb, g);
                let cdf = (fa * t + 0.5 * (fb - fa) * t * t) / s;
                assert!((cdf - g).abs() < 1e-12, "fa {fa} fb {fb} g {g}: t {t} cdf {cdf}");
            }
        }
    }
}
