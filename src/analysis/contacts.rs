//! Coordination numbers from the engine's per-sphere contact counts (docs/model.md 5).

use crate::packing::Packing;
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

pub(super) fn coordination(p: &Packing, slab: Option<[f64; 2]>) -> Coordination {
    let n = p.spheres.len();
    let total: u64 = p.spheres.iter().map(|s| u64::from(s.contacts)).sum();
    let mut hist: Vec<u64> = Vec::new();
    if let Some([lo, hi]) = slab {
        for s in p.spheres.iter().filter(|s| lo <= s.center.z && s.center.z <= hi) {
            let k = usize::from(s.contacts);
            if hist.len() <= k {
                hist.resize(k + 1, 0);
            }
            hist[k] += 1;
        }
    }
    let bulk_n: u64 = hist.iter().sum();
    let bulk_sum: u64 = hist.iter().enumerate().map(|(k, c)| k as u64 * c).sum();
    Coordination {
        coordination_mean: if n == 0 { 0.0 } else { total as f64 / n as f64 },
        coordination_bulk: (bulk_n > 0).then(|| bulk_sum as f64 / bulk_n as f64),
        coordination_histogram_bulk: hist,
    }
}
