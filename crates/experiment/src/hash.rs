//! Stable hashes and seed derivation (the std hasher may change between Rust releases).

/// FNV-1a, 64 bit (Fowler/Noll/Vo).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// FNV-1a 64 of a string, as 16 hex digits.
pub fn hash_hex(s: &str) -> String {
    format!("{:016x}", fnv1a(s.as_bytes()))
}

/// FNV-1a 64 of bytes, as 16 hex digits.
pub fn hash_hex_bytes(b: &[u8]) -> String {
    format!("{:016x}", fnv1a(b))
}

/// SplitMix64 step (Steele, Lea & Flood 2014): derives independent seeds from a master seed.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // FNV-1a 64 reference values (Fowler/Noll/Vo test vectors).
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
