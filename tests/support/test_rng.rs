//! The tests' own seeded generator: scattered drop points, fuzzed jobs and any other choice a
//! test makes at random, from a seed the test names, the same on every machine.
//!
//! PCG-64 (`rand_pcg::Pcg64`) seeded with `seed_from_u64`, like the engine's drop generator
//! (`powderbed::rng`) but a separate value: a test's choices never consume the engine's
//! draws. A leaf shared by both test binaries (`tests/api.rs` through `support`,
//! `tests/it` through a `#[path]` include in its `support.rs`), so it imports nothing of them.

use rand_core::{Rng, SeedableRng};

/// A seeded stream of test choices.
#[derive(Clone, Debug)]
pub struct TestRng(rand_pcg::Pcg64);

impl TestRng {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(rand_pcg::Pcg64::seed_from_u64(seed))
    }

    /// The next 64 random bits.
    pub fn bits(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// A uniform draw in `[0, 1)`: the top 53 bits of one output times `2^-53` (exact).
    pub fn unit(&mut self) -> f64 {
        (self.bits() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform draw in `[lo, hi)` (`lo` itself when `lo == hi`).
    pub fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// An index below `n` (`n > 0`); the modulo's bias (below `n / 2^64`) does not matter
    /// to a test's choices.
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0, "a choice among nothing");
        (self.bits() % n as u64) as usize
    }

    /// One element of `xs` (not empty).
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}
