use super::*;

fn cycle(seg: [u32; 4], peaks: [u32; 4]) -> CycleObservation<4> {
    CycleObservation {
        index: 0,
        peaks,
        segment_speeds: seg,
        tdc_time_ns: [0; 4],
        residual: [0; 4],
        state: None,
    }
}

fn banded_learner(speeds_rpm: &[u32], cycles_each: u32) -> Option<Profile<4>> {
    // Cylinder 2's window reads 1 % fast below 2500 rpm and 1 % slow above it.
    let total = speeds_rpm.len() as u32 * cycles_each;
    let mut l = ProfileLearner::<4>::new(4, total);
    let mut got = None;
    let mut index = 0;
    for &rpm in speeds_rpm {
        // A gap between the stretches: their first cycles have no predecessor.
        index += 1;
        for k in 0..cycles_each {
            let base = rpm * 6000 + 10 * k;
            let c2 = if rpm < 2500 {
                base + base / 100
            } else {
                base - base / 100
            };
            let seg = [base, c2, base, base];
            let op = OperatingPoint {
                speed_mdeg_s: base,
                load_log_q8: 9000,
            };
            let mut cyc = cycle(seg, seg);
            cyc.index = index;
            index += 1;
            got = l.add_cycle_at(&cyc, op).or(got);
        }
    }
    got
}

#[test]
fn log2_q8_is_monotone_and_close() {
    assert_eq!(log2_q8(0), 0);
    assert_eq!(log2_q8(1), 0);
    assert_eq!(log2_q8(2), 256);
    assert_eq!(log2_q8(3), 256 + 128);
    assert_eq!(log2_q8(1 << 40), 40 * 256);
    let mut last = 0;
    for x in (1..100_000u64).step_by(7) {
        let l = log2_q8(x);
        assert!(l >= last);
        last = l;
        let exact = (x as f64).log2() * 256.0;
        assert!((f64::from(l) - exact).abs() < 0.09 * 256.0, "{x}");
    }
}

#[test]
fn a_log_at_one_speed_gives_one_band_and_a_swing_gives_bands() {
    let one = banded_learner(&[1500], 200).unwrap();
    assert!(one.bands.is_none(), "one band: today's single set");
    let p = banded_learner(&[1500, 4000], 100).unwrap();
    let b = p.bands.expect("two bands learned");
    assert_eq!(b.learned_cells(), 2);
    let at = |rpm: u32| {
        p.segment_correction_at(OperatingPoint {
            speed_mdeg_s: rpm * 6000,
            load_log_q8: 9000,
        })
    };
    // Each band removes its own bias (centred: a 1 % fast window among four is 0.75 %
    // above the mean); the global set would be off by 0.75 % either way.
    let lo = at(1500)[1];
    let hi = at(4000)[1];
    assert!(
        (i64::from(lo) - i64::from(Q24_ONE - Q24_ONE / 400 * 3)).abs() < 4000,
        "{lo}"
    );
    assert!(
        (i64::from(hi) - i64::from(Q24_ONE + Q24_ONE / 400 * 3)).abs() < 4000,
        "{hi}"
    );
    // Between the learned bands the borrowed ones give a step at the midpoint of the two,
    // and the interpolation softens it; beyond them the outer band holds.
    assert_eq!(at(7000)[1], hi);
    assert_eq!(at(200)[1], lo);
    let mid = at(2900)[1];
    assert!(mid > lo && mid < hi, "{lo} {mid} {hi}");
}

#[test]
fn bands_select_interpolate_and_borrow() {
    let mut b = Bands::<2>::centred_on(5000);
    assert_eq!(b.load_base_q8, 5000 - 2 * DEFAULT_LOAD_STEP_Q8);
    let op = |rpm: u32, load: u16| OperatingPoint {
        speed_mdeg_s: rpm * 6000,
        load_log_q8: load,
    };
    // Speed band i spans [500 i, 500 (i + 1)) rpm; load band j is centred on base + j step.
    assert_eq!(b.cell_of(op(1600, 5000)), (3, 2));
    assert_eq!(b.cell_of(op(1740, 5000 + 64)), (3, 3));
    assert_eq!(b.cell_of(op(20_000, 0)), (SPEED_BANDS - 1, 0));
    b.cycles[3][2] = MIN_BAND_CYCLES;
    b.segment_q24[3][2] = [Q24_ONE + 1000, Q24_ONE];
    b.cycles[5][2] = MIN_BAND_CYCLES + 10;
    b.segment_q24[5][2] = [Q24_ONE + 3000, Q24_ONE];
    b.cycles[4][2] = MIN_BAND_CYCLES - 1;
    b.segment_q24[4][2] = [Q24_ONE + 99_999, Q24_ONE];
    b.borrow(&[Q24_ONE; 2]);
    // The thin band borrows from the nearest learned one (a tie: the one with more cycles).
    assert_eq!(b.cycles[4][2], 0);
    assert_eq!(b.segment_q24[4][2][0], Q24_ONE + 3000);
    assert_eq!(b.segment_q24[0][0][0], Q24_ONE + 1000);
    assert_eq!(b.segment_q24[15][4][0], Q24_ONE + 3000);
    assert_eq!(b.learned_cells(), 2);
    // At a centre the cell's own factors; between two centres the linear blend.
    assert_eq!(b.correction_at(op(1750, 5000), 2)[0], Q24_ONE + 1000);
    let q = b.correction_at(op(2000, 5000), 2)[0];
    assert_eq!(q, Q24_ONE + 2000);
    assert!(b.is_plausible(2));
    // No learned cell at all: the global set everywhere.
    let mut e = Bands::<2>::centred_on(0);
    e.borrow(&[Q24_ONE + 7, Q24_ONE - 7]);
    assert_eq!(
        e.correction_at(op(3000, 100), 2),
        [Q24_ONE + 7, Q24_ONE - 7]
    );
}

#[test]
fn the_load_proxy_is_the_mean_energy_swing() {
    let mut l = LoadProxy::default();
    l.on_stroke(0, 110, 90, 100);
    l.on_stroke(1, 130, 70, 100);
    assert_eq!(l.load_log_q8(), log2_q8(4000));
    l.on_stroke(0, 101, 99, 100);
    assert_eq!(l.load_log_q8(), log2_q8(200));
}

#[test]
fn a_fixed_window_bias_is_learned_and_removed() {
    let mut l = ProfileLearner::<4>::new(4, 10);
    let mut got = None;
    for k in 0..10u32 {
        // cylinder 2's window is 1 % long (it reads 1 % fast), cylinder 4's 1 % short.
        let base = 4_800_000 + 1000 * k;
        let seg = [base, base + base / 100, base, base - base / 100];
        got = l.add_cycle(&cycle(seg, seg));
    }
    let p = got.expect("learned after 10 cycles");
    let base = 5_000_000;
    let seg = [base, base + base / 100, base, base - base / 100];
    let corrected: [u32; 4] =
        core::array::from_fn(|c| Profile::<4>::apply_q24(seg[c], p.segment_q24[c]));
    for c in 0..4 {
        assert!(
            (corrected[c] as i64 - base as i64).abs() < 200,
            "{corrected:?}"
        );
    }
    assert!(p.is_plausible());
    assert_eq!(p.cycles, 10);
    // The spread needs cycles * cylinders deviations; it is read from the lower quartile
    // (2.505 q25, the mean absolute deviation of a normal law with that quartile), so a
    // quarter of outliers does not move it.
    for k in 0..39u32 {
        let d = if k % 4 == 0 { 50_000 } else { 100 };
        assert!(l.add_metric_deviation(d).is_none());
    }
    let spread = l.add_metric_deviation(100).unwrap().metric_spread_ppm;
    assert!((230..=270).contains(&spread), "{spread}");
}

#[test]
fn spread_bins_cover_every_value_in_order() {
    let mut last = 0;
    for x in [0u32, 1, 3, 4, 5, 7, 8, 100, 1000, 65_535, 1 << 20, u32::MAX] {
        let b = spread_bin(x);
        assert!(b >= last && b < SPREAD_BINS, "{x} -> {b}");
        last = b;
    }
    for x in [10u32, 100, 1000, 12_345] {
        let mid = spread_bin_mid(spread_bin(x));
        assert!(mid * 10 >= x * 8 && mid * 10 <= x * 12, "{x}: {mid}");
    }
}

#[test]
fn zero_speeds_are_skipped_and_implausible_profiles_detected() {
    let mut l = ProfileLearner::<4>::new(4, 1);
    assert!(l.add_cycle(&cycle([0, 1, 1, 1], [1, 1, 1, 1])).is_none());
    assert!(l.corrections().is_none());
    let p = l.add_cycle(&cycle([1, 1, 1, 10], [1, 1, 1, 1])).unwrap();
    assert!(!p.is_plausible());
    assert!(Profile::<4>::identity(4, 0).is_plausible());
    assert!(!Profile::<4>::identity(0, 0).is_plausible());
}

/// A learner fed `cycles` cycles whose cylinder-2 window wanders: independent noise of
/// `sigma_ppm` per cycle, or the same noise held for `hold` cycles at a time (a speed that
/// wanders over several cycles, as under an idle governor).
fn noisy_learner(cycles: u32, sigma_ppm: i64, hold: u32) -> Profile<4> {
    let mut l = ProfileLearner::<4>::new(4, cycles);
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut noise = 0i64;
    let mut got = None;
    for k in 0..cycles {
        if k % hold == 0 {
            // Uniform on +-sqrt(3) sigma: one sigma of spread.
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x % 2001) as i64 - 1000;
            noise = u * sigma_ppm * 1732 / 1_000_000;
        }
        let base = 4_800_000i64;
        let c2 = base + base * noise / 1_000_000;
        let seg = [base as u32, c2 as u32, base as u32, base as u32];
        let mut cyc = cycle(seg, seg);
        cyc.index = k;
        got = l.add_cycle(&cyc).or(got);
    }
    got.expect("learned")
}

#[test]
fn the_corrections_error_is_the_spread_over_the_root_of_the_cycles() {
    // Cylinder 2's ratio varies by 4000 ppm (1 sigma) and moves the cycle's mean by a quarter
    // of that: its ratio to the mean varies by 3000 ppm. 1024 independent cycles: 94 ppm.
    let p = noisy_learner(1024, 4000, 1);
    let e = p.correction_error_ppm;
    assert!((60..=130).contains(&e), "{e}");
    // Too few batches: unknown, and the bound falls back to the metric's spread.
    let short = noisy_learner(64, 4000, 1);
    assert_eq!(short.correction_error_ppm, 0);
    let mut with_spread = short;
    with_spread.metric_spread_ppm = 8000;
    assert_eq!(with_spread.correction_error_bound_ppm(), 8000 * 2925 / 8000);
}

#[test]
fn a_wandering_speed_makes_the_corrections_less_certain() {
    // The same spread held for 8 cycles at a time: the mean of 1024 cycles is known only as
    // well as that of 128 independent ones, sqrt 8 times worse; batch means see it.
    let independent = noisy_learner(1024, 4000, 1).correction_error_ppm;
    let held = noisy_learner(1024, 4000, 8).correction_error_ppm;
    assert!(held > 2 * independent, "{held} vs {independent}");
    let p = noisy_learner(1024, 4000, 8);
    assert_eq!(
        p.correction_error_bound_ppm(),
        (u64::from(held) * 4667 / 1000) as u32
    );
}

#[test]
fn a_profile_covers_the_speeds_it_was_learned_near() {
    let mut p = Profile::<4>::identity(4, 1000);
    assert!(
        p.covers_speed(6000 * 6000),
        "the identity has no learning speed"
    );
    p.speed_mdeg_s = 800 * 6000;
    assert!(p.covers_speed(1200 * 6000));
    assert!(!p.covers_speed(2500 * 6000));
    p.speed_mdeg_s = 4000 * 6000;
    assert!(p.covers_speed(4900 * 6000), "a quarter of 4000 rpm");
    assert!(!p.covers_speed(5100 * 6000));
    // Bands learned at 1000 and 2000 rpm: 500 to 2500 rpm is covered, 4000 rpm is not.
    let b = banded_learner(&[1000, 2000], 200).expect("learned");
    assert!(b.bands.is_some());
    assert!(b.covers_speed(2400 * 6000));
    assert!(!b.covers_speed(4000 * 6000));
}
