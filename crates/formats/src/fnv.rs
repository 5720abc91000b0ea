//! FNV-1a 64 (Fowler–Noll–Vo; Fowler, Noll & Vo, IETF draft-eastlake-fnv): a fast, stable,
//! non-cryptographic hash. tfa uses it as a corruption check in its binary files and as a stable
//! seed label; it is not a defence against deliberate tampering.

/// The FNV-1a 64 offset basis.
pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
/// The FNV-1a 64 prime.
pub const PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a 64 of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_from(OFFSET_BASIS, bytes)
}

/// FNV-1a 64 continued from `hash` over `bytes`, so a checksum can be extended chunk by chunk:
/// `fnv1a64_from(fnv1a64(a), b) == fnv1a64(a ++ b)`.
pub fn fnv1a64_from(hash: u64, bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(hash, |h, &b| (h ^ u64::from(b)).wrapping_mul(PRIME))
}

/// FNV-1a over whole `u64` items (one xor-multiply per item instead of per byte): tfa's stable
/// hash for seed labels and fingerprints. Not the byte hash: `fnv1a64_words([x]) ≠ fnv1a64(x's bytes)`.
pub fn fnv1a64_words(items: impl IntoIterator<Item = u64>) -> u64 {
    items
        .into_iter()
        .fold(OFFSET_BASIS, |h, x| (h ^ x).wrapping_mul(PRIME))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_test_vectors() {
        // From the FNV reference test suite (draft-eastlake-fnv, FNV-1a 64).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn chunked_equals_whole() {
        let whole = fnv1a64(b"foobar");
        assert_eq!(fnv1a64_from(fnv1a64(b"foo"), b"bar"), whole);
    }

    #[test]
    fn words_hash_differs_from_byte_hash_and_from_order() {
        assert_eq!(fnv1a64_words([]), OFFSET_BASIS);
        // One item below 256 is the same step as one byte.
        assert_eq!(fnv1a64_words([u64::from(b'a')]), fnv1a64(b"a"));
        assert_ne!(fnv1a64_words([1, 2]), fnv1a64_words([2, 1]));
    }
}
