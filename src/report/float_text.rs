//! The decimal text of an f64 exactly as Rust's `Display` writes it (`format!("{v}")`: the
//! shortest digits that read back to the same f64, laid out without an exponent, `-0` for
//! negative zero, `NaN`, `inf`, `-inf`), several times faster: the shortest digits come from
//! the Ryū algorithm (the `ryu` crate), then this file lays them out as `Display` does.
//! Used for every number of `timeseries.csv` (10⁶ samples × 110 columns).
//!
//! Both algorithms return the shortest digit string that rounds back to the value and, among
//! those, the one closest to the exact binary value. They differ only on an exact tie (a short
//! binary fraction such as 2⁻²⁴ exactly halfway between two shortest candidates): Ryū takes the
//! even candidate, `Display` the larger; [`push`] detects the tie in integer arithmetic and
//! takes the larger. The tests compare against `format!` on special values, tie-prone values
//! and 10⁶ random bit patterns.

/// `(text, v) => text + Display(v)`.
pub fn push(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str(if v.is_nan() {
            "NaN"
        } else if v > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    if v.is_sign_negative() {
        out.push('-');
    }
    let Some((mut d, x)) = shortest(v.abs()) else {
        out.push('0');
        return;
    };
    // A tie: v exactly halfway between d·10^x and (d + 1)·10^x, both the shortest length.
    // Ryū takes the even one, Display the larger: step up when Ryū went down.
    if d % 2 == 0 && is_midpoint(v.abs(), d, x) {
        d += 1;
    }
    let mut digits = [0u8; 20];
    let mut n = 0;
    let mut k = d;
    while k > 0 {
        digits[n] = b'0' + (k % 10) as u8;
        k /= 10;
        n += 1;
    }
    digits[..n].reverse();
    // Trailing zeros go into the exponent: value = 0.d₁…d_len × 10^exp.
    let mut len = n;
    while len > 1 && digits[len - 1] == b'0' {
        len -= 1;
    }
    let exp = x + n as i32;
    let d = &digits[..len];
    let len = len as i32;
    if exp <= 0 {
        out.push_str("0.");
        out.extend(std::iter::repeat_n('0', (-exp) as usize));
        push_ascii(out, d);
    } else if exp < len {
        push_ascii(out, &d[..exp as usize]);
        out.push('.');
        push_ascii(out, &d[exp as usize..]);
    } else {
        push_ascii(out, d);
        out.extend(std::iter::repeat_n('0', (exp - len) as usize));
    }
}

/// `v > 0 finite => (d, x)` with v ≈ d·10^x, d the shortest round-tripping digits (Ryū's);
/// `None` for zero.
fn shortest(v: f64) -> Option<(u64, i32)> {
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    // ryu writes `d.ddd`, `ddd.0`, `0.000ddd` or `d.ddde±x`.
    let (mant, exp10) = match s.iter().position(|&c| c == b'e') {
        Some(k) => (&s[..k], parse_exponent(&s[k + 1..])),
        None => (s, 0),
    };
    let mut d = 0u64;
    let mut frac = 0i32;
    let mut after_point = false;
    for &c in mant {
        if c == b'.' {
            after_point = true;
        } else {
            d = d * 10 + u64::from(c - b'0');
            frac += after_point as i32;
        }
    }
    if d == 0 {
        return None;
    }
    Some((d, exp10 - frac))
}

/// `(v > 0, d, x) => whether v = (d + ½)·10^x exactly`, i.e. v·2 = (2d + 1)·10^x, in
/// integers: v = m·2^e (m < 2^53), L = 2d + 1 < 2^61.
fn is_midpoint(v: f64, d: u64, x: i32) -> bool {
    let bits = v.to_bits();
    let (m, e) = match (bits >> 52) as i32 {
        0 => (bits & ((1 << 52) - 1), -1074),
        b => ((bits & ((1 << 52) - 1)) | (1 << 52), b - 1075),
    };
    // Equal powers of two on both sides (L is odd): the cheap necessary condition, false for
    // nearly every value.
    if m.trailing_zeros() as i32 + e + 1 != x {
        return false;
    }
    let l = 2 * u128::from(d) + 1;
    if x >= 0 {
        // m·2^(e+1) = L·5^x·2^x: 5^x must divide m < 2^53, so x ≤ 22.
        if x > 22 {
            return false;
        }
        times_pow2_equals(u128::from(m), e + 1 - x, l * 5u128.pow(x as u32))
    } else {
        // m·5^(−x)·2^(e+1−x) = L: 5^(−x) ≤ L < 2^61, so −x ≤ 26.
        if -x > 26 {
            return false;
        }
        times_pow2_equals(u128::from(m) * 5u128.pow((-x) as u32), e + 1 - x, l)
    }
}

/// `(a, k, b) => a·2^k == b` exactly, without overflow.
fn times_pow2_equals(a: u128, k: i32, b: u128) -> bool {
    if k >= 0 {
        (a.leading_zeros() as i32) >= k && (a << k) == b
    } else {
        (b.leading_zeros() as i32) >= -k && (b << -k) == a
    }
}

/// `(text, ASCII digits) => text + digits`.
fn push_ascii(out: &mut String, b: &[u8]) {
    out.extend(b.iter().map(|&c| c as char));
}

/// `b"-7"`, `b"300"` => the exponent.
fn parse_exponent(b: &[u8]) -> i32 {
    let (sign, digits) = match b.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, b),
    };
    sign * digits
        .iter()
        .fold(0i32, |a, &c| a * 10 + (c.wrapping_sub(b'0') as i32))
}

/// `v => Display(v)` as a new string.
pub fn text(v: f64) -> String {
    let mut s = String::with_capacity(24);
    push(&mut s, v);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(v: f64) {
        assert_eq!(text(v), format!("{v}"), "bits {:#x}", v.to_bits());
    }

    #[test]
    fn special_values_match_display() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.5,
            1.5,
            10.0,
            100.0,
            123456.0,
            1e15,
            1e16,
            1e17,
            1e21,
            1e22,
            1e23,
            1e100,
            1e300,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1e-5,
            1e-6,
            1e-7,
            1.2345e-300,
            std::f64::consts::PI,
            -std::f64::consts::E,
            9007199254740993.0,
            0.30000000000000004,
            2.0f64.powi(60),
            2.0f64.powi(-60),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            same(v);
        }
        for k in -330..=310 {
            same(10f64.powi(k));
            same(-3.7 * 10f64.powi(k));
        }
    }

    #[test]
    fn ties_round_as_display_does() {
        // Exact short binary fractions: the shortest digits can tie (2^-24 = 5.9604644775390625e-8,
        // 267974754781290.625, 8388608 + 2^-10); Display takes the larger, Ryū the even one.
        same(f64::from_bits(0x42ee_7717_8229_0d54)); // 267974754781290.625
        same(8388608.0 + 2f64.powi(-10));
        for e in -1074..=1023 {
            for m in [
                1u64, 3, 5, 7, 9, 11, 13, 15, 17, 25, 99, 125, 255, 625, 1023, 4097, 65535,
            ] {
                let v = m as f64 * 2f64.powi(e);
                if v.is_finite() && v > 0.0 {
                    same(v);
                    same(-v);
                }
            }
        }
        for k in 0..200_000u64 {
            same(((1u64 << 52) | (k * 7919)) as f64 * 2f64.powi(-20));
            same((k * 104729 + 1) as f64 / 1024.0 + 8.0e6);
        }
    }

    #[test]
    fn random_bit_patterns_match_display() {
        // SplitMix64 over the whole f64 range (every exponent) and over ordinary magnitudes.
        let mut x = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        for _ in 0..500_000 {
            same(f64::from_bits(next()));
            let u = next();
            same((u >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((u % 13) as i32 - 6));
        }
    }
}
