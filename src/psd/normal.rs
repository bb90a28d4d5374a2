//! The standard normal CDF `Phi` and its inverse, built on `libm` through `crate::math::portable`
//! so that every machine gets the same bits (the percentile fit and the tests use them).

use crate::math::portable;

const SQRT_2: f64 = std::f64::consts::SQRT_2;
/// `sqrt(2 pi)`.
const SQRT_2PI: f64 = 2.506_628_274_631_000_5;

/// `Phi(z) = P(Z <= z)` for a standard normal `Z`; accurate in both tails (via `erfc`).
pub fn phi(z: f64) -> f64 {
    0.5 * portable::erfc(-z / SQRT_2)
}

/// `Phi^-1(p)` for `p` in `(0, 1)`: Acklam's rational approximation (relative error
/// `1.2e-9`) polished by two Halley steps on `erfc`, which brings it to a few ulps.
/// Returns `-inf` for `p <= 0`, `+inf` for `p >= 1`, NaN for NaN.
pub fn phi_inv(p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    // The upper half by symmetry, so the tail formula only ever sees the small probability.
    if p > 0.5 {
        return -phi_inv_lower(1.0 - p);
    }
    phi_inv_lower(p)
}

/// `Phi^-1(p)` for `p` in `(0, 0.5]`.
fn phi_inv_lower(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let mut x = if p < 0.02425 {
        let q = (-2.0 * portable::ln(p)).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    for _ in 0..2 {
        let e = phi(x) - p;
        let u = e * SQRT_2PI * portable::exp(0.5 * x * x);
        x -= u / (1.0 + 0.5 * x * u);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_and_round_trip() {
        assert!((phi(0.0) - 0.5).abs() < 1e-16);
        assert!((phi(1.0) - 0.841_344_746_068_542_9).abs() < 1e-15);
        assert!((phi_inv(0.9) - 1.281_551_565_544_600_4).abs() < 1e-14);
        assert!((phi_inv(0.1) + 1.281_551_565_544_600_4).abs() < 1e-14);
        assert!((phi_inv(0.975) - 1.959_963_984_540_054).abs() < 1e-14);
        for &p in &[1e-300, 1e-20, 1e-9, 0.001, 0.02, 0.3, 0.5, 0.7, 0.99, 1.0 - 1e-12] {
            let z = phi_inv(p);
            let back = if p < 0.5 { phi(z) / p } else { phi(-z) / (1.0 - p) };
            assert!((back - 1.0).abs() < 1e-9, "p = {p}: z = {z}, ratio {back}");
        }
        assert_eq!(phi_inv(0.0), f64::NEG_INFINITY);
        assert_eq!(phi_inv(1.0), f64::INFINITY);
    }
}
