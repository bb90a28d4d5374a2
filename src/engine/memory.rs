//! Fallible allocation for the engine's large structures (the sphere list, the neighbour
//! grid, the surface columns): a job too large for the machine ends with
//! [`EngineError::OutOfMemory`] instead of aborting the process.

use super::EngineError;
use std::collections::HashMap;
use std::hash::{BuildHasher, Hash};

/// `count` elements of `T`, in bytes, saturating (an overflow is a request no allocator
/// can meet).
pub fn bytes_of<T>(count: u128) -> u64 {
    count.saturating_mul(std::mem::size_of::<T>() as u128).min(u64::MAX as u128) as u64
}

/// Makes room in `v` for `additional` more elements (growing by the usual doubling, so
/// pushes stay amortised O(1)), or reports `what` and the bytes it would have needed.
pub fn reserve<T>(
    v: &mut Vec<T>,
    additional: usize,
    what: &'static str,
) -> Result<(), EngineError> {
    v.try_reserve(additional).map_err(|_| EngineError::OutOfMemory {
        what,
        bytes: bytes_of::<T>(v.len() as u128 + additional as u128),
    })
}

/// Makes room in `v` for exactly `additional` more elements.
pub fn reserve_exact<T>(
    v: &mut Vec<T>,
    additional: usize,
    what: &'static str,
) -> Result<(), EngineError> {
    v.try_reserve_exact(additional).map_err(|_| EngineError::OutOfMemory {
        what,
        bytes: bytes_of::<T>(v.len() as u128 + additional as u128),
    })
}

/// Makes room in `m` for one more entry.
pub fn reserve_entry<K: Eq + Hash, V, S: BuildHasher>(
    m: &mut HashMap<K, V, S>,
    what: &'static str,
) -> Result<(), EngineError> {
    m.try_reserve(1).map_err(|_| EngineError::OutOfMemory {
        what,
        bytes: bytes_of::<(K, V)>(2 * m.len() as u128 + 2),
    })
}

/// Heap bytes of a hash map: its buckets (key, value and one control byte each).
pub fn map_bytes<K, V, S>(m: &HashMap<K, V, S>) -> usize {
    m.capacity() * (std::mem::size_of::<(K, V)>() + 1)
}

/// How much an [`EngineError::OutOfMemory`] asked for: "about 80 GB", or "more than 1 EB"
/// for a request past any machine (the crate's one byte-size printer, `budget`).
pub use crate::budget::amount;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_like_a_person_would_say_them() {
        assert_eq!(amount(80_000_000_000), "about 80 GB");
        assert_eq!(amount(999_000_000_000_000_000), "about 999 PB");
        assert_eq!(amount(u64::MAX), "more than 1 EB");
    }

    #[test]
    fn an_impossible_request_is_an_error_not_an_abort() {
        // More bytes than the address space: `try_reserve` refuses (capacity overflow).
        let mut v: Vec<u64> = Vec::new();
        let e = reserve_exact(&mut v, usize::MAX / 16, "the neighbour grid").unwrap_err();
        assert_eq!(
            e,
            EngineError::OutOfMemory {
                what: "the neighbour grid",
                bytes: bytes_of::<u64>((usize::MAX / 16) as u128)
            }
        );
        assert_eq!(e.to_string(), "the neighbour grid needs more than 1 EB");
        assert!(v.capacity() == 0);
    }
}
