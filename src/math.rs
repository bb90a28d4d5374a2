//! Scalar and vector types, named tolerances and the one trigonometric kernel every path
//! event uses.
//!
//! Everything geometric imports its types and tolerances from here. Tolerances are
//! relative: a length tolerance is multiplied by the length it compares (a contact distance
//! `D = R + r`, a radius), an angle tolerance is in radians, a unit-vector tolerance is
//! dimensionless.
//!
//! Determinism: transcendental functions come from the pure-Rust `libm` crate, never from
//! the platform's C library, so the same inputs give the same bits on every machine.

/// The scalar of every geometric computation.
pub type Real = f64;
/// A point or a vector in the bed frame (micrometres, `z` up).
pub type Vec3 = nalgebra::Vector3<Real>;

/// Standard gravity, m/s^2 (docs/model.md 1; the paper uses 9.8).
pub const GRAVITY: Real = 9.81;

/// A sphere touches a surface when its gap is at most this fraction of the contact
/// distance `D` (docs/model.md 3.1: `|F - c| - D <= 1e-9 D`).
pub const CONTACT_REL: Real = 1e-9;
/// Cheap squared-distance tests that must keep every candidate the exact contact test could
/// accept use twice the contact tolerance.
pub const CONTACT_PREFILTER_REL: Real = 2.0 * CONTACT_REL;
/// Reactions and normal velocities are compared with this slack (docs/model.md 3.1).
pub const VALIDITY_EPS: Real = 1e-12;
/// Below this Gram determinant a set of contact normals is treated as dependent.
pub const GRAM_DET_MIN: Real = 1e-12;
/// Events closer than this along a path (radians) are one event (docs/model.md 3.2).
pub const EVENT_ANGLE_EPS: Real = 1e-9;
/// A sphere lands "dead on top" of another when its horizontal offset is below this
/// fraction of the contact distance; its slide azimuth is then drawn (docs/model.md 2).
pub const DEAD_ON_TOP_REL: Real = 1e-12;
/// Coordination counts a sphere-sphere pair whose gap is below this fraction of the smaller
/// diameter (docs/model.md 5).
pub const COORDINATION_GAP_REL: Real = 1e-6;
/// The invariant checker allows overlaps up to this fraction of the contact distance.
pub const OVERLAP_REL: Real = 1e-9;
/// The invariant checker's touching test for a recorded support, relative to the contact
/// distance: `1e3 * CONTACT_REL = 1e-6`. Looser than the engine's own, because the checker
/// recomputes gaps from the stored centres (wrapped into the domain, so rounded once more)
/// and must not flag round-off as a missing support.
pub const SUPPORT_TOUCH_REL: Real = 1e3 * CONTACT_REL;

/// An event function `a cos t + b sin t + c` is taken to stay positive on an interval only
/// when it exceeds `MISS_MARGIN sqrt(a^2 + b^2)` at both ends (`Trig::misses_before`): seven
/// orders of magnitude above the round-off of evaluating it, so the cheap test never rejects
/// a root the exact solver would find.
pub const MISS_MARGIN: Real = 1e-9;
/// The bounding box of an arc's candidates, computed from a cosine and sine right to about
/// `1e-16` rather than from `cos` and `sin`, is grown by this much times the arc's radius on
/// every side: a thousand times its error, and far below any distance that matters.
pub const BOUNDS_PAD: Real = 1e-13;

/// Below this speed (`|v|` per unit weight, dimensionless: 1 is free fall) a chosen motion
/// is rest (docs/model.md 3.1). `v` of a resting set is a sum of unit normals weighted by
/// reactions of order 1, so its round-off is about `1e-16`; `1e-9` separates that from any
/// real motion, whose slope on the constraint is far steeper.
pub const REST_SPEED: Real = 1e-9;

/// The factors by which `VALIDITY_EPS` is relaxed, in turn, when no active set is valid
/// (docs/model.md 3.1 [impl]): 1 is the contract's own tolerance; `1e3` (`1e-9`, the contact
/// tolerance) absorbs reactions and normal speeds computed from nearly dependent normals,
/// whose round-off grows as the inverse of the Gram determinant; `1e6` (`1e-6`) is the last
/// resort before the descent is counted as an anomaly. Never needed in any test or benchmark.
pub const SLACK_LADDER: [Real; 3] = [1.0, 1e3, 1e6];

/// How far above horizontal (the `z` of a unit tangent) an arc may start: from the top of
/// its circle (the start point straight above the centre) the tangent is horizontal in exact
/// arithmetic and round-off leaves it a hair either way. `1e-9` is far above round-off
/// (`1e-16`) and far below any real climb (the contact rule only yields descending motions).
pub const LEVEL_START_EPS: Real = 1e-9;

/// A motion goes straight into a contact (at first order) when the cosine between its
/// direction and the contact's outward normal is below `-ENTRY_COS_EPS`. The contact rule
/// allows `-VALIDITY_EPS / |v|`, which stays below this bound for every motion faster than
/// `REST_SPEED / 1e3`; a drawn direction (an unstable balance) has no such guarantee.
pub const ENTRY_COS_EPS: Real = 1e-9;

/// Conversions between the API's micrometres and SI metres.
pub const UM: Real = 1e-6;

/// `acos`, `atan2`, `sin`, `cos` from `libm`: identical bits on every platform.
pub mod portable {
    use super::Real;
    /// Sine, `libm`'s.
    #[inline]
    pub fn sin(x: Real) -> Real {
        libm::sin(x)
    }
    /// Cosine, `libm`'s.
    #[inline]
    pub fn cos(x: Real) -> Real {
        libm::cos(x)
    }
    /// Arc cosine of `x` clamped to `[-1, 1]`, `libm`'s.
    #[inline]
    pub fn acos(x: Real) -> Real {
        libm::acos(x.clamp(-1.0, 1.0))
    }
    /// `atan2(y, x)`, `libm`'s.
    #[inline]
    pub fn atan2(y: Real, x: Real) -> Real {
        libm::atan2(y, x)
    }
    /// Exponential, `libm`'s.
    #[inline]
    pub fn exp(x: Real) -> Real {
        libm::exp(x)
    }
    /// Natural logarithm, `libm`'s.
    #[inline]
    pub fn ln(x: Real) -> Real {
        libm::log(x)
    }
    /// Base-2 logarithm, `libm`'s.
    #[inline]
    pub fn log2(x: Real) -> Real {
        libm::log2(x)
    }
    /// Error function, `libm`'s.
    #[inline]
    pub fn erf(x: Real) -> Real {
        libm::erf(x)
    }
    /// Complementary error function, `libm`'s.
    #[inline]
    pub fn erfc(x: Real) -> Real {
        libm::erfc(x)
    }
    /// `x^y`, `libm`'s.
    #[inline]
    pub fn pow(x: Real, y: Real) -> Real {
        libm::pow(x, y)
    }
}

/// A number as a message or a file name shows it: the shortest round trip (`Display`) when
/// that is short, scientific notation when it would be long (`5e-324` and `1.3e-216`, which
/// `{}` writes with hundreds of digits); `-0` as `0`. For people and paths, never for data
/// files (the CSV's format is `export::decimal`'s).
#[derive(Clone, Copy, Debug)]
pub struct Brief(pub f64);

impl std::fmt::Display for Brief {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        /// Longest plain decimal kept plain (`0.000001` and `123456789012345680` are).
        const PLAIN_MAX_LEN: usize = 24;
        let v = self.0;
        if v == 0.0 {
            return f.write_str("0");
        }
        let plain = format!("{v}");
        if plain.len() <= PLAIN_MAX_LEN { f.write_str(&plain) } else { write!(f, "{v:e}") }
    }
}

/// Minimum-image difference of one coordinate on a periodic axis of length `l`
/// (`l = INFINITY` for a bounded axis: no wrap).
#[inline]
pub fn min_image(d: Real, l: Real) -> Real {
    // Differences of wrapped coordinates lie within (-l, l), so one or two steps suffice;
    // this avoids a call to `round` in the hottest loop. An infinite `l` never steps.
    let h = 0.5 * l;
    let mut d = d;
    while d > h {
        d -= l;
    }
    while d < -h {
        d += l;
    }
    d
}

/// The larger of two numbers that are not NaN, as one `maxsd`: `f64::max`'s handling of
/// NaN costs several instructions in the innermost loops. Equal operands (`-0` and `0`
/// included) give `b`.
#[inline]
pub fn max2(a: Real, b: Real) -> Real {
    if a > b { a } else { b }
}

/// `floor(x)` as an integer, exact for `|x| < 2^52`, without the library call that `f64::floor`
/// becomes on baseline x86-64.
#[inline]
pub fn floor_i64(x: Real) -> i64 {
    let i = x as i64;
    if (i as Real) > x { i - 1 } else { i }
}

/// An angle in `(-2 pi, 4 pi)` brought into `[0, 2 pi)` (cheaper than `rem_euclid`).
#[inline]
pub fn wrap_angle(t: Real) -> Real {
    use std::f64::consts::TAU;
    let t = if t < 0.0 { t + TAU } else { t };
    if t >= TAU { t - TAU } else { t }
}

/// Wraps a coordinate into `[0, l)` on a periodic axis; identity when `l` is infinite.
#[inline]
pub fn wrap(x: Real, l: Real) -> Real {
    if l.is_finite() {
        let w = x - l * (x / l).floor();
        // `x = -tiny` rounds to `l`; keep the half-open interval.
        if w >= l { 0.0 } else { w }
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn brief_numbers_stay_short() {
        assert_eq!(Brief(2.5).to_string(), "2.5");
        assert_eq!(Brief(-0.0).to_string(), "0");
        assert_eq!(Brief(1e-6).to_string(), "0.000001");
        assert_eq!(Brief(5e-324).to_string(), "5e-324");
        assert_eq!(Brief(1.7976931348623157e308).to_string(), "1.7976931348623157e308");
        assert_eq!(Brief(1.3351174529655101e-216).to_string(), "1.3351174529655101e-216");
    }

    use super::*;

    #[test]
    fn min_image_is_the_nearest_periodic_difference() {
        assert_eq!(min_image(0.7, 1.0), 0.7 - 1.0);
        assert_eq!(min_image(-0.7, 1.0), -0.7 + 1.0);
        assert_eq!(min_image(0.3, 1.0), 0.3);
        assert_eq!(min_image(2.6, 1.0), 2.6 - 3.0);
        assert_eq!(min_image(5.0, Real::INFINITY), 5.0);
        assert_eq!(wrap(-0.25, 1.0), 0.75);
        assert_eq!(wrap(1.25, 1.0), 0.25);
        assert_eq!(wrap(-1e-18, 1.0), 0.0);
        for x in [-2.5, -2.0, -0.1, 0.0, 0.1, 3.0, 3.7, 1e10 + 0.5] {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
        use std::f64::consts::TAU;
        for t in [-TAU + 0.1, -0.5, 0.0, 1.0, TAU, TAU + 1.0, 1.5 * TAU] {
            assert_eq!(wrap_angle(t), t.rem_euclid(TAU), "{t}");
        }
    }
}
