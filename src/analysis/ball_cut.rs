//! The exact volume of a ball cut by two perpendicular sets of planes: the part with
//! `x_lo <= x <= x_hi` and `z <= z_top`. The x profile uses it for the spheres that cross the
//! top of the layer `z = H`, so its bins hold exactly the material below `H`.
//!
//! Derivation, for the unit ball and `b >= 0`: the part above `z = b` has, at abscissa `x`, the
//! circular segment of the disc of radius `rho = sqrt(1 - x^2)` above height `b`, of area
//! `S(x) = rho^2 acos(b / rho) - b sqrt(c^2 - x^2)` with `c^2 = 1 - b^2` (`|x| <= c`). An
//! antiderivative, by parts and `x = c sin theta`, is
//!
//! ```text
//! F(x) = (x - x^3/3) acos(b / rho) + b/3 (I2 - 2 I0) + 2/3 atan(b x / sqrt(c^2 - x^2))
//!        - b/2 (x sqrt(c^2 - x^2) + c^2 asin(x / c))
//! I0 = asin(x / c),  I2 = c^2/2 asin(x / c) - x/2 sqrt(c^2 - x^2)
//! ```
//!
//! odd in `x`, with `F(c) = pi/3 (1 - b - b c^2 / 2)`, so that `2 F(c)` is the cap
//! `pi (2 - 3b + b^3) / 3`. The case `b < 0` follows by mirroring `z`.

use super::slab_volume::{ball_volume, sphere_slab_volume};
use crate::math::portable;
use std::f64::consts::PI;

/// `F(x)` above (unit ball, cap above `z = b`, `0 <= b < 1`), clamped to `|x| <= c`.
fn segment_antiderivative(x: f64, b: f64) -> f64 {
    let c2 = 1.0 - b * b;
    let c = c2.sqrt();
    let f_c = PI / 3.0 * (1.0 - b - b * c2 / 2.0);
    if x >= c {
        return f_c;
    }
    if x <= -c {
        return -f_c;
    }
    let rho = (1.0 - x * x).sqrt();
    let w = (c2 - x * x).sqrt();
    let asin = portable::atan2(x, w); // asin(x / c), stable near |x| = c
    let i0 = asin;
    let i2 = c2 / 2.0 * asin - x / 2.0 * w;
    (x - x * x * x / 3.0) * portable::acos(b / rho)
        + b / 3.0 * (i2 - 2.0 * i0)
        + 2.0 / 3.0 * portable::atan2(b * x, w)
        - b / 2.0 * (x * w + c2 * asin)
}

/// Unit ball: volume with `x <= a` and `z >= b`, for `0 <= b`.
fn unit_above(a: f64, b: f64) -> f64 {
    if b >= 1.0 {
        return 0.0;
    }
    segment_antiderivative(a, b) - segment_antiderivative(-1.0, b)
}

/// Unit ball: volume with `x <= a` and `z <= t`.
fn unit_below(a: f64, t: f64) -> f64 {
    if t <= 0.0 {
        unit_above(a, -t)
    } else {
        sphere_slab_volume(1.0, 0.0, -2.0, a) - unit_above(a, t)
    }
}

/// Volume of the ball of radius `r` centred at `(xc, ., zc)` with `x_lo <= x <= x_hi` and
/// `z <= z_top`. Exact up to round-off; equals [`sphere_slab_volume`] along x when the ball
/// lies wholly below `z_top`, and 0 when it lies wholly above or `x_hi <= x_lo`.
pub fn sphere_slab_below_volume(r: f64, xc: f64, zc: f64, x_lo: f64, x_hi: f64, z_top: f64) -> f64 {
    if x_hi <= x_lo || r <= 0.0 || zc - r >= z_top {
        return 0.0;
    }
    if zc + r <= z_top {
        return sphere_slab_volume(r, xc, x_lo, x_hi);
    }
    let (a, b) = ((x_lo - xc) / r, (x_hi - xc) / r);
    if a >= 1.0 || b <= -1.0 {
        return 0.0;
    }
    let t = (z_top - zc) / r;
    let v = (unit_below(b.min(1.0), t) - unit_below(a.max(-1.0), t)) * r * r * r;
    v.clamp(0.0, ball_volume(r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Midpoint-rule double integral of the chord length over `x` and `z`.
    fn numeric(r: f64, xc: f64, zc: f64, x_lo: f64, x_hi: f64, z_top: f64) -> f64 {
        let n = 2000;
        let (x0, x1) = (x_lo.max(xc - r), x_hi.min(xc + r));
        let (z0, z1) = (zc - r, z_top.min(zc + r));
        if x1 <= x0 || z1 <= z0 {
            return 0.0;
        }
        let (dx, dz) = ((x1 - x0) / n as f64, (z1 - z0) / n as f64);
        let mut v = 0.0;
        for i in 0..n {
            let x = x0 + (i as f64 + 0.5) * dx - xc;
            for j in 0..n {
                let z = z0 + (j as f64 + 0.5) * dz - zc;
                v += 2.0 * (r * r - x * x - z * z).max(0.0).sqrt() * dx * dz;
            }
        }
        v
    }

    #[test]
    fn the_antiderivative_closes_on_the_cap() {
        for &b in &[0.0, 0.1, 0.5, 0.9, 0.999] {
            let cap = PI * (2.0 - 3.0 * b + b * b * b) / 3.0;
            assert_relative_eq!(unit_above(1.0, b), cap, max_relative = 1e-12);
            // Odd in x: the half x <= 0 holds half the cap.
            assert_relative_eq!(unit_above(0.0, b), cap / 2.0, max_relative = 1e-12);
        }
    }

    #[test]
    fn limits_reduce_to_one_plane() {
        let (r, xc, zc) = (1.7, 3.0, 5.0);
        // Whole x range: the z cut alone.
        let v = sphere_slab_below_volume(r, xc, zc, -10.0, 10.0, 5.6);
        assert_relative_eq!(v, sphere_slab_volume(r, zc, 0.0, 5.6), max_relative = 1e-12);
        // Below everything: the x cut alone.
        let v = sphere_slab_below_volume(r, xc, zc, 2.5, 3.1, 9.0);
        assert_eq!(v, sphere_slab_volume(r, xc, 2.5, 3.1));
        assert_eq!(sphere_slab_below_volume(r, xc, zc, 2.5, 3.1, 3.3), 0.0);
        // Quarter ball through the centre.
        let v = sphere_slab_below_volume(r, xc, zc, xc, 10.0, zc);
        assert_relative_eq!(v, ball_volume(r) / 4.0, max_relative = 1e-12);
    }

    #[test]
    fn matches_numerical_integration() {
        let (r, xc, zc) = (1.0, 0.0, 0.0);
        for &(x_lo, x_hi, z_top) in &[
            (-0.3, 0.2, 0.4),
            (0.5, 0.9, -0.2),
            (-1.0, -0.6, 0.8),
            (0.1, 0.15, -0.7),
            (-0.9, 0.9, 0.95),
        ] {
            let exact = sphere_slab_below_volume(r, xc, zc, x_lo, x_hi, z_top);
            let num = numeric(r, xc, zc, x_lo, x_hi, z_top);
            assert_relative_eq!(exact, num, max_relative = 2e-4);
        }
    }

    #[test]
    fn slices_in_x_add_up() {
        let (r, xc, zc, z_top) = (0.8, 1.0, 2.0, 2.3);
        let n = 13;
        let total: f64 = (0..n)
            .map(|i| {
                let lo = xc - r + 2.0 * r * i as f64 / n as f64;
                let hi = xc - r + 2.0 * r * (i + 1) as f64 / n as f64;
                sphere_slab_below_volume(r, xc, zc, lo, hi, z_top)
            })
            .sum();
        assert_relative_eq!(total, sphere_slab_volume(r, zc, -9.0, z_top), max_relative = 1e-12);
    }
}
