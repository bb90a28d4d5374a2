//! FNV-1a, 64 bits: a hash fixed by its definition, so a value hashed today hashes the same
//! on every machine, build, replica and toolchain (the standard library's `DefaultHasher`
//! promises none of that). Result and asset ETags, asset versions and the packing digest
//! (`packing::packing_digest`: the benchmark's and the digest guard's, `tests/it/digest.rs`)
//! are all this one function. Not cryptographic. A leaf: it imports nothing from the crate.

/// The FNV-1a 64-bit offset basis: the hash of no bytes.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The FNV-1a 64-bit prime.
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a, continued from `h` over `bytes` (start from [`FNV_OFFSET`]).
pub fn fnv1a(h: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(FNV_PRIME))
}

/// FNV-1a of the parts, each followed by its length (as 8 little-endian bytes), so that
/// moving a byte from one part to the next changes the hash.
#[cfg(feature = "server")]
pub fn stable_hash(parts: &[&[u8]]) -> u64 {
    parts
        .iter()
        .fold(FNV_OFFSET, |h, part| fnv1a(fnv1a(h, part), &(part.len() as u64).to_le_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_1a_matches_the_published_vectors() {
        assert_eq!(fnv1a(FNV_OFFSET, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(FNV_OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(FNV_OFFSET, b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    #[cfg(feature = "server")]
    fn parts_are_delimited() {
        assert_ne!(stable_hash(&[b"ab", b"c"]), stable_hash(&[b"a", b"bc"]));
    }
}
