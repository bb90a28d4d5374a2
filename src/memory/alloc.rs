//! Fallible allocation: a job too large for the machine ends with [`OutOfMemory`], naming
//! the structure and the bytes it needed, instead of aborting the process.

use super::size::human_bytes;
use std::collections::HashMap;
use std::hash::{BuildHasher, Hash};

/// An allocation the machine refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("out of memory: {what} needs {}", human_bytes(*.bytes))]
pub struct OutOfMemory {
    /// What was being allocated ("the z profile's bins", "the neighbour grid").
    pub what: &'static str,
    /// Its size, bytes (`u64::MAX`: more than can be counted).
    pub bytes: u64,
}

/// `count` elements of `T`, in bytes, saturating (an overflow is a request no allocator
/// can meet).
pub fn bytes_of<T>(count: u128) -> u64 {
    count.saturating_mul(std::mem::size_of::<T>() as u128).min(u64::MAX as u128) as u64
}

/// A vector of `n` default values, or [`OutOfMemory`] when the allocator refuses it.
pub fn try_zeroed<T: Clone + Default>(n: usize, what: &'static str) -> Result<Vec<T>, OutOfMemory> {
    let mut v = try_with_capacity(n, what)?;
    v.resize(n, T::default());
    Ok(v)
}

/// An empty vector with room for exactly `n` values, or [`OutOfMemory`].
pub fn try_with_capacity<T>(n: usize, what: &'static str) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| OutOfMemory { what, bytes: bytes_of::<T>(n as u128) })?;
    Ok(v)
}

/// Makes room in `v` for `additional` more elements (growing by the usual doubling, so
/// pushes stay amortised O(1)), or reports `what` and the bytes it would have needed.
pub fn reserve<T>(
    v: &mut Vec<T>,
    additional: usize,
    what: &'static str,
) -> Result<(), OutOfMemory> {
    v.try_reserve(additional).map_err(|_| OutOfMemory {
        what,
        bytes: bytes_of::<T>(v.len() as u128 + additional as u128),
    })
}

/// Makes room in `v` for exactly `additional` more elements.
pub fn reserve_exact<T>(
    v: &mut Vec<T>,
    additional: usize,
    what: &'static str,
) -> Result<(), OutOfMemory> {
    v.try_reserve_exact(additional).map_err(|_| OutOfMemory {
        what,
        bytes: bytes_of::<T>(v.len() as u128 + additional as u128),
    })
}

/// Makes room in `m` for one more entry.
pub fn reserve_entry<K: Eq + Hash, V, S: BuildHasher>(
    m: &mut HashMap<K, V, S>,
    what: &'static str,
) -> Result<(), OutOfMemory> {
    m.try_reserve(1)
        .map_err(|_| OutOfMemory { what, bytes: bytes_of::<(K, V)>(2 * m.len() as u128 + 2) })
}

/// Heap bytes of a hash map: its buckets (key, value and one control byte each).
pub fn map_bytes<K, V, S>(m: &HashMap<K, V, S>) -> usize {
    m.capacity() * (std::mem::size_of::<(K, V)>() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refused_allocation_is_an_error_not_an_abort() {
        let e = try_zeroed::<f64>(usize::MAX / 4, "a test array").unwrap_err();
        assert_eq!(e.what, "a test array");
        assert!(e.to_string().starts_with("out of memory: a test array needs"), "{e}");
        assert_eq!(try_zeroed::<f64>(3, "small").unwrap(), vec![0.0; 3]);
    }

    #[test]
    fn an_impossible_request_is_an_error_not_an_abort() {
        // More bytes than the address space: `try_reserve` refuses (capacity overflow).
        let mut v: Vec<u64> = Vec::new();
        let e = reserve_exact(&mut v, usize::MAX / 16, "the neighbour grid").unwrap_err();
        assert_eq!(
            e,
            OutOfMemory {
                what: "the neighbour grid",
                bytes: bytes_of::<u64>((usize::MAX / 16) as u128)
            }
        );
        assert!(v.capacity() == 0);
    }
}
