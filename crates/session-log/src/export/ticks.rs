//! Axis ticks at "nice" numbers (1, 2 or 5 times a power of ten), Heckbert's labelling
//! algorithm (Graphics Gems, 1990).

fn nice(x: f64, round: bool) -> f64 {
    let exp = x.log10().floor();
    let f = x / 10f64.powf(exp);
    let nf = if round {
        if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        }
    } else if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nf * 10f64.powf(exp)
}

/// About `target` ticks covering `[lo, hi]`: returns `(axis_lo, axis_hi, step)` with
/// `axis_lo <= lo`, `axis_hi >= hi`, both multiples of `step`. A degenerate or non-finite
/// range is widened so that the axis always has extent.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (f64, f64, f64) {
    let (mut lo, mut hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    if hi - lo < f64::EPSILON * hi.abs().max(1.0) * 16.0 {
        let pad = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        lo -= pad;
        hi += pad;
    }
    let range = nice(hi - lo, false);
    let step = nice(range / (target.max(2) - 1) as f64, true);
    ((lo / step).floor() * step, (hi / step).ceil() * step, step)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        assert_eq!(nice_ticks(0.0, 7000.0, 5), (0.0, 8000.0, 2000.0));
        assert_eq!(nice_ticks(-40.0, 95.0, 5), (-50.0, 100.0, 50.0));
        assert_eq!(nice_ticks(0.0, 1.0, 5), (0.0, 1.0, 0.2));
        let (lo, hi, step) = nice_ticks(800.0, 800.0, 5);
        assert!(lo < 800.0 && hi > 800.0 && step > 0.0);
        assert_eq!(nice_ticks(f64::NAN, 3.0, 5), (0.0, 1.0, 0.2));
    }

    proptest::proptest! {
        #[test]
        fn ticks_always_cover_and_are_few(a in -1e9f64..1e9, b in -1e9f64..1e9) {
            let (lo, hi, step) = nice_ticks(a, b, 5);
            proptest::prop_assert!(step > 0.0);
            proptest::prop_assert!(lo <= a.min(b) && hi >= a.max(b));
            let n = ((hi - lo) / step).round();
            proptest::prop_assert!((1.0..=12.0).contains(&n), "{} ticks", n);
        }
    }
}
