//! The shape of each continuous kind: its density on the stated basis, converted to the
//! number density that sampling needs (`q0(d) ~ q3(d) / d^3`, docs/model.md 2), and the part
//! of the stated bounds where that density holds any representable mass.

use crate::math::portable;
use serde::{Deserialize, Serialize};

/// What a distribution's fractions, densities and percentiles count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Basis {
    /// Fractions of the total sphere volume (or mass: one density): what sieving and laser
    /// diffraction report. The default.
    #[default]
    Volume,
    /// Fractions of the number of spheres.
    Number,
}

/// Tails are cut where they are this many standard deviations (of `d` for the normal,
/// of `ln d` for the lognormal) from the centre of both the number and the volume
/// distribution: the mass beyond is below `1e-30`, far under the `2^-53` resolution of
/// the uniform draw, so no draw could ever reach it.
pub const TAIL_SIGMAS: f64 = 12.0;

/// A continuous distribution on `[lo, hi]`, before tabulation. Parameters are in
/// micrometres (`mu` is `ln` of micrometres).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Shape {
    /// Density constant in `d` on the basis.
    Uniform { lo: f64, hi: f64 },
    /// Normal in `d` on the basis, truncated to `[lo, hi]`.
    Normal { mean: f64, std: f64, lo: f64, hi: f64 },
    /// Normal in `ln d` on the basis (`mu = ln median`), truncated to `[lo, hi]`.
    LogNormal { mu: f64, sigma: f64, lo: f64, hi: f64 },
    /// Piecewise constant in `d` on the basis: `bins[k] = (lo, hi, density)`, sorted,
    /// disjoint (gaps have zero density).
    Bins { bins: Vec<(f64, f64, f64)> },
}

impl Shape {
    /// The smooth pieces, in increasing order: `(lo, hi)` of each; the density is continuous
    /// inside a piece and may jump between pieces.
    pub fn pieces(&self) -> Vec<(f64, f64)> {
        match self {
            Shape::Bins { bins } => bins.iter().map(|&(a, b, _)| (a, b)).collect(),
            _ => {
                let (lo, hi) = self.support();
                vec![(lo, hi)]
            }
        }
    }

    /// The interval that holds all the representable mass: the stated bounds, cut to
    /// `TAIL_SIGMAS` around the number and volume distributions (a bound that the cut moves
    /// is therefore never reached by a draw). May be empty (`lo >= hi`) when the stated
    /// bounds lie entirely in a negligible tail.
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Shape::Uniform { lo, hi } => (lo, hi),
            Shape::Normal { mean, std, lo, hi } => {
                (lo.max(mean - TAIL_SIGMAS * std), hi.min(mean + TAIL_SIGMAS * std))
            }
            Shape::LogNormal { mu, sigma, lo, hi } => {
                // Number and volume medians differ by exp(3 sigma^2) (Hatch-Choate); `mu` is
                // one of them, cut generously around both.
                let shift = 3.0 * sigma * sigma;
                let low = portable::exp(mu - shift - TAIL_SIGMAS * sigma);
                let high = portable::exp(mu + shift + TAIL_SIGMAS * sigma);
                (lo.max(low), hi.min(high))
            }
            Shape::Bins { ref bins } => (bins[0].0, bins[bins.len() - 1].1),
        }
    }

    /// Unnormalised density on the stated basis at `d` inside piece `piece`.
    pub fn basis_density(&self, piece: usize, d: f64) -> f64 {
        match *self {
            Shape::Uniform { .. } => 1.0,
            // Scaled by the density's largest value inside the bounds (at `z0`), so bounds
            // far out in a tail do not underflow; a constant factor changes nothing else.
            Shape::Normal { mean, std, lo, hi } => {
                let z = (d - mean) / std;
                let z0 = (mean.clamp(lo, hi) - mean) / std;
                portable::exp(-0.5 * (z - z0) * (z + z0))
            }
            Shape::LogNormal { mu, sigma, lo, hi } => {
                let z = (portable::ln(d) - mu) / sigma;
                let z0 = (mu.clamp(portable::ln(lo), portable::ln(hi)) - mu) / sigma;
                portable::exp(-0.5 * (z - z0) * (z + z0)) / d
            }
            Shape::Bins { ref bins } => bins[piece].2,
        }
    }

    /// Unnormalised number density `q0` at `d` inside piece `piece`.
    pub fn number_density(&self, basis: Basis, piece: usize, d: f64) -> f64 {
        let q = self.basis_density(piece, d);
        match basis {
            Basis::Number => q,
            Basis::Volume => q / (d * d * d),
        }
    }
}
