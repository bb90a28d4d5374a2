//! Diameter statistics of a bed.

use crate::packing::Packing;
use serde::{Deserialize, Serialize};

/// Diameter statistics, micrometres; every figure is 0 for an empty bed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sizes {
    /// Largest and smallest diameter (reported as `d_max_um`, `d_min_um` on [`super::Analysis`]).
    #[serde(skip)]
    pub d_max: f64,
    #[serde(skip)]
    pub d_min: f64,
    /// Number-weighted mean diameter `sum d / N` (`D[1,0]`).
    pub d_mean_number_um: f64,
    /// Volume-weighted mean diameter `sum d^4 / sum d^3` (De Brouckere, `D[4,3]`).
    pub d_mean_volume_um: f64,
}

impl Sizes {
    /// One pass over the spheres.
    pub fn of(p: &Packing) -> Self {
        if p.spheres.is_empty() {
            return Sizes::default();
        }
        let (mut d_max, mut d_min) = (0.0f64, f64::INFINITY);
        let (mut s1, mut s3, mut s4) = (0.0, 0.0, 0.0);
        for s in &p.spheres {
            let d = 2.0 * s.radius;
            d_max = d_max.max(d);
            d_min = d_min.min(d);
            let d3 = d * d * d;
            s1 += d;
            s3 += d3;
            s4 += d3 * d;
        }
        Sizes {
            d_max,
            d_min,
            d_mean_number_um: s1 / p.spheres.len() as f64,
            d_mean_volume_um: s4 / s3,
        }
    }
}
