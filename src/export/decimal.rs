//! Numbers to text for the writers: floats exactly as Rust's `Display for f64` writes them
//! (the shortest decimal that parses back to the same bits, never in exponent form: `1e-7`
//! is `0.0000001`, `5.0` is `5`), and integers, several times faster than `write!`.
//!
//! The shortest digits come from `ryu`, which prints in exponent form outside a middle range;
//! [`push_f64`] lays its digits out the way `Display` does and sends the values where the two
//! could differ to `Display` itself. The tests compare the two on a million values.

/// Below this magnitude every integral `f64` is printed exactly by `itoa` (2^53).
const EXACT_INTEGERS: f64 = 9_007_199_254_740_992.0;

/// Appends `x` as `Display for f64` would.
///
/// `ryu` and `Display` both print the shortest digits that round-trip, and agree except on
/// an exact tie between two shortest candidates (the exact value one digit longer, ending in
/// 5), which `ryu` breaks to even and `Display` away from zero. A tie needs an exact decimal
/// expansion of at most 18 significant digits ([`may_tie`]), so every value that could have
/// one goes to `Display`; whole numbers below 2^53 (a monodisperse bed's radii, a floor
/// sphere's height) go to `itoa`. A packing's coordinates, full 53-bit mantissas, take the
/// fast path.
#[inline]
pub fn push_f64(out: &mut Vec<u8>, x: f64) {
    let a = x.abs();
    if a < EXACT_INTEGERS && x.fract() == 0.0 {
        if x.is_sign_negative() {
            out.push(b'-');
        }
        push_uint(out, a as u64);
        return;
    }
    if !x.is_finite() || a >= EXACT_INTEGERS || may_tie(x) {
        use std::io::Write;
        let _ = write!(out, "{x}");
        return;
    }
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(x).as_bytes();
    match s.iter().position(|&b| b == b'e') {
        None => out.extend_from_slice(s),
        Some(e) => push_fixed(out, &s[..e], &s[e + 1..]),
    }
}

/// Whether the exact decimal expansion of `x` (finite, not whole, below 2^53) could be as
/// short as 18 significant digits. Its fractional binary digits `j` give exactly `j`
/// fractional decimal digits; below 1, the first `z` of them are zeros, `z <= -e log10 2`
/// (`e = floor(log2 |x|)`), so it has `j - z` significant digits (and `j` plus the integer
/// digits above 1). The test flags `j <= 18 + z_max` with a rounded-up `z_max`: it may send
/// a few more values to `Display`, never fewer.
fn may_tie(x: f64) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if biased == 0 { (frac, -1074) } else { (frac | 1u64 << 52, biased - 1075) };
    let j = -(e + m.trailing_zeros() as i32);
    let top = e + 63 - m.leading_zeros() as i32; // floor(log2 |x|)
    let zeros = if top < 0 { (-top) * 30_103 / 100_000 + 1 } else { 0 };
    j <= 18 + zeros
}

/// Lays out `mantissa` (`-d.ddd` or `-d`) times ten to `exponent` (`-7`, `16`, `+16`) in fixed
/// notation.
#[cold]
fn push_fixed(out: &mut Vec<u8>, mantissa: &[u8], exponent: &[u8]) {
    let (neg, m) = match mantissa.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, mantissa),
    };
    let digits: Vec<u8> = m.iter().copied().filter(|&b| b != b'.').collect();
    let exp: i32 = std::str::from_utf8(exponent)
        .ok()
        .and_then(|e| e.trim_start_matches('+').parse().ok())
        .unwrap_or(0);
    if neg {
        out.push(b'-');
    }
    // The value is 0.d1d2d3... times ten to (exp + 1).
    let point = exp + 1;
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-point) as usize));
        out.extend_from_slice(&digits);
    } else if point as usize >= digits.len() {
        out.extend_from_slice(&digits);
        out.extend(std::iter::repeat_n(b'0', point as usize - digits.len()));
    } else {
        let (int, frac) = digits.split_at(point as usize);
        out.extend_from_slice(int);
        out.push(b'.');
        out.extend_from_slice(frac);
    }
}

/// Appends the integer `n`.
#[inline]
pub fn push_uint(out: &mut Vec<u8>, n: u64) {
    out.extend_from_slice(itoa::Buffer::new().format(n).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn display(x: f64) -> String {
        format!("{x}")
    }

    fn ours(x: f64) -> String {
        let mut v = Vec::new();
        push_f64(&mut v, x);
        String::from_utf8(v).unwrap()
    }

    #[test]
    fn floats_print_exactly_as_display_does() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            5.0,
            0.1,
            1e-7,
            1.5e-7,
            1e16,
            1.2345e16,
            1e21,
            1e22,
            123456789012345680.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -2.5e-310,
            0.3,
            2.0 / 3.0,
            1e15,
            999999999999999.9,
            4.000000000000001,
            1e-5,
            0.00001234,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in specials {
            assert_eq!(ours(x), display(x), "{x:e}");
        }
        // Every binary exponent, and random bits: the whole range of f64.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..300_000 {
            let x = f64::from_bits(next());
            if x.is_finite() {
                assert_eq!(ours(x), display(x), "{:#x}", x.to_bits());
            }
        }
        // Binary fractions k / 2^j of every length, where ties between shortest candidates
        // live (the failure this module guards against: 1658206780088562.25).
        for j in 0..64 {
            for _ in 0..2000 {
                let k = (next() >> (11 + next() % 40)) as f64;
                let x = k / (1u64 << j.min(63)) as f64;
                assert_eq!(ours(x), display(x), "{k} / 2^{j}");
                assert_eq!(ours(-x), display(-x), "-{k} / 2^{j}");
            }
        }
        assert_eq!(ours(f64::from_bits(0x4317_9085_685d_83c9)), "1658206780088562.3");
        // Values like a packing's: micrometres with few or many digits.
        for i in 0..300_000u64 {
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
            let x =
                [u * 4000.0, u * 10.0, (u * 1e4).round() / 100.0, 5.0 + u * 1e-9][i as usize % 4];
            assert_eq!(ours(x), display(x), "{x:e}");
        }
    }

    #[test]
    fn integers_print_plainly() {
        let mut v = Vec::new();
        push_uint(&mut v, 0);
        v.push(b',');
        push_uint(&mut v, u64::MAX);
        assert_eq!(v, format!("0,{}", u64::MAX).as_bytes());
    }
}
