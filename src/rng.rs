//! The job's two kinds of random draws (docs/model.md 2, contract v3).
//!
//! - [`DropRng`], the **drop generator**: PCG-64 (`rand_pcg::Pcg64`, Lcg128Xsl64) seeded with
//!   `seed_from_u64(seed)`. It yields exactly three uniform draws per drop, in drop order:
//!   diameter, `x0`, `y0`. Nothing else draws from it, so the list of drops is a function of
//!   the job and its seed alone.
//! - [`TieBreakRng`], the **tie-break draws** of one drop (the azimuth of a dead-on-top
//!   landing, the side of a balance on top of two supports): PCG-64 seeded with
//!   `seed_from_u64(tie_break_key(seed, drop_index))`, where the key is a SplitMix64 mix of
//!   both (see [`tie_break_key`]). A sphere's path therefore depends only on its own drop and
//!   the spheres placed before it, whatever happened to earlier drops' tie-breaks.
//!
//! Both are portable by construction: PCG's output sequence is fixed by its algorithm,
//! `seed_from_u64` by `rand_core`'s documented expansion and the key by wrapping 64-bit
//! integer arithmetic; a uniform draw is the top 53 bits of one 64-bit output times `2^-53`
//! (exact), so no library's distribution code is involved. The tests pin the first outputs.

use rand_core::{Rng, SeedableRng};

/// The top 53 bits of a 64-bit output as a uniform draw in `[0, 1)` (exact).
#[inline]
fn unit_from_bits(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The drop generator of one job: three draws per drop (diameter, `x0`, `y0`).
#[derive(Clone, Debug)]
pub struct DropRng(rand_pcg::Pcg64);

impl DropRng {
    /// The drop generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Self(rand_pcg::Pcg64::seed_from_u64(seed))
    }

    /// A uniform draw in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        unit_from_bits(self.0.next_u64())
    }
}

/// XORed into the seed before mixing, so that the tie-break key of a drop is never the job's
/// seed itself (whose PCG-64 stream is the drop generator's). The ASCII bytes of `"tiebreak"`.
const TIE_BREAK_SALT: u64 = 0x7469_6562_7265_616b;

/// XORed into a drop's key for the draws of its releases (docs/model.md 7.2): the ASCII
/// bytes of `"released"`.
const RELEASE_SALT: u64 = 0x7265_6c65_6173_6564;

/// The SplitMix64 finaliser (Steele, Lea and Flood 2014): a bijection of `u64` whose output
/// bits each depend on every input bit.
#[inline]
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The 64-bit key of drop `drop_index` (0 for the first drop) of the job seeded `seed`:
/// `splitmix64(splitmix64(seed ^ TIE_BREAK_SALT) + drop_index)` (wrapping addition).
/// For one seed, distinct drops get distinct keys (both steps are bijections).
pub fn tie_break_key(seed: u64, drop_index: u64) -> u64 {
    splitmix64(splitmix64(seed ^ TIE_BREAK_SALT).wrapping_add(drop_index))
}

/// The tie-break draws of one drop. The generator is built on the first draw only: most
/// drops never need one.
#[derive(Clone, Debug)]
pub struct TieBreakRng {
    key: u64,
    generator: Option<rand_pcg::Pcg64>,
    /// Draws taken so far.
    draws: u32,
}

impl TieBreakRng {
    /// The tie-break draws of drop `drop_index` of the job seeded `seed`.
    pub fn new(seed: u64, drop_index: u64) -> Self {
        Self { key: tie_break_key(seed, drop_index), generator: None, draws: 0 }
    }

    /// The tie-break draws of release `release` (1 for the first) of drop `drop_index` of
    /// the job seeded `seed` (docs/model.md 7.2): keyed by all three, so that a release
    /// draws neither what its drop drew nor what another release did.
    pub fn for_release(seed: u64, drop_index: u64, release: u32) -> Self {
        let key = splitmix64(tie_break_key(seed, drop_index) ^ RELEASE_SALT)
            .wrapping_add(u64::from(release));
        Self { key: splitmix64(key), generator: None, draws: 0 }
    }

    /// A uniform draw in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        let key = self.key;
        let g = self.generator.get_or_insert_with(|| rand_pcg::Pcg64::seed_from_u64(key));
        self.draws += 1;
        unit_from_bits(g.next_u64())
    }

    /// How many draws this drop took (0 for almost every drop).
    pub fn draws(&self) -> u32 {
        self.draws
    }
}

/// A fresh seed for a job that named none (recorded with the job so it can be rerun).
/// Uses the standard library's randomly keyed hasher: no extra dependency, not reproducible
/// by design.
#[cfg(feature = "cli")]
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
        let mut a = DropRng::new(42);
        let mut b = DropRng::new(42);
        let xs: Vec<f64> = (0..5).map(|_| a.uniform()).collect();
        let ys: Vec<f64> = (0..5).map(|_| b.uniform()).collect();
        assert_eq!(xs, ys);
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let mut c = DropRng::new(43);
        assert_ne!(xs[0], c.uniform());
    }

    #[test]
    fn splitmix64_matches_the_reference_output() {
        // The first outputs of the reference SplitMix64 generator seeded with 0 are
        // splitmix64(0), splitmix64(gamma), ...: 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4.
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(0x9e37_79b9_7f4a_7c15), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn tie_breaks_are_keyed_by_seed_and_drop_and_never_by_history() {
        // Same key, same draws, however many draws other drops took.
        let mut a = TieBreakRng::new(7, 1234);
        let mut b = TieBreakRng::new(7, 1234);
        let mut other = TieBreakRng::new(7, 1233);
        for _ in 0..10 {
            other.uniform();
        }
        let xs: Vec<f64> = (0..3).map(|_| a.uniform()).collect();
        let ys: Vec<f64> = (0..3).map(|_| b.uniform()).collect();
        assert_eq!(xs, ys);
        assert_eq!(a.draws(), 3);
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        // Neighbouring drops and seeds get different streams; no key is the seed's own.
        assert_ne!(xs[0], TieBreakRng::new(7, 1235).uniform());
        assert_ne!(xs[0], TieBreakRng::new(8, 1234).uniform());
        assert_ne!(tie_break_key(7, 0), 7);
        assert_ne!(TieBreakRng::new(7, 0).uniform(), DropRng::new(7).uniform());
    }

    #[test]
    fn draws_are_pinned() {
        // Portability guard: these bits are part of every packing (docs/model.md 2). If a
        // dependency update changes them, the packings of every seed change.
        assert_eq!(DropRng::new(1).uniform().to_bits(), PINNED_DROP_1);
        assert_eq!(tie_break_key(1, 0), PINNED_KEY_1_0);
        assert_eq!(TieBreakRng::new(1, 0).uniform().to_bits(), PINNED_TIE_1_0);
    }

    const PINNED_DROP_1: u64 = 0x3fea_e03e_b904_80c5;
    const PINNED_KEY_1_0: u64 = 0x5be3_abfd_c898_fadd;
    const PINNED_TIE_1_0: u64 = 0x3fe8_c5cb_b39d_d3c6;
}
