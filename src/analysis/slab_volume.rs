//! The exact volume of a ball between two parallel planes, from spherical caps.
//!
//! Every porosity the analysis reports (bulk, apparent, the z and x profiles) is built from
//! this one kernel, so the figures are exact up to round-off rather than centre counts.

use crate::math::Real;
use std::f64::consts::PI;

/// Volume of a spherical cap of height `h` (`0 <= h <= 2r`) cut from a ball of radius `r`:
/// `pi h^2 (3r - h) / 3`.
#[inline]
pub fn cap_volume(r: Real, h: Real) -> Real {
    PI * h * h * (3.0 * r - h) / 3.0
}

/// Volume of a ball of radius `r`, `4/3 pi r^3`.
#[inline]
pub fn ball_volume(r: Real) -> Real {
    4.0 / 3.0 * PI * r * r * r
}

/// Volume of the ball of radius `r` centred at coordinate `c` lying between the planes
/// `lo <= t <= hi` (any axis; the analysis uses it along z and along x).
///
/// Invariants: `0 <= result <= 4/3 pi r^3`; a ball wholly inside gives exactly `4/3 pi r^3`, one
/// wholly outside (or touching from outside) exactly 0; `lo >= hi` gives 0. Mirror symmetric:
/// `sphere_slab_volume(r, c, lo, hi) == sphere_slab_volume(r, -c, -hi, -lo)` up to round-off.
pub fn sphere_slab_volume(r: Real, c: Real, lo: Real, hi: Real) -> Real {
    if hi <= lo || r <= 0.0 {
        return 0.0;
    }
    let a = lo - c;
    let b = hi - c;
    if a >= r || b <= -r {
        return 0.0;
    }
    if a <= -r && b >= r {
        return ball_volume(r);
    }
    // Clamp the planes to the ball, then evaluate only caps that lie outside the slab or are
    // the slab's own small pieces: a thin sliver near either pole or the equator is never a
    // difference of two nearly equal ball-sized numbers.
    let a = a.max(-r);
    let b = b.min(r);
    let v = if a >= 0.0 {
        // Both planes in the upper hemisphere: cap above `a` minus cap above `b`.
        cap_volume(r, r - a) - cap_volume(r, r - b)
    } else if b <= 0.0 {
        // Both in the lower hemisphere: cap below `b` minus cap below `a`.
        cap_volume(r, r + b) - cap_volume(r, r + a)
    } else {
        // The slab holds the equator: the ball minus the two caps outside it.
        ball_volume(r) - cap_volume(r, r + a) - cap_volume(r, r - b)
    };
    v.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Midpoint-rule integral of the disc area `pi (r^2 - (t - c)^2)` over `[lo, hi]`.
    fn integrate(r: f64, c: f64, lo: f64, hi: f64, n: usize) -> f64 {
        let dt = (hi - lo) / n as f64;
        (0..n)
            .map(|i| {
                let t = lo + (i as f64 + 0.5) * dt - c;
                PI * (r * r - t * t).max(0.0) * dt
            })
            .sum()
    }

    #[test]
    fn a_ball_wholly_inside_is_whole() {
        assert_eq!(sphere_slab_volume(1.5, 3.0, 1.5, 4.5), ball_volume(1.5));
        assert_eq!(sphere_slab_volume(1.5, 3.0, -10.0, 10.0), ball_volume(1.5));
        assert_relative_eq!(ball_volume(2.0), 32.0 / 3.0 * PI, max_relative = 1e-15);
    }

    #[test]
    fn a_ball_wholly_outside_or_touching_is_empty() {
        assert_eq!(sphere_slab_volume(1.0, 0.0, 1.0, 2.0), 0.0);
        assert_eq!(sphere_slab_volume(1.0, 0.0, -3.0, -1.0), 0.0);
        assert_eq!(sphere_slab_volume(1.0, 0.0, 0.5, 0.5), 0.0);
        assert_eq!(sphere_slab_volume(1.0, 0.0, 0.6, 0.5), 0.0);
    }

    #[test]
    fn half_a_ball_is_half() {
        let r = 0.7;
        assert_relative_eq!(
            sphere_slab_volume(r, 2.0, 2.0, 9.0),
            ball_volume(r) / 2.0,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            sphere_slab_volume(r, 2.0, -9.0, 2.0),
            ball_volume(r) / 2.0,
            max_relative = 1e-15
        );
    }

    #[test]
    fn one_cut_equals_the_cap_formula() {
        // Ball r = 2 at z = 5, slab [6, 100]: a cap of height 1.
        let v = sphere_slab_volume(2.0, 5.0, 6.0, 100.0);
        assert_relative_eq!(v, PI * 1.0 * (6.0 - 1.0) / 3.0, max_relative = 1e-14);
        // And from below: slab [0, 3.5], a cap of height 0.5.
        let v = sphere_slab_volume(2.0, 5.0, 0.0, 3.5);
        assert_relative_eq!(v, PI * 0.25 * (6.0 - 0.5) / 3.0, max_relative = 1e-14);
    }

    #[test]
    fn thin_slabs_match_numerical_integration() {
        let r = 1.3;
        for &(lo, hi) in &[(0.1, 0.13), (-1.29, -1.2), (1.25, 1.3), (-0.02, 0.03), (0.5, 0.9)] {
            let exact = sphere_slab_volume(r, 0.0, lo, hi);
            let numeric = integrate(r, 0.0, lo, hi, 20_000);
            assert_relative_eq!(exact, numeric, max_relative = 1e-8);
        }
    }

    #[test]
    fn mirror_symmetric_and_additive() {
        let (r, c) = (0.9, 4.2);
        for &(lo, hi) in &[(3.5, 3.9), (4.0, 4.6), (3.0, 4.3), (4.9, 6.0), (3.31, 3.32)] {
            let v = sphere_slab_volume(r, c, lo, hi);
            let m = sphere_slab_volume(r, -c, -hi, -lo);
            assert_relative_eq!(v, m, max_relative = 1e-13);
        }
        // Slices add up to the ball.
        let n = 37;
        let total: f64 = (0..n)
            .map(|i| {
                let lo = c - r + 2.0 * r * i as f64 / n as f64;
                let hi = c - r + 2.0 * r * (i + 1) as f64 / n as f64;
                sphere_slab_volume(r, c, lo, hi)
            })
            .sum();
        assert_relative_eq!(total, ball_volume(r), max_relative = 1e-13);
    }
}
