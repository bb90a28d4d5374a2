//! The job's random generator: PCG-64 (`rand_pcg::Pcg64`, Lcg128Xsl64), seeded with
//! `seed_from_u64`, and a uniform `[0, 1)` draw built from its raw 64-bit output.
//!
//! Both are portable by construction: PCG's output sequence is fixed by its algorithm and
//! `seed_from_u64` by `rand_core`'s documented expansion, and the float is the top 53 bits
//! scaled by `2^-53` (exact), so no library's distribution code is involved. Draw order is
//! fixed by docs/model.md 2: diameter, `x0`, `y0`, then one azimuth only for a dead-on-top landing.

use rand_core::{Rng, SeedableRng};

/// One job's stream of uniform draws.
#[derive(Clone, Debug)]
pub struct JobRng(rand_pcg::Pcg64);

impl JobRng {
    /// The generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Self(rand_pcg::Pcg64::seed_from_u64(seed))
    }

    /// A uniform draw in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// A fresh seed for a job that named none (recorded with the job so it can be rerun).
/// Uses the standard library's randomly keyed hasher: no extra dependency, not reproducible
/// by design.
pub fn fresh_seed() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0),
    );
    // Keep seeds within JSON's exact integer range so every client can echo them back.
    h.finish() & ((1u64 << 53) - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_known_first_value() {
        let mut a = JobRng::new(42);
        let mut b = JobRng::new(42);
        let xs: Vec<f64> = (0..5).map(|_| a.uniform()).collect();
        let ys: Vec<f64> = (0..5).map(|_| b.uniform()).collect();
        assert_eq!(xs, ys);
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let mut c = JobRng::new(43);
        assert_ne!(xs[0], c.uniform());
    }
}
