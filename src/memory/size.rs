//! Byte sizes as a person reads them: the crate's one byte-size printer.

/// 10^18 bytes: more memory or disk than any machine has.
const EXABYTE: u64 = 1_000_000_000_000_000_000;

/// Bytes as a person reads them, in the largest unit (powers of ten) that keeps a digit
/// before the point, to two significant figures below ten: `80 GB`, `1.5 MB`, `512 B`. A
/// size of an exabyte or more (past any machine; a saturated count is one) prints as
/// `more than 1 EB`.
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 6] = ["B", "kB", "MB", "GB", "TB", "PB"];
    if b >= EXABYTE {
        return "more than 1 EB".to_string();
    }
    let mut x = b as f64;
    let mut u = 0;
    while x >= 1000.0 && u + 1 < UNITS.len() {
        x /= 1000.0;
        u += 1;
    }
    if x < 10.0 && u > 0 { format!("{x:.1} {}", UNITS[u]) } else { format!("{x:.0} {}", UNITS[u]) }
}

/// How much something needs, for a sentence: "about 80 GB", or "more than 1 EB".
pub fn amount(b: u64) -> String {
    if b >= EXABYTE { human_bytes(b) } else { format!("about {}", human_bytes(b)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_bytes_reads_well() {
        assert_eq!(human_bytes(80_000_000_000), "80 GB");
        assert_eq!(human_bytes(1_500_000), "1.5 MB");
        assert_eq!(human_bytes(2 << 30), "2.1 GB");
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(998_400_000_000_000_000), "998 PB");
        // A saturated count is past any machine, not "18446744 TB".
        assert_eq!(human_bytes(u64::MAX), "more than 1 EB");
        assert_eq!(amount(u64::MAX), "more than 1 EB");
        assert_eq!(amount(2 << 30), "about 2.1 GB");
    }

    #[test]
    fn sizes_read_like_a_person_would_say_them() {
        assert_eq!(amount(80_000_000_000), "about 80 GB");
        assert_eq!(amount(999_000_000_000_000_000), "about 999 PB");
        assert_eq!(amount(u64::MAX), "more than 1 EB");
    }
}
