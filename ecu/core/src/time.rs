//! Time conversions between the core's integer nanosecond timestamps and seconds (SI f64), in one place
//! instead of literal `1e9` / `1e-9` factors (issue 18 item 3). Conventions: timestamps are `i64` ns on
//! the recording's clock; durations and rates inside the filters are `f64` s.
//!
//! The rules are exactly those of the literals they replace, so no result moves:
//! - [`ns_to_s`]: `ns as f64 * 1e-9` (the cast is exact for |ns| below 2^53, about 104 days; the product
//!   with the double nearest 1e-9 can differ in the last bit from `ns as f64 / 1e9`, so the two are not
//!   interchanged);
//! - [`s_to_ns`]: `(s * 1e9).round() as i64`, rounded to the nearest ns, halves away from zero;
//! - [`s_to_ns_trunc`]: `(s * 1e9) as i64`, truncated toward zero (what configuration durations and hold
//!   times used; a `0.1` s hold is 100 000 000 ns either way, but `1.001` s gives 1 000 999 999 ns
//!   because `1.001 * 1e9` is just below 1.001e9 in binary).
//!
//! Casts saturate: NaN gives 0 and values beyond the `i64` range give `i64::MIN`/`i64::MAX` (Rust's `as`).

/// Nanoseconds per second.
pub const NS_PER_S: i64 = 1_000_000_000;

/// ns -> s: `ns as f64 * 1e-9`.
#[inline]
pub fn ns_to_s(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

/// s -> ns, rounded to the nearest ns (halves away from zero): `(s * 1e9).round() as i64`.
#[inline]
pub fn s_to_ns(s: f64) -> i64 {
    (s * 1e9).round() as i64
}

/// s -> ns, truncated toward zero: `(s * 1e9) as i64`.
#[inline]
pub fn s_to_ns_trunc(s: f64) -> i64 {
    (s * 1e9) as i64
}

/// The period of a rate, ns, rounded to the nearest ns: `(1e9 / hz).round() as i64` (10 Hz -> 100 000 000).
#[inline]
pub fn period_ns(hz: f64) -> i64 {
    (1e9 / hz).round() as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rules_of_the_literals() {
        assert_eq!(ns_to_s(1_500_000_000), 1.5);
        assert_eq!(ns_to_s(-10_000_000), -0.01);
        assert_eq!(s_to_ns(1.5), 1_500_000_000);
        assert_eq!(s_to_ns(1.001), 1_001_000_000);
        assert_eq!(s_to_ns_trunc(1.001), 1_000_999_999, "1.001 * 1e9 is below 1.001e9 in binary");
        assert_eq!(s_to_ns(-2.5e-9), -3, "halves away from zero");
        assert_eq!(s_to_ns_trunc(-2.5e-9), -2, "toward zero");
        assert_eq!(s_to_ns(f64::NAN), 0);
        assert_eq!(period_ns(10.0), 100_000_000);
        assert_eq!(period_ns(3.0), 333_333_333);
        assert_eq!(s_to_ns(1e300), i64::MAX);
        // a round trip of whole microseconds is exact
        for us in [-7_i64, 0, 1, 123_456_789] {
            assert_eq!(s_to_ns(ns_to_s(us * 1000)), us * 1000);
        }
    }
}
