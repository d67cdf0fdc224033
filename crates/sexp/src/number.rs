//! SimSpark's two number formats, written straight into a byte buffer.
//!
//! - Agent percepts print floats as C's `printf("%.2f")` does: fixed notation, two decimals,
//!   `-0.00` for small negative values and for negative zero.
//! - Monitor messages print floats as a C++ stream does by default (`%g` with 6 significant
//!   digits): `1`, `0.0402764`, `-8.74228e-08`, `-0`.
//!
//! Both round the exact binary value half-to-even, as glibc does.

use std::io::Write;

/// Appends `value` in fixed notation with two decimals, like C's `printf("%.2f", (double)value)`.
pub fn write_fixed2(out: &mut Vec<u8>, value: f32) {
    if !value.is_finite() {
        write_non_finite(out, value as f64);
        return;
    }
    // An f32 has 24 significant bits and 100 needs 7, so this product is exact in f64:
    // rounding it is rounding the exact decimal value, as glibc does.
    let scaled = round_half_even((value as f64 * 100.0).abs());
    if scaled >= 1e18 {
        // Beyond u64 range: the general (slow, exact) path.
        let _ = write!(out, "{:.2}", value as f64);
        return;
    }
    let negative = value.is_sign_negative();
    let cents = scaled as u64;
    if cents < 100_000 {
        write_short_fixed2(out, cents, negative);
        return;
    }
    // Rare (1000 and above): the plain integer writer.
    if negative {
        out.push(b'-');
    }
    write_u64(out, cents / 100);
    let frac = (cents % 100) as u8;
    out.extend_from_slice(&[b'.', b'0' + frac / 10, b'0' + frac % 10]);
}

/// The `f32` a reader gets back from what [`write_fixed2`] prints for `value` (the reader of this
/// crate, [`crate::Cursor::f32`], as `str::parse` would): `value` rounded to two decimals as printed,
/// then correctly rounded to `f32`. An in-process client that takes typed values instead of text
/// gets exactly the numbers the text would carry, without the text.
///
/// The printed cents are an integer; below 2^24 it is exact in `f32`, and one IEEE division by 100
/// rounds the exact decimal correctly (as the reader does). Larger and non-finite values are
/// printed and read back.
pub fn fixed2_value(value: f32) -> f32 {
    const TWO_24: f64 = 16_777_216.0;
    if value.is_finite() {
        let cents = round_half_even((value as f64 * 100.0).abs());
        if cents < TWO_24 {
            let magnitude = cents as f32 / 100.0;
            return if value.is_sign_negative() {
                -magnitude
            } else {
                magnitude
            };
        }
    }
    fixed2_value_read_back(value)
}

/// [`fixed2_value`] the slow way: print, then read with the crate's cursor.
#[cold]
fn fixed2_value_read_back(value: f32) -> f32 {
    let mut text = b"(v ".to_vec();
    write_fixed2(&mut text, value);
    text.push(b')');
    let mut cursor = crate::Cursor::new(&text);
    cursor.enter();
    cursor.f32().unwrap_or(f32::NAN)
}

/// `-ddd.dd` for `cents` below 100 000 (what percepts print almost always), with no branch on
/// the digits or the sign (their patterns are random, so branches on them mispredict): the
/// characters are put together in one word, the unused leading digits shifted out, and the word
/// appended as eight bytes and cut to length.
fn write_short_fixed2(out: &mut Vec<u8>, cents: u64, negative: bool) {
    let (int, frac) = (cents / 100, cents % 100);
    let digits = 1 + u64::from(int >= 10) + u64::from(int >= 100);
    let zero = u64::from(b'0');
    let chars = (zero + int / 100)
        | (zero + int / 10 % 10) << 8
        | (zero + int % 10) << 16
        | u64::from(b'.') << 24
        | (zero + frac / 10) << 32
        | (zero + frac % 10) << 40;
    let sign = u64::from(negative);
    let word = ((chars >> (8 * (3 - digits))) << (8 * sign)) | (u64::from(b'-') * sign);
    let len = (3 + digits + sign) as usize;
    let start = out.len();
    out.extend_from_slice(&word.to_le_bytes());
    out.truncate(start + len);
}

/// `x.round_ties_even()` for `0 <= x`, without the library call it compiles to on baseline x86-64:
/// below 2^52, adding and subtracting 2^52 rounds to an integer in the default (half-even)
/// rounding mode, and above it every f64 is an integer already.
fn round_half_even(x: f64) -> f64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    if x < TWO_52 { (x + TWO_52) - TWO_52 } else { x }
}

/// Appends `value` like a default C++ stream (`%g`, 6 significant digits, trailing zeros removed).
///
/// Pass an `f32` as `value as f64`: the original's matrices are floats promoted on output.
pub fn write_g6(out: &mut Vec<u8>, value: f64) {
    if !value.is_finite() {
        write_non_finite(out, value);
        return;
    }
    if value == 0.0 {
        out.extend_from_slice(if value.is_sign_negative() {
            b"-0"
        } else {
            b"0"
        });
        return;
    }
    if value.fract() == 0.0 && value.abs() < 1e6 {
        // Small integers are the most common monitor number (`1`, `0`, `-1`): no float formatting.
        if value < 0.0 {
            out.push(b'-');
        }
        write_u64(out, value.abs() as u64);
        return;
    }
    // The exponent of the value rounded to 6 significant digits decides the notation (C99 7.21.6.1).
    let mut sci = [0u8; 40];
    let sci_len = {
        let mut cursor = &mut sci[..];
        let _ = write!(cursor, "{value:.5e}");
        40 - cursor.len()
    };
    let sci = &sci[..sci_len];
    let e_pos = sci.iter().position(|&b| b == b'e').unwrap_or(sci_len);
    let exponent: i32 = std::str::from_utf8(&sci[e_pos + 1..])
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    if (-4..6).contains(&exponent) {
        let decimals = (5 - exponent) as usize;
        let start = out.len();
        let _ = write!(out, "{value:.decimals$}");
        strip_trailing_zeros(out, start);
    } else {
        let start = out.len();
        out.extend_from_slice(&sci[..e_pos]);
        strip_trailing_zeros(out, start);
        out.push(b'e');
        out.push(if exponent < 0 { b'-' } else { b'+' });
        let magnitude = exponent.unsigned_abs();
        if magnitude < 10 {
            out.push(b'0');
        }
        write_u64(out, magnitude as u64);
    }
}

/// Appends a decimal integer.
pub fn write_i64(out: &mut Vec<u8>, value: i64) {
    if value < 0 {
        out.push(b'-');
    }
    write_u64(out, value.unsigned_abs());
}

fn write_u64(out: &mut Vec<u8>, mut value: u64) {
    let mut digits = [0u8; 20];
    let mut i = digits.len();
    loop {
        i -= 1;
        digits[i] = b'0' + (value % 10) as u8;
        value /= 10;
        if value == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[i..]);
}

/// C prints `nan`, `-nan`, `inf`, `-inf`.
fn write_non_finite(out: &mut Vec<u8>, value: f64) {
    if value.is_sign_negative() {
        out.push(b'-');
    }
    out.extend_from_slice(if value.is_nan() { b"nan" } else { b"inf" });
}

/// Removes trailing zeros after a decimal point, and the point itself if nothing follows it.
fn strip_trailing_zeros(out: &mut Vec<u8>, start: usize) {
    if !out[start..].contains(&b'.') {
        return;
    }
    while out.last() == Some(&b'0') {
        out.pop();
    }
    if out.last() == Some(&b'.') {
        out.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed2(v: f32) -> String {
        let mut out = Vec::new();
        write_fixed2(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    fn g6(v: f64) -> String {
        let mut out = Vec::new();
        write_g6(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn fixed2_matches_printf() {
        assert_eq!(fixed2(0.0), "0.00");
        assert_eq!(fixed2(-0.0), "-0.00");
        assert_eq!(fixed2(-0.001), "-0.00");
        assert_eq!(fixed2(69.62), "69.62");
        assert_eq!(fixed2(-57.58), "-57.58");
        assert_eq!(fixed2(9.81), "9.81");
        assert_eq!(fixed2(0.125), "0.12"); // exact tie: half to even
        assert_eq!(fixed2(0.375), "0.38");
        assert_eq!(fixed2(0.005), "0.00"); // 0.005f32 is 0.00499999988...
        assert_eq!(fixed2(0.015), "0.01"); // 0.015f32 is 0.01499999966...
        assert_eq!(fixed2(0.025), "0.03"); // 0.025f32 is 0.02500000037...
        assert_eq!(fixed2(1e20), "100000002004087734272.00");
        assert_eq!(fixed2(f32::NAN), "nan");
        assert_eq!(fixed2(f32::NEG_INFINITY), "-inf");
    }

    /// `n` floats from random bit patterns (xorshift64 from `seed`): every magnitude, NaN and
    /// infinities included.
    fn random_bit_patterns(seed: u64, n: usize) -> impl Iterator<Item = f32> {
        let mut state = seed;
        (0..n).map(move |_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            f32::from_bits(state as u32)
        })
    }

    #[test]
    fn fixed2_agrees_with_the_exact_formatter_everywhere() {
        // Rust's `{:.2}` on f64 rounds the exact value half to even, like glibc.
        for v in random_bit_patterns(0x2545_f491_4f6c_dd1d, 20_000) {
            if !v.is_finite() || v.abs() > 1e15 {
                continue;
            }
            assert_eq!(fixed2(v), format!("{:.2}", v as f64), "value {v:e}");
        }
    }

    #[test]
    fn fixed2_rounds_exact_ties_to_even_and_covers_the_percept_range() {
        // Multiples of 1/8 are exact in binary: x.125 and x.375 are true ties at two decimals.
        for k in -80_000..80_000 {
            let v = k as f32 / 8.0;
            assert_eq!(fixed2(v), format!("{:.2}", v as f64), "value {v}");
        }
        // Every value a percept prints, on a fine grid, and the large ones.
        for k in -200_000..200_000 {
            let v = k as f32 * 0.0137;
            assert_eq!(fixed2(v), format!("{:.2}", v as f64), "value {v}");
        }
        for v in [9.999e14_f32, 4.5036e15, 1.0e16, 9.2e17, -3.3e17] {
            assert_eq!(fixed2(v), format!("{:.2}", v as f64), "value {v}");
        }
    }

    /// What `write_fixed2` prints, read back by the cursor.
    fn read_back(v: f32) -> Option<f32> {
        let mut text = b"(v".to_vec();
        text.push(b' ');
        write_fixed2(&mut text, v);
        text.extend_from_slice(b" 1)");
        let mut cursor = crate::Cursor::new(&text);
        cursor.enter();
        cursor.f32()
    }

    #[test]
    fn fixed2_value_is_what_a_reader_of_the_text_gets() {
        let check = |v: f32| {
            let read = read_back(v).expect("a number");
            let typed = fixed2_value(v);
            assert!(
                typed.to_bits() == read.to_bits() || (typed.is_nan() && read.is_nan()),
                "{v:e}: typed {typed:e} read {read:e} ({})",
                fixed2(v)
            );
        };
        // The percept range on a fine grid, exact ties, signs of zero.
        for k in -400_000..400_000 {
            check(k as f32 * 0.00731);
            check(k as f32 / 8.0);
        }
        for v in [
            0.0, -0.0, -0.001, 0.005, 0.015, 0.025, 167_772.15, 167_772.16, -1e7, 3.3e9,
        ] {
            check(v);
        }
        check(f32::INFINITY);
        check(f32::NEG_INFINITY);
        check(f32::NAN);
        // Random bit patterns of every magnitude.
        for v in random_bit_patterns(0x9e37_79b9_7f4a_7c15, 200_000) {
            if v.abs() < 1e9 || !v.is_finite() {
                check(v);
            }
        }
    }

    #[test]
    fn g6_matches_cpp_streams() {
        assert_eq!(g6(1.0), "1");
        assert_eq!(g6(-0.0), "-0");
        assert_eq!(g6(0.0), "0");
        assert_eq!(g6(0.0402764), "0.0402764");
        assert_eq!(g6(-8.742278e-8_f32 as f64), "-8.74228e-08");
        assert_eq!(g6(4.371139e-8_f32 as f64), "4.37114e-08");
        assert_eq!(g6(1.91069e-15), "1.91069e-15");
        assert_eq!(g6(15.3_f32 as f64), "15.3");
        assert_eq!(g6(-15.3_f32 as f64), "-15.3");
        assert_eq!(g6(123456.0), "123456");
        assert_eq!(g6(1234567.0), "1.23457e+06");
        assert_eq!(g6(999999.5), "1e+06");
        assert_eq!(g6(0.0001), "0.0001");
        assert_eq!(g6(0.00001), "1e-05");
        assert_eq!(g6(2.5e100), "2.5e+100");
        assert_eq!(g6(0.1 + 0.2), "0.3");
        assert_eq!(g6(f64::NAN), "nan");
    }
}
