//! The hasher of the sparse structures' integer cell keys (the grid's columns, the running
//! surface's heights). The engine's fallible allocation is the crate's (`crate::memory`).

/// A hasher for the sparse grid's integer cell keys: one multiply by an odd constant (the
/// keys are already well spread; lookups only, never an iteration order that matters).
#[derive(Clone, Copy, Debug, Default)]
pub struct CellHasher(u64);

impl std::hash::Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(26) ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }
}

/// `BuildHasher` of [`CellHasher`].
pub type CellHash = std::hash::BuildHasherDefault<CellHasher>;
