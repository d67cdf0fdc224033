//! Fast, correctly rounded parsing of the short decimals SimSpark prints (`-57.58`, `0.00`).
//!
//! Every path here gives the same `f32` as `str::parse`: the digits form an integer below 2^24,
//! which is exact in `f32`, and it is divided by an exact power of ten in one IEEE division,
//! which rounds the exact quotient correctly. Anything longer is left to `str::parse`.

/// Powers of ten that are exact in `f32` (5^10 < 2^24).
const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Eight bytes with the same value in each.
const ONES: u64 = 0x0101_0101_0101_0101;

/// The high bit of each byte.
const HIGHS: u64 = ONES << 7;

/// The bytes that end an atom, as bits of a word: white space (every byte up to 0x20) and
/// parentheses, all below 64.
const ENDS_ATOM: u64 = ((1 << 0x21) - 1) | (1 << b'(') | (1 << b')');

/// True for the bytes that end an atom: white space (every byte up to 0x20) and parentheses.
#[inline(always)]
fn ends_atom(byte: u8) -> bool {
    byte < 64 && (ENDS_ATOM >> byte) & 1 == 1
}

/// Reads the percept shapes `d.dd`, `dd.dd` and `ddd.dd`, with an optional `-`, from the first
/// bytes of `word` (little-endian: its first byte is the lowest), when a byte that ends an atom
/// follows within the word. Returns the value and the number of bytes read, or `None` for any
/// other shape.
///
/// No branch per digit or per shape: the point's place is found with a bit trick and the number
/// is shifted so that the point sits in byte 5 whatever the shape (the integer digits in bytes 2
/// to 4, the decimals in bytes 6 and 7), with `0` digits shifted in below. The point plus two is
/// a `0` too, so one check covers every byte, and the usual multiply-shift steps combine the
/// digits with weights that skip the point's `0`. The value is `(int * 100 + frac) / 100`: a
/// numerator below 10^5 and one correctly rounded division, the same `f32` as `str::parse`.
///
/// The length comes from the point's place in `word` itself, so that a reader's next position
/// waits on as few steps as possible.
#[inline(always)]
pub(crate) fn two_decimals(word: u64) -> Option<(f32, usize)> {
    let dots = word ^ (ONES * b'.' as u64);
    // The lowest flagged byte is exact (the trick can only misflag bytes above a real hit).
    let dot_flags = dots.wrapping_sub(ONES) & !dots & HIGHS;
    let dot = dot_flags.trailing_zeros() / 8; // 8 when there is no point
    let negative = word as u8 == b'-';
    let point = dot.wrapping_sub(u32::from(negative)); // the number of integer digits
    if !(1..=3).contains(&point) {
        return None;
    }
    let after = (word >> (8 * dot + 24)) as u8;
    // Without the sign the number is at most `ddd.dd`: aligned with its point in byte 5.
    let unsigned = word >> (8 * negative as u32);
    let align = 8 * (5 - point); // 16 to 32: neither shift below is by 64
    let run = ((unsigned << align) | (ONES * b'0' as u64) >> (64 - align)) + (2 << 40);
    // A byte is a digit when it is below 0x80, not below 0x30 and not 0x3a or more; a byte that
    // fails can disturb only the bytes above it through the carry, and they are rejected anyway.
    let not_digits = (run | run.wrapping_sub(ONES * 0x30) | run.wrapping_add(ONES * 0x46)) & HIGHS;
    if not_digits != 0 || !ends_atom(after) {
        return None;
    }
    let digits = run - ONES * 0x30;
    // Byte 2k of `pairs` is ten times digit 2k plus digit 2k+1: bytes 2 and 3 are the hundreds
    // and tens of the integer (0 when absent), byte 4 its ones and the point's 0, byte 6 the
    // decimals. Their weights: 1000, 10 and 1.
    let pairs = digits.wrapping_mul(10).wrapping_add(digits >> 8);
    let high_and_decimals = ((pairs >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (1000 << 32));
    let value = (high_and_decimals >> 32) + ((pairs >> 32) & 0xFF) * 10;
    let magnitude = value as u32 as f32 / 100.0;
    let signed = f32::from_bits(magnitude.to_bits() | (u32::from(negative) << 31));
    Some((signed, dot as usize + 3))
}

/// Reads `-?digits[.digits]` with one to seven digits in all at `src[pos..]`, when a byte that
/// ends an atom (or the end of the input) follows; returns the value and the bytes read.
pub(crate) fn short_decimal_at(src: &[u8], pos: usize) -> Option<(f32, usize)> {
    let negative = src.get(pos) == Some(&b'-');
    let mut i = pos + usize::from(negative);
    let digit_at = |i: usize| src.get(i).map(|b| b.wrapping_sub(b'0')).filter(|d| *d < 10);
    let mut mantissa: u32 = 0;
    let mut count = 0usize;
    while let Some(d) = digit_at(i) {
        mantissa = mantissa.wrapping_mul(10).wrapping_add(d as u32);
        i += 1;
        count += 1;
    }
    let mut decimals = 0;
    if src.get(i) == Some(&b'.') {
        i += 1;
        while let Some(d) = digit_at(i) {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(d as u32);
            i += 1;
            decimals += 1;
        }
    }
    let count = count + decimals;
    if !(1..=7).contains(&count) || !src.get(i).is_none_or(|&b| ends_atom(b)) {
        return None;
    }
    let magnitude = mantissa as f32 / POW10_F32[decimals];
    Some((if negative { -magnitude } else { magnitude }, i - pos))
}

/// Parses a whole atom: `-?digits[.digits]` with at most 7 digits in all, or `None`.
pub(crate) fn short_decimal_f32(bytes: &[u8]) -> Option<f32> {
    let (negative, digits) = match bytes.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, bytes),
    };
    // The percept shape, `d.dd` to `ddddd.dd`: no per-digit search for the point.
    if let [int @ .., b'.', tens, ones] = digits
        && (1..=5).contains(&int.len())
    {
        let digit = |b: u8| b.wrapping_sub(b'0') as u32;
        let (t, o) = (digit(*tens), digit(*ones));
        let mut mantissa = 0u32;
        let mut valid = t < 10 && o < 10;
        for &b in int {
            let d = digit(b);
            valid &= d < 10;
            mantissa = mantissa * 10 + d;
        }
        if valid {
            let magnitude = (mantissa * 100 + t * 10 + o) as f32 / 100.0;
            return Some(if negative { -magnitude } else { magnitude });
        }
    }
    match short_decimal_at(bytes, 0) {
        Some((value, len)) if len == bytes.len() => Some(value),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first eight bytes of `text`, padded with spaces (`None` past eight bytes is fine: a
    /// number that long is not a percept shape).
    fn padded_word(text: &str) -> u64 {
        let mut bytes = [b' '; 8];
        for (slot, &byte) in bytes.iter_mut().zip(text.as_bytes()) {
            *slot = byte;
        }
        u64::from_le_bytes(bytes)
    }

    /// Every fast path either declines or reads the whole atom (up to the first byte that ends
    /// it) with the value `str::parse` gives.
    fn check(text: &str) {
        let expected = text.parse::<f32>().ok().map(f32::to_bits);
        let got = short_decimal_f32(text.as_bytes()).map(f32::to_bits);
        assert!(
            got.is_none() || got == expected,
            "{text}: {got:?} vs {expected:?}"
        );
        for tail in ["", " ", ")", "(", "x", "0", "\0", " 1"] {
            let src = format!("{text}{tail}");
            let atom_len = src.bytes().position(ends_atom).unwrap_or(src.len());
            let atom = &src[..atom_len];
            let expected = atom.parse::<f32>().ok().map(f32::to_bits);
            for (name, read) in [
                ("two_decimals", two_decimals(padded_word(&src))),
                ("short_decimal_at", short_decimal_at(src.as_bytes(), 0)),
            ] {
                if let Some((value, len)) = read {
                    assert_eq!(len, atom_len, "{name} on {src:?}");
                    assert_eq!(Some(value.to_bits()), expected, "{name} on {src:?}");
                }
            }
        }
    }

    #[test]
    fn the_fast_paths_agree_with_str_parse() {
        for i in (0..10_000_000u32).step_by(997) {
            check(&format!("{}.{:02}", i / 100, i % 100));
            check(&format!("-{}.{:02}", i / 100, i % 100));
            check(&format!("-{}.{:03}", i / 1000, i % 1000));
            check(&format!("{i}"));
        }
        for text in [
            "0.",
            ".5",
            "-.5",
            "1234567",
            "12345678",
            "1.5e3",
            "-",
            ".",
            "1.2.3",
            "0.00",
            "-0.00",
            "999.99",
            "-999.99",
            "1000.00",
            "00.12",
            "-00.01",
            "1.x5",
            "a.bc",
            "--1.00",
            "1..00",
            "1.0",
            "-1.000",
            "+1.00",
            "1/.00",
            "1:.00",
            "\u{e9}.00",
        ] {
            check(text);
        }
    }

    #[test]
    fn the_word_path_reads_every_percept_shape() {
        for (text, value) in [
            ("0.00", 0.0f32),
            ("-0.00", -0.0),
            ("-57.58", -57.58),
            ("18.68", 18.68),
            ("-999.99", -999.99),
            ("100.01", 100.01),
        ] {
            let src = format!("{text})");
            let (read, len) = two_decimals(padded_word(&src)).expect(text);
            assert_eq!(
                (read.to_bits(), len),
                (value.to_bits(), text.len()),
                "{text}"
            );
        }
        // Shapes left to the general path.
        for text in ["1234.56", "-1234.56", "1.5", "12", "1.234"] {
            assert_eq!(two_decimals(padded_word(text)), None, "{text}");
        }
    }
}
