//! Coordination numbers from the engine's per-sphere contact counts (docs/model.md 5).

use crate::packing::Sphere;
use serde::{Deserialize, Serialize};

/// Coordination statistics. A sphere's coordination is its [`crate::packing::Sphere::contacts`]:
/// sphere-sphere contacts only (floor and walls do not count).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Coordination {
    /// Mean over all spheres; 0 for an empty bed.
    pub coordination_mean: f64,
    /// Mean over the spheres whose centres lie in the bulk slab (`lo <= z <= hi`); `None`
    /// when the slab is empty or holds no centre.
    pub coordination_bulk: Option<f64>,
    /// Number of bulk spheres with `k` contacts at index `k`; its length is one more than the
    /// largest count present, empty when no centre lies in the bulk.
    pub coordination_histogram_bulk: Vec<u64>,
}

/// Coordination statistics added sphere by sphere; the bulk histogram counts the centres
/// inside `slab`.
pub(super) struct CoordinationCounts {
    n: u64,
    total: u64,
    slab: Option<[f64; 2]>,
    hist: Vec<u64>,
}

impl CoordinationCounts {
    pub fn new(slab: Option<[f64; 2]>) -> Self {
        CoordinationCounts { n: 0, total: 0, slab, hist: Vec::new() }
    }

    #[inline]
    pub fn add(&mut self, s: &Sphere) {
        self.n += 1;
        self.total += u64::from(s.contacts);
        if let Some([lo, hi]) = self.slab
            && lo <= s.center.z
            && s.center.z <= hi
        {
            let k = usize::from(s.contacts);
            if self.hist.len() <= k {
                self.hist.resize(k + 1, 0);
            }
            self.hist[k] += 1;
        }
    }

    pub fn finish(self) -> Coordination {
        let bulk_n: u64 = self.hist.iter().sum();
        let bulk_sum: u64 = self.hist.iter().enumerate().map(|(k, c)| k as u64 * c).sum();
        Coordination {
            coordination_mean: if self.n == 0 { 0.0 } else { self.total as f64 / self.n as f64 },
            coordination_bulk: (bulk_n > 0).then(|| bulk_sum as f64 / bulk_n as f64),
            coordination_histogram_bulk: self.hist,
        }
    }
}
