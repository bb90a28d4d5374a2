//! Diameter statistics of a bed.

use crate::packing::Packing;
use serde::{Deserialize, Serialize};

/// Diameter statistics, micrometres; every figure is 0 for an empty bed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sizes {
    /// Largest and smallest diameter (reported as `d_max_um`, `d_min_um` on [`super::Analysis`]).
    #[serde(skip)]
    pub d_max: f64,
    /// Smallest diameter, micrometres (not serialised).
    #[serde(skip)]
    pub d_min: f64,
    /// Number-weighted mean diameter `sum d / N` (`D[1,0]`).
    pub d_mean_number_um: f64,
    /// Volume-weighted mean diameter `sum d^4 / sum d^3` (De Brouckere, `D[4,3]`).
    pub d_mean_volume_um: f64,
}

/// The sums [`Sizes`] is made of, added sphere by sphere.
#[derive(Clone, Copy, Debug)]
pub(super) struct SizeSums {
    n: usize,
    d_max: f64,
    d_min: f64,
    s1: f64,
    s3: f64,
    s4: f64,
}

impl Default for SizeSums {
    fn default() -> Self {
        SizeSums { n: 0, d_max: 0.0, d_min: f64::INFINITY, s1: 0.0, s3: 0.0, s4: 0.0 }
    }
}

impl SizeSums {
    #[inline]
    pub fn add(&mut self, radius: f64) {
        let d = 2.0 * radius;
        self.n += 1;
        self.d_max = self.d_max.max(d);
        self.d_min = self.d_min.min(d);
        let d3 = d * d * d;
        self.s1 += d;
        self.s3 += d3;
        self.s4 += d3 * d;
    }

    pub fn finish(self) -> Sizes {
        if self.n == 0 {
            return Sizes::default();
        }
        Sizes {
            d_max: self.d_max,
            d_min: self.d_min,
            d_mean_number_um: self.s1 / self.n as f64,
            d_mean_volume_um: self.s4 / self.s3,
        }
    }
}

impl Sizes {
    /// One pass over the spheres.
    pub fn of(p: &Packing) -> Self {
        let mut sums = SizeSums::default();
        for s in &p.spheres {
            sums.add(s.radius);
        }
        sums.finish()
    }
}
