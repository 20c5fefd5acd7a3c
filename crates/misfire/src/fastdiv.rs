//! Exact 64-bit divisions built on the 32-bit hardware divide (`UDIV` on a Cortex-M3).
//!
//! The generic 64-bit division of the compiler's runtime (`__aeabi_uldivmod`) costs about a
//! hundred instructions on an M3; the monitor's per-stroke divisions all have a divisor or a
//! quotient that fits in 32 bits most of the time, which two 32-bit hardware divisions of
//! 16-bit digits solve exactly (Hacker's Delight, `divlu`; `divDU` for a wide divisor).
//! Every function returns exactly what the `/` operator returns (tests and property tests
//! below); on a 64-bit host they are plain `/`.

/// `(hi * 2^32 + lo) / v` for `hi < v` (so the quotient fits in 32 bits), with two 32-bit
/// divisions of 16-bit digits.
#[inline]
fn div_2by1(hi: u32, lo: u32, v: u32) -> u32 {
    const B: u32 = 1 << 16;
    let s = v.leading_zeros();
    let v = v << s;
    let (vn1, vn0) = (v >> 16, v & 0xffff);
    let un32 = if s == 0 {
        hi
    } else {
        (hi << s) | (lo >> (32 - s))
    };
    let un10 = lo << s;
    let (un1, un0) = (un10 >> 16, un10 & 0xffff);
    let mut q1 = un32 / vn1;
    let mut rhat = un32 - q1 * vn1;
    while q1 >= B || q1 * vn0 > B * rhat + un1 {
        q1 -= 1;
        rhat += vn1;
        if rhat >= B {
            break;
        }
    }
    let un21 = un32
        .wrapping_mul(B)
        .wrapping_add(un1)
        .wrapping_sub(q1.wrapping_mul(v));
    let mut q0 = un21 / vn1;
    let mut rhat = un21 - q0 * vn1;
    while q0 >= B || q0 * vn0 > B * rhat + un0 {
        q0 -= 1;
        rhat += vn1;
        if rhat >= B {
            break;
        }
    }
    (q1 << 16) | q0
}

/// `n / d` (`d > 0`), exact: `/` on a 64-bit target, [`div_u64_u32_soft`] otherwise.
#[inline]
pub(crate) fn div_u64_u32(n: u64, d: u32) -> u64 {
    if cfg!(target_pointer_width = "64") {
        n / u64::from(d)
    } else {
        div_u64_u32_soft(n, d)
    }
}

/// `n / d` (`d > 0`), exact, with 32-bit divisions only.
#[inline]
fn div_u64_u32_soft(n: u64, d: u32) -> u64 {
    let (hi, lo) = ((n >> 32) as u32, n as u32);
    if hi == 0 {
        return u64::from(lo / d);
    }
    if hi < d {
        return u64::from(div_2by1(hi, lo, d));
    }
    let q1 = hi / d;
    let k = hi - q1 * d;
    (u64::from(q1) << 32) | u64::from(div_2by1(k, lo, d))
}

/// `n / d` (`d > 0`), exact: `/` on a 64-bit target, [`div_u64_soft`] otherwise.
#[inline]
pub(crate) fn div_u64(n: u64, d: u64) -> u64 {
    if cfg!(target_pointer_width = "64") {
        n / d
    } else {
        div_u64_soft(n, d)
    }
}

/// `n / d` (`d > 0`), exact, with 32-bit divisions only.
#[inline]
fn div_u64_soft(n: u64, d: u64) -> u64 {
    if d >> 32 == 0 {
        return div_u64_u32_soft(n, d as u32);
    }
    // A divisor of 33 bits or more: the quotient fits in 32 bits. Estimate it from the
    // divisor's top 32 bits (normalised) and correct by one (Hacker's Delight, divDU).
    let s = ((d >> 32) as u32).leading_zeros();
    let v1 = ((d << s) >> 32) as u32;
    let u1 = n >> 1;
    let q1 = div_2by1((u1 >> 32) as u32, u1 as u32, v1);
    let mut q0 = ((u64::from(q1) << s) >> 31).saturating_sub(1);
    if n - q0 * d >= d {
        q0 += 1;
    }
    q0
}

/// `n / d` for `d > 0` (Rust's truncating signed division), exact.
#[inline]
pub(crate) fn div_i64_u32(n: i64, d: u32) -> i64 {
    // `i64::MIN / 1`: the magnitude 2^63 wraps to `i64::MIN`, which is the quotient.
    let q = div_u64_u32(n.unsigned_abs(), d) as i64;
    if n < 0 { q.wrapping_neg() } else { q }
}

/// `n / d` for `d > 0` (Rust's truncating signed division), exact.
#[inline]
pub(crate) fn div_i64(n: i64, d: i64) -> i64 {
    debug_assert!(d > 0);
    let q = div_u64(n.unsigned_abs(), d as u64) as i64;
    if n < 0 { q.wrapping_neg() } else { q }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn edge_cases_are_exact() {
        let ns = [
            0u64,
            1,
            u64::from(u32::MAX),
            1 << 32,
            (1 << 32) + 1,
            u64::MAX,
            u64::MAX - 1,
            720_000 * 1_000_000_000,
            0x8000_0000_0000_0000,
            0x7fff_ffff_ffff_ffff,
        ];
        let ds = [
            1u64,
            2,
            3,
            4000,
            65_535,
            65_536,
            65_537,
            360_000,
            u64::from(u32::MAX),
            1 << 32,
            (1 << 32) + 1,
            u64::MAX,
            0x8000_0000_0000_0000,
            0x1_0000_ffff,
        ];
        for &n in &ns {
            for &d in &ds {
                assert_eq!(div_u64_soft(n, d), n / d, "{n} / {d}");
                if let Ok(d32) = u32::try_from(d) {
                    assert_eq!(div_u64_u32_soft(n, d32), n / d, "{n} / {d}");
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        #[test]
        fn u64_by_u32_is_exact(n in any::<u64>(), d in 1u32..) {
            prop_assert_eq!(div_u64_u32_soft(n, d), n / u64::from(d));
            prop_assert_eq!(div_u64_u32(n, d), n / u64::from(d));
        }

        #[test]
        fn u64_by_u64_is_exact(n in any::<u64>(), d in 1u64..) {
            prop_assert_eq!(div_u64_soft(n, d), n / d);
        }

        #[test]
        fn u64_by_small_u64_is_exact(n in any::<u64>(), d in 1u64..(1 << 40)) {
            prop_assert_eq!(div_u64_soft(n, d), n / d);
            prop_assert_eq!(div_u64(n, d), n / d);
        }

        #[test]
        fn i64_by_i64_truncates_like_the_operator(n in any::<i64>(), d in 1i64..) {
            prop_assert_eq!(div_i64(n, d), n / d);
            let q = div_u64_soft(n.unsigned_abs(), d as u64) as i64;
            prop_assert_eq!(if n < 0 { q.wrapping_neg() } else { q }, n / d);
        }

        #[test]
        fn i64_by_u32_truncates_like_the_operator(n in any::<i64>(), d in 1u32..) {
            prop_assert_eq!(div_i64_u32(n, d), n / i64::from(d));
        }
    }
}
