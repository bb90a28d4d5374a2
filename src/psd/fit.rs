//! Fitting a truncated lognormal to a certificate's `d10`, `d50`, `d90`.
//!
//! The fit is least squares in `ln d` on the three quantiles of the *truncated*
//! distribution on the stated basis: it minimises
//! `sum over p in {0.1, 0.5, 0.9} of (ln q_p(mu, sigma) - ln d_p)^2`, where
//! `q_p = exp(mu + sigma Phi^-1(Phi(a) + p (Phi(b) - Phi(a))))`,
//! `a = (ln min - mu) / sigma`, `b = (ln max - mu) / sigma`.
//! Three equations, two unknowns: the residual is zero only when the data are log-symmetric
//! about the median after truncation, and `PercentileFit::residual_ln` reports its RMS.
//!
//! A bound that is not given is set from a first fit in which the bounds sit at
//! `median * exp(+-DEFAULT_BOUND_SIGMAS sigma)` of the fit itself; that fit is linear in
//! `(mu, sigma)` and solved in closed form. With both bounds fixed the fit is solved by
//! Levenberg-Marquardt in `(mu, ln sigma)` (central-difference Jacobian, at most 200 steps),
//! started from the first fit; every operation is deterministic.

use super::normal::{phi, phi_inv};
use crate::math::portable;

/// Probabilities of the three certificate percentiles.
const P: [f64; 3] = [0.1, 0.5, 0.9];
/// Default truncation of a lognormal whose bounds are not given, in `sigma` of `ln d` on
/// the stated basis (it removes `6.3e-5` of the distribution, shared by the two tails).
pub const DEFAULT_BOUND_SIGMAS: f64 = 4.0;

/// The result of a percentile fit, on the stated basis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PercentileFit {
    /// Median of the untruncated lognormal, micrometres.
    pub median_um: f64,
    /// Standard deviation of `ln d` of the untruncated lognormal.
    pub sigma: f64,
    /// Truncation bounds used, micrometres (given or defaulted).
    pub min_um: f64,
    /// Upper truncation bound, micrometres.
    pub max_um: f64,
    /// RMS over the three percentiles of `ln q_p - ln d_p`: about the relative misfit.
    pub residual_ln: f64,
}

/// `ln q_p` of a lognormal `(mu, sigma)` truncated to `[ln_lo, ln_hi]`.
pub fn truncated_ln_quantile(mu: f64, sigma: f64, ln_lo: f64, ln_hi: f64, p: f64) -> f64 {
    let fa = phi((ln_lo - mu) / sigma);
    let fb = phi((ln_hi - mu) / sigma);
    mu + sigma * phi_inv(fa + p * (fb - fa))
}

fn residuals(mu: f64, sigma: f64, ln_lo: f64, ln_hi: f64, y: &[f64; 3]) -> [f64; 3] {
    let mut r = [0.0; 3];
    for k in 0..3 {
        r[k] = truncated_ln_quantile(mu, sigma, ln_lo, ln_hi, P[k]) - y[k];
    }
    r
}

fn sum_sq(r: &[f64; 3]) -> f64 {
    r.iter().map(|x| x * x).sum()
}

/// Fits `(median, sigma)`; `None` if the fit does not produce finite positive values.
/// Expects `0 < d10 < d50 < d90` and, when given, `min < d10`, `max > d90`.
pub fn fit_percentiles(
    d: [f64; 3],
    min_um: Option<f64>,
    max_um: Option<f64>,
) -> Option<PercentileFit> {
    let y = [portable::ln(d[0]), portable::ln(d[1]), portable::ln(d[2])];
    // Closed form with the bounds at +-k sigma: the standardised truncated quantiles are
    // fixed numbers, symmetric about 0, so least squares gives mu = mean(y) and
    // sigma = (y90 - y10) / (2 z90).
    let k = DEFAULT_BOUND_SIGMAS;
    let z90 = truncated_ln_quantile(0.0, 1.0, -k, k, P[2]);
    let mut mu = (y[0] + y[1] + y[2]) / 3.0;
    let mut sigma = (y[2] - y[0]) / (2.0 * z90);
    let ln_lo = min_um.map_or(mu - k * sigma, portable::ln);
    let ln_hi = max_um.map_or(mu + k * sigma, portable::ln);
    if min_um.is_some() || max_um.is_some() {
        (mu, sigma) = levenberg_marquardt(mu, sigma, ln_lo, ln_hi, &y);
    }
    let r = residuals(mu, sigma, ln_lo, ln_hi, &y);
    let fit = PercentileFit {
        median_um: portable::exp(mu),
        sigma,
        min_um: portable::exp(ln_lo),
        max_um: portable::exp(ln_hi),
        residual_ln: (sum_sq(&r) / 3.0).sqrt(),
    };
    let ok = fit.median_um > 0.0
        && fit.median_um.is_finite()
        && fit.sigma > 0.0
        && fit.sigma.is_finite()
        && fit.residual_ln.is_finite();
    ok.then_some(fit)
}

/// Minimises the squared residuals over `(mu, ln sigma)` with the bounds fixed.
fn levenberg_marquardt(mu0: f64, sigma0: f64, ln_lo: f64, ln_hi: f64, y: &[f64; 3]) -> (f64, f64) {
    const STEP: f64 = 1e-7;
    let (mut mu, mut ls) = (mu0, portable::ln(sigma0));
    let mut r = residuals(mu, sigma0, ln_lo, ln_hi, y);
    let mut s = sum_sq(&r);
    let mut lambda = 1e-3;
    for _ in 0..200 {
        if s.is_nan() || s <= 1e-30 {
            break;
        }
        // Jacobian columns by central differences.
        let rm = |m: f64, l: f64| residuals(m, portable::exp(l), ln_lo, ln_hi, y);
        let (a, b) = (rm(mu + STEP, ls), rm(mu - STEP, ls));
        let (c, e) = (rm(mu, ls + STEP), rm(mu, ls - STEP));
        let mut j = [[0.0; 2]; 3];
        for k in 0..3 {
            j[k] = [(a[k] - b[k]) / (2.0 * STEP), (c[k] - e[k]) / (2.0 * STEP)];
        }
        let (mut h00, mut h01, mut h11, mut g0, mut g1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..3 {
            h00 += j[k][0] * j[k][0];
            h01 += j[k][0] * j[k][1];
            h11 += j[k][1] * j[k][1];
            g0 += j[k][0] * r[k];
            g1 += j[k][1] * r[k];
        }
        let mut improved = false;
        while lambda < 1e12 {
            let (a00, a11) = (h00 * (1.0 + lambda), h11 * (1.0 + lambda));
            let det2 = a00 * a11 - h01 * h01;
            if det2.is_nan() || det2 <= 0.0 {
                lambda *= 10.0;
                continue;
            }
            let dm = -(a11 * g0 - h01 * g1) / det2;
            let dl = -(a00 * g1 - h01 * g0) / det2;
            let (m1, l1) = (mu + dm, ls + dl);
            let r1 = rm(m1, l1);
            let s1 = sum_sq(&r1);
            if s1.is_finite() && s1 < s {
                let small = dm.abs() < 1e-15 * (1.0 + mu.abs()) && dl.abs() < 1e-15;
                (mu, ls, r, s) = (m1, l1, r1, s1);
                lambda = (lambda / 10.0).max(1e-12);
                improved = !small;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (mu, portable::exp(ls))
}
