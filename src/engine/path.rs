//! The closed-form paths of a falling sphere's centre and the events along them
//! (docs/model.md 3.2).
//!
//! Every constrained path is an arc of a circle, `F(t) = P + rho (cos t E1 + sin t E2)`,
//! `t >= 0` in the direction of motion: the meridian of one sphere (`P` its centre), the
//! circle where two spheres' contact surfaces meet, or where a sphere's meets a wall's
//! centre plane. Every event along it (a gap closing, the floor, a wall, a support's
//! reaction reaching `-Bo`) is a root of `g(t) = a cos t + b sin t + c`, solved exactly.

use crate::math::{
    EVENT_ANGLE_EPS, LEVEL_START_EPS, MISS_MARGIN, Real, Vec3, portable, wrap_angle,
};
use std::f64::consts::PI;
#[cfg(test)]
use std::f64::consts::TAU;

/// An event function `g(t) = a cos t + b sin t + c` along an arc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    pub a: Real,
    pub b: Real,
    pub c: Real,
}

impl Trig {
    /// `g(t)`.
    #[cfg(test)]
    pub fn at(&self, t: Real) -> Real {
        self.a * portable::cos(t) + self.b * portable::sin(t) + self.c
    }

    /// First `t` in `(EVENT_ANGLE_EPS, t_max]` where `g` crosses zero going down (from
    /// positive to negative), or `None`. A crossing at the very start is ignored: the
    /// contact-set rule has already checked that the motion does not enter there.
    #[cfg(test)]
    pub fn first_descent_root(&self, t_max: Real) -> Option<Real> {
        self.first_descent(t_max).map(|(t, _, _)| t)
    }

    /// [`Self::first_descent_root`], with the root's cosine and sine (from the root's algebra,
    /// not from `cos` and `sin`: right to about `1e-16`, for the cheap tests of
    /// [`Self::misses_before`] only).
    #[inline]
    pub fn first_descent(&self, t_max: Real) -> Option<(Real, Real, Real)> {
        // sqrt of a sum of squares is exactly rounded everywhere; `hypot` is the C library's.
        let r2 = self.a * self.a + self.b * self.b;
        // No crossing unless |c| < r (cheap test first: most candidates fail it).
        if self.c * self.c >= r2 {
            return None;
        }
        let r = r2.sqrt();
        let x = -self.c / r;
        if x >= 1.0 || x <= -1.0 {
            // No crossing (a tangency at |x| = 1 only touches).
            return None;
        }
        // g = r cos(t - phi) + c; it decreases through zero at t - phi = acos(x) in (0, pi).
        let phi = portable::atan2(self.b, self.a);
        let t = wrap_angle(phi + portable::acos(x));
        if !(t > EVENT_ANGLE_EPS && t <= t_max) {
            return None;
        }
        // cos(phi + alpha), sin(phi + alpha) with cos alpha = x, sin alpha >= 0.
        let sa = (1.0 - x * x).max(0.0).sqrt();
        Some((t, (self.a * x - self.b * sa) / r, (self.b * x + self.a * sa) / r))
    }

    /// Whether `g` certainly has no down-crossing in `(0, t]` (`cos_t`, `sin_t` its cosine and
    /// sine): positive at both ends, by a margin far above round-off, with its minimum (the
    /// angle of `-(a, b)`) outside `[0, t]`. Then `g` is positive all along `[0, t]`. A cheap
    /// test of a few products and a square root that spares [`Self::first_descent_root`] its
    /// `atan2` and `acos` for most candidates; when it cannot decide, it says `false`.
    #[inline]
    pub fn misses_before(&self, t: Real, cos_t: Real, sin_t: Real) -> bool {
        let r = (self.a * self.a + self.b * self.b).sqrt();
        // Far above the round-off of the sums below (about 1e-16 r), far below any gap that
        // matters. Near the minimum `g` is flat: an end whose value clears `m` is at least
        // `sqrt(2 m / r)` (4e-5 rad) from the minimum's angle, so the angle test below can
        // not be fooled by the last bits either.
        let m = MISS_MARGIN * r;
        let g0 = self.a + self.c;
        let g1 = self.a * cos_t + self.b * sin_t + self.c;
        g0 > m && g1 > m && r > 0.0 && !angle_within(-self.a / r, -self.b / r, t, cos_t)
    }

    /// Whether the function is already at zero (within `tol`) and decreasing at the start: a
    /// reaction leaving its bound right away.
    #[inline]
    pub fn released_now(&self, tol: Real) -> bool {
        self.a + self.c <= tol && self.b < 0.0
    }

    /// Like [`Self::first_descent_root`], but a function already at zero (within `tol`) and
    /// decreasing at the start gives `Some(0)`: a reaction leaving its bound right away.
    #[cfg(test)]
    pub fn first_descent_or_now(&self, t_max: Real, tol: Real) -> Option<Real> {
        if self.released_now(tol) {
            return Some(0.0);
        }
        self.first_descent_root(t_max)
    }
}

/// An arc of the centre's path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// Circle centre, micrometres.
    pub p: Vec3,
    /// Circle radius, micrometres, `> 0`.
    pub rho: Real,
    /// Unit vector from `p` to the start point.
    pub e1: Vec3,
    /// Unit tangent at the start, in the direction of motion, `e2 . e1 = 0`; `e2.z < 0`,
    /// except from the top of the circle (`e1` up), where it is horizontal to within 1e-9.
    pub e2: Vec3,
    /// Parameter of the circle's lowest point, in `(0, pi]` (a hair above `pi` from the top
    /// of the circle with a rounding-level upward `e2`): the path ends there.
    pub t_low: Real,
    /// `cos t_low` and `sin t_low` from the algebra of `t_low` (for the cheap tests of
    /// [`Trig::misses_before`] only: right to about `1e-16`, not to the bit).
    pub cs_low: (Real, Real),
}

impl Arc {
    /// The arc of radius `rho` around `p` that starts at `p + rho e1` and moves along the
    /// part of `dir` tangent to the circle. `None` when `dir` has no downward tangent part
    /// (the arc would not descend).
    pub fn new(p: Vec3, rho: Real, e1: Vec3, dir: Vec3) -> Option<Arc> {
        if rho.is_nan() || rho <= 0.0 {
            return None;
        }
        let t = dir - e1 * e1.dot(&dir);
        let tn = t.norm();
        if tn.is_nan() || tn <= 0.0 || !tn.is_finite() {
            return None;
        }
        let e2 = t / tn;
        // The path must descend; from the top of its circle (e1 up) a horizontal start is
        // the unstable balance that a drawn direction breaks (docs/model.md 2).
        if e2.z > LEVEL_START_EPS || (e2.z >= 0.0 && e1.z <= 0.0) {
            return None;
        }
        // z(t) = p.z + rho (e1.z cos t + e2.z sin t) is lowest at t = atan2(e2.z, e1.z) + pi.
        let t_low = portable::atan2(e2.z, e1.z) + PI;
        let h = (e1.z * e1.z + e2.z * e2.z).sqrt();
        let cs_low = if h > 0.0 { (-e1.z / h, -e2.z / h) } else { (-1.0, 0.0) };
        Some(Arc { p, rho, e1, e2, t_low, cs_low })
    }

    /// The meridian of a sphere of centre `c` and contact distance `reach` through `f`,
    /// moving along `dir`.
    pub fn meridian(c: Vec3, reach: Real, f: Vec3, dir: Vec3) -> Option<Arc> {
        let e1 = (f - c).try_normalize(0.0)?;
        Arc::new(c, reach, e1, dir)
    }

    /// The circle of centre `p`, axis `u` (unit) and radius `rho` through (the projection
    /// of) `f`, moving along `dir`.
    pub fn circle(p: Vec3, u: Vec3, rho: Real, f: Vec3, dir: Vec3) -> Option<Arc> {
        let d = f - p;
        let e1 = (d - u * u.dot(&d)).try_normalize(0.0)?;
        Arc::new(p, rho, e1, dir)
    }

    /// The start point, `point(0)` to the bit without the trigonometry (`cos 0` and `sin 0`
    /// are exactly 1 and 0).
    #[inline]
    pub fn start(&self) -> Vec3 {
        self.p + (self.e1 * 1.0 + self.e2 * 0.0) * self.rho
    }

    /// The centre at parameter `t`.
    #[inline]
    pub fn point(&self, t: Real) -> Vec3 {
        self.p + (self.e1 * portable::cos(t) + self.e2 * portable::sin(t)) * self.rho
    }

    /// `|F(t) - c|^2 - reach^2`: zero when the falling sphere touches a sphere of centre `c`.
    #[inline]
    pub fn ball_gap(&self, c: &Vec3, reach: Real) -> Trig {
        let w = self.p - c;
        Trig {
            a: 2.0 * self.rho * w.dot(&self.e1),
            b: 2.0 * self.rho * w.dot(&self.e2),
            c: w.norm_squared() + self.rho * self.rho - reach * reach,
        }
    }

    /// `n . F(t) - off`: the gap to a plane of centres (floor `z = r`, a wall).
    pub fn plane_gap(&self, n: &Vec3, off: Real) -> Trig {
        Trig {
            a: self.rho * n.dot(&self.e1),
            b: self.rho * n.dot(&self.e2),
            c: n.dot(&self.p) - off,
        }
    }

    /// `(F(t) - c) . z / reach`: the vertical component of the normal from a support.
    pub fn normal_z(&self, c: &Vec3, reach: Real) -> Trig {
        Trig {
            a: self.rho * self.e1.z / reach,
            b: self.rho * self.e2.z / reach,
            c: (self.p.z - c.z) / reach,
        }
    }

    /// Axis-aligned bounds of the arc over `t in [0, t_end]`.
    #[cfg(test)]
    pub fn bounds(&self, t_end: Real) -> (Vec3, Vec3) {
        self.bounds_with(t_end, portable::cos(t_end), portable::sin(t_end))
    }

    /// [`Self::bounds`] given `c1 = cos t_end` and `s1 = sin t_end`.
    pub fn bounds_with(&self, t_end: Real, c1: Real, s1: Real) -> (Vec3, Vec3) {
        let mut lo = Vec3::zeros();
        let mut hi = Vec3::zeros();
        for i in 0..3 {
            let (a, b) = (self.e1[i], self.e2[i]);
            let x0 = a;
            let x1 = a * c1 + b * s1;
            let (mut l, mut h) = (x0.min(x1), x0.max(x1));
            let amp = (a * a + b * b).sqrt();
            if amp > 0.0 {
                // The coordinate is `amp cos(t - phi)`, `(cos phi, sin phi) = (a, b) / amp`: its
                // maximum is inside when `phi` is, its minimum when `phi + pi` is.
                if angle_within(a / amp, b / amp, t_end, c1) {
                    h = amp;
                }
                if angle_within(-a / amp, -b / amp, t_end, c1) {
                    l = -amp;
                }
            }
            lo[i] = self.p[i] + self.rho * l;
            hi[i] = self.p[i] + self.rho * h;
        }
        (lo, hi)
    }
}

/// Whether the angle of the unit vector `(ca, sa)`, taken in `[0, 2 pi)`, is at most `t`
/// (`t` in `[0, 2 pi)`, `cos_t = cos t`), without an `atan2`: on `[0, pi]` the cosine
/// decreases, on `[pi, 2 pi)` it increases.
#[inline]
fn angle_within(ca: Real, sa: Real, t: Real, cos_t: Real) -> bool {
    if t <= PI { sa >= 0.0 && ca >= cos_t } else { sa >= 0.0 || ca <= cos_t }
}

/// Height at which a sphere falling along the vertical line through `(x, y)` first touches
/// a settled sphere whose centre is at squared horizontal distance `rho2 = dx^2 + dy^2` and
/// `cz` high, with contact distance `reach`; `None` when the line misses it.
#[inline]
pub fn fall_hit_height(rho2: Real, cz: Real, reach: Real) -> Option<Real> {
    let q = reach * reach - rho2;
    (q > 0.0).then(|| cz + q.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn descent_root_of_cosine_is_where_it_goes_negative() {
        // g = cos t: goes down through zero at pi/2.
        let g = Trig { a: 1.0, b: 0.0, c: 0.0 };
        assert_abs_diff_eq!(g.first_descent_root(PI).unwrap(), PI / 2.0, epsilon = 1e-15);
        // g = -cos t + 0.5 rises first; its down-crossing is at 2pi - acos(0.5).
        let g = Trig { a: -1.0, b: 0.0, c: 0.5 };
        assert_abs_diff_eq!(
            g.first_descent_root(TAU).unwrap(),
            TAU - (0.5f64).acos(),
            epsilon = 1e-14
        );
        assert!(g.first_descent_root(PI).is_none());
        // No root.
        assert!(Trig { a: 1.0, b: 0.0, c: 2.0 }.first_descent_root(TAU).is_none());
        // Root at start is ignored.
        assert!(Trig { a: 0.0, b: -1.0, c: 0.0 }.first_descent_root(1.0).is_none());
        assert_eq!(Trig { a: 0.0, b: -1.0, c: 0.0 }.first_descent_or_now(1.0, 1e-12), Some(0.0));
    }

    #[test]
    fn the_start_point_is_point_zero_to_the_bit() {
        let arc = Arc::circle(
            Vec3::new(0.3, -1.7, 2.9),
            Vec3::new(0.6, 0.0, 0.8),
            1.3,
            Vec3::new(1.1, 0.2, 3.3),
            Vec3::new(0.1, 0.3, -1.0),
        )
        .unwrap();
        let (a, b) = (arc.start(), arc.point(0.0));
        for i in 0..3 {
            assert_eq!(a[i].to_bits(), b[i].to_bits());
        }
    }

    #[test]
    fn meridian_from_the_top_reaches_the_equator_at_quarter_turn() {
        // Sphere of reach 2 at the origin; start dead on top, slide towards +x.
        let arc =
            Arc::meridian(Vec3::zeros(), 2.0, Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 0.0))
                .unwrap();
        assert_abs_diff_eq!(arc.t_low, PI, epsilon = 1e-15);
        // Release without adhesion: n_z = 0.
        let t = arc.normal_z(&Vec3::zeros(), 2.0).first_descent_root(arc.t_low).unwrap();
        assert_abs_diff_eq!(t, PI / 2.0, epsilon = 1e-15);
        let p = arc.point(t);
        assert_abs_diff_eq!(p.x, 2.0, epsilon = 1e-15);
        assert_abs_diff_eq!(p.z, 0.0, epsilon = 1e-15);
        let (lo, hi) = arc.bounds(t);
        assert_abs_diff_eq!(lo.z, 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(hi.z, 2.0, epsilon = 1e-15);
        assert_abs_diff_eq!(hi.x, 2.0, epsilon = 1e-15);
        assert_abs_diff_eq!(lo.x, 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(lo.y, 0.0, epsilon = 1e-15);
    }

    #[test]
    fn ball_gap_root_is_the_touching_point() {
        // Slide on a sphere at the origin (reach 2) from the top towards +x, and meet a
        // second sphere centred at (3, 0, 0) with reach 2: touch where |F - (3,0,0)| = 2.
        let arc =
            Arc::meridian(Vec3::zeros(), 2.0, Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 0.0))
                .unwrap();
        let c = Vec3::new(3.0, 0.0, 0.0);
        let t = arc.ball_gap(&c, 2.0).first_descent_root(arc.t_low).unwrap();
        let f = arc.point(t);
        assert_abs_diff_eq!((f - c).norm(), 2.0, epsilon = 1e-14);
        assert_abs_diff_eq!(f.norm(), 2.0, epsilon = 1e-14);
        // Symmetric point: x = 1.5.
        assert_abs_diff_eq!(f.x, 1.5, epsilon = 1e-14);
    }

    #[test]
    fn angle_test_agrees_with_atan2() {
        for k in 0..720 {
            let ang = k as f64 * TAU / 720.0 + 0.001;
            let (ca, sa) = (portable::cos(ang), portable::sin(ang));
            for t in [0.3, 1.0, PI / 2.0, 3.0, PI, 3.5, 5.0, 6.2] {
                let want = wrap_angle(portable::atan2(sa, ca)) <= t;
                assert_eq!(angle_within(ca, sa, t, portable::cos(t)), want, "angle {ang}, t {t}");
            }
        }
    }

    #[test]
    fn fall_hit_dead_on_top_and_grazing() {
        assert_eq!(fall_hit_height(0.0, 1.0, 2.0), Some(3.0));
        assert_eq!(fall_hit_height(4.0, 1.0, 2.0), None);
        assert_abs_diff_eq!(
            fall_hit_height(1.2 * 1.2 + 1.6 * 1.6, 0.0, 2.0 + 1e-9).unwrap(),
            0.0,
            epsilon = 1e-3
        );
    }
}
