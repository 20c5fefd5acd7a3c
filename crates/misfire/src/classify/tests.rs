//! Tests of the per-event classifier.

extern crate std;
use super::*;
use std::vec::Vec;

fn stroke(k: u64, n: u8, speed: u32) -> StrokeObservation {
    StrokeObservation {
        cylinder: (k % u64::from(n)) as u8 + 1,
        position: (k % u64::from(n)) as u8,
        // 180 deg at 4800 deg/s.
        tdc_time_ns: k * 37_500_000,
        start_time_ns: k * 37_500_000,
        end_time_ns: (k + 1) * 37_500_000,
        max_speed: speed,
        min_speed: speed,
        segment_speed: speed,
        teeth: 9,
    }
}

#[test]
fn the_metric_is_the_relative_energy_change() {
    assert_eq!(energy_change_ppm(1_010_000, 1_000_000), Some(20_100));
    assert_eq!(energy_change_ppm(990_000, 1_000_000), Some(-19_900));
    assert_eq!(energy_change_ppm(5, 999), None);
    assert!(energy_change_ppm(u32::MAX, 1000).is_some());
}

#[test]
fn nothing_is_judged_without_a_profile() {
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    for k in 0..20 {
        let v = c.on_stroke(&stroke(k, 4, 4_800_000));
        assert!(v.suspended && !v.misfire);
    }
    assert_eq!(c.gate(), Gate::Unlearned);
}

#[test]
fn a_slow_stroke_is_flagged_and_its_recovery_is_not_rough_road() {
    // The dispersion rule is off: this test's five-level noise pattern has a median
    // absolute deviation far below its extremes (most deviations are zero).
    let cfg = ClassifierConfig {
        rough_activity_x10: 0,
        ..ClassifierConfig::default()
    };
    let mut c = EventClassifier::<4>::new(4, cfg);
    c.set_profile(Profile::identity(4, 300));
    let mut flagged = 0;
    for k in 0..400u64 {
        // +-0.02 % noise pattern; cylinder 3 (k % 4 == 2) loses 1 % speed every 10th cycle,
        // and the crank recovers half of it in the next stroke, the rest in the one after.
        let mut s = 4_800_000 + ((k * 7919) % 5) as u32 * 200;
        let misfire = k % 40 == 2;
        if misfire {
            s -= 48_000;
        } else if k % 40 == 3 {
            s -= 24_000;
        }
        let v = c.on_stroke(&stroke(k, 4, s));
        if k >= 8 {
            assert!(!v.suspended, "{k}: {v:?} {:?}", c.gate());
            assert_eq!(v.misfire, misfire, "{k}: {v:?}");
        }
        flagged += u32::from(v.misfire);
    }
    // The first misfire (k = 2) falls in the first cycle, before a median is known.
    assert_eq!(flagged, 9);
}

/// Runs strokes whose speed level drops by `loss[k]` ppm (of the level) at stroke `k`, on
/// top of a small fixed noise pattern; returns the flagged strokes.
fn flags_of(c: &mut EventClassifier<4>, losses: &[(u64, u32)], strokes: u64) -> Vec<u64> {
    let mut level = 4_800_000u64;
    let mut out = Vec::new();
    for k in 0..strokes {
        for &(at, ppm) in losses {
            if at == k {
                level -= level * u64::from(ppm) / 1_000_000;
            }
        }
        let s = level as u32 + ((k * 7919) % 5) as u32 * 100;
        if c.on_stroke(&stroke(k, 4, s)).misfire {
            out.push(k);
        }
    }
    out
}

#[test]
fn a_misfire_spilling_into_the_next_window_flags_one_stroke_and_two_in_a_row_flag_two() {
    let cfg = ClassifierConfig {
        rough_activity_x10: 0,
        ..ClassifierConfig::default()
    };
    let mut c = EventClassifier::<4>::new(4, cfg);
    c.set_profile(Profile::identity(4, 300));
    // Cylinder 3 (position 2) misfires every 10th cycle: its window loses 0.5 % of the
    // speed, the next window (cylinder 4) 0.3 % more (60 % of the loss spills into it,
    // more than the one half a fixed rule would allow).
    let mut losses = Vec::new();
    for i in 1..40u64 {
        losses.push((i * 40 + 2, 5_000));
        losses.push((i * 40 + 3, 3_000));
    }
    // Then cylinders 3 and 4 both misfire, once: 0.5 % each plus the spill.
    losses.push((1_642, 5_000));
    losses.push((1_643, 3_000 + 5_000));
    let flags = flags_of(&mut c, &losses, 1_700);
    let spill_flags: Vec<_> = flags
        .iter()
        .filter(|&&k| k % 40 == 3 && k < 1_600)
        .collect();
    assert!(
        spill_flags.iter().all(|&&k| k < 200),
        "spill flagged after learning: {spill_flags:?} (r = {:?}/256)",
        c.spill_q8(3)
    );
    let r = c.spill_q8(3).unwrap_or(0);
    assert!((140..=170).contains(&r), "{r}");
    let misfires = flags.iter().filter(|&&k| k % 40 == 2 && k < 1_600).count();
    assert_eq!(misfires, 39, "{flags:?}");
    assert!(
        flags.contains(&1_642) && flags.contains(&1_643),
        "{flags:?}"
    );
}

#[test]
fn two_dead_cylinders_are_flagged_every_cycle_and_their_rebounds_are_no_rough_road() {
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    c.set_profile(Profile::identity(4, 300));
    // Cylinders 1 and 3 (positions 0 and 2) dead: their windows 1 % slow, and the strokes
    // after them win the whole loss back at once.
    let mut flagged = [0u32; 4];
    let mut judged = 0;
    for k in 0..400u64 {
        let s = 4_800_000 - if k % 2 == 0 { 48_000 } else { 0 } + ((k * 7919) % 5) as u32 * 100;
        let v = c.on_stroke(&stroke(k, 4, s));
        // The first cycles' rebounds are not yet known to repeat: a rough-road hold.
        if k >= 80 {
            judged += u32::from(!v.suspended);
            flagged[usize::from(v.cylinder) - 1] += u32::from(v.misfire);
        }
    }
    assert_eq!(judged, 320, "{:?}", c.gate());
    assert_eq!(flagged, [80, 0, 80, 0]);
}

#[test]
fn without_combustion_variation_the_ringing_after_a_misfire_is_not_one() {
    let cfg = ClassifierConfig {
        rough_activity_x10: 0,
        rough_x10: 0,
        ..ClassifierConfig::default()
    };
    let mut c = EventClassifier::<4>::new(4, cfg);
    c.set_profile(Profile::identity(4, 30));
    // A 2 % misfire of cylinder 3 every 10th cycle, and the crank's answer: the strokes two
    // and three later lose 0.1 % each (a twentieth of the misfire, far above the spread of
    // an engine without combustion variation).
    let mut losses = Vec::new();
    for i in 1..40u64 {
        losses.push((i * 40 + 2, 20_000));
        losses.push((i * 40 + 4, 1_000));
        losses.push((i * 40 + 5, 1_000));
    }
    let flags = flags_of(&mut c, &losses, 1_600);
    assert!(flags.iter().all(|k| k % 40 == 2), "{flags:?}");
    assert_eq!(flags.len(), 39, "{flags:?}");
}

#[test]
fn an_unexplained_speed_jump_suspends_counting() {
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    c.set_profile(Profile::identity(4, 300));
    for k in 0..40u64 {
        c.on_stroke(&stroke(k, 4, 4_800_000));
    }
    let v = c.on_stroke(&stroke(40, 4, 4_900_000));
    assert!(v.suspended && !v.misfire);
    assert_eq!(c.gate(), Gate::RoughRoad);
    // Held for six cycles, then judging again.
    for k in 41..65u64 {
        assert!(c.on_stroke(&stroke(k, 4, 4_900_000)).suspended);
    }
    assert!(!c.on_stroke(&stroke(65, 4, 4_900_000)).suspended);
}

#[test]
fn scattered_mid_sized_deviations_suspend_counting() {
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    c.set_profile(Profile::identity(4, 300));
    for k in 0..40u64 {
        c.on_stroke(&stroke(k, 4, 4_800_000));
    }
    let thr = c.threshold_ppm();
    // Two strokes each losing about half a threshold of energy (a load bump, no misfire:
    // neither passes the threshold), one cycle apart: the second suspends counting.
    let dip = 4_800_000 - (4_800_000u64 * u64::from(thr) / 2 / 2_000_000) as u32;
    let v = c.on_stroke(&stroke(40, 4, dip));
    assert!(!v.suspended && !v.misfire, "{v:?}");
    for k in 41..44u64 {
        c.on_stroke(&stroke(k, 4, 4_800_000));
    }
    let v = c.on_stroke(&stroke(44, 4, dip));
    assert!(v.suspended && !v.misfire, "{v:?}");
    assert_eq!(c.gate(), Gate::RoughRoad);
}

#[test]
fn an_external_rough_road_suspends_counting_and_holds_after() {
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    c.set_profile(Profile::identity(4, 300));
    for k in 0..20u64 {
        c.on_stroke(&stroke(k, 4, 4_800_000));
    }
    c.set_rough_road(true);
    assert!(c.rough_road_reported());
    for k in 20..40u64 {
        // Even a deep dip is not judged.
        let v = c.on_stroke(&stroke(k, 4, if k == 30 { 4_000_000 } else { 4_800_000 }));
        assert!(v.suspended && !v.misfire);
    }
    c.set_rough_road(false);
    for k in 40..64u64 {
        assert!(c.on_stroke(&stroke(k, 4, 4_800_000)).suspended, "{k}");
    }
    assert!(!c.on_stroke(&stroke(64, 4, 4_800_000)).suspended);
}

#[test]
fn the_noise_floor_follows_the_window_duration() {
    // 0.5 us timer, 18 edges: 5 ms window (6000 rpm, 180 deg) ~ 67 ppm, 8 times shorter
    // windows 8 times more.
    let q = quantisation_noise_ppm(500, 18, 5_000_000);
    assert!((66..=68).contains(&q), "{q}");
    let q8 = quantisation_noise_ppm(500, 18, 625_000);
    assert!((8 * q..=8 * q + 8).contains(&q8), "{q8}");
    assert_eq!(quantisation_noise_ppm(500, 0, 1), 0);
    assert_eq!(quantisation_noise_ppm(500, 18, 0), 0);
    assert_eq!(isqrt(0), 0);
    assert_eq!(isqrt(99), 9);
    assert_eq!(isqrt(1 << 40), 1 << 20);
    // The classifier's threshold is at least 8 sigma of it.
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    c.set_profile(Profile::identity(4, 1));
    let mut s = stroke(0, 4, 36_000_000);
    s.teeth = 18;
    s.end_time_ns = s.start_time_ns + 5_000_000;
    assert_eq!(q, 66);
    c.on_stroke(&s);
    assert_eq!(c.threshold_ppm(), 8 * q);
}

#[test]
fn a_gap_in_the_strokes_refills_before_judging() {
    let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
    c.set_profile(Profile::identity(4, 300));
    for k in 0..20u64 {
        c.on_stroke(&stroke(k, 4, 4_800_000));
    }
    assert_eq!(c.gate(), Gate::Open);
    // Stroke 21 is missing (sync loss): 22 does not follow, so it has no metric; 23 - 30
    // give eight metrics (two cycles), and 30 is the first judged again.
    for k in 22..30u64 {
        assert!(c.on_stroke(&stroke(k, 4, 4_800_000)).suspended, "{k}");
    }
    assert!(!c.on_stroke(&stroke(30, 4, 4_800_000)).suspended);
}

#[test]
fn a_profile_spread_is_carried_to_the_speed_of_the_first_stroke() {
    // Learned at 2000 rpm (12 000 000 mdeg/s) with a spread of 1000 ppm: at 800 rpm the
    // metric's spread is (2000 / 800)^2 = 6.25 times as large, so is the threshold.
    let mut p = crate::profile::Profile::<4>::identity(4, 1000);
    p.speed_mdeg_s = 12_000_000;
    let mut at_learned = EventClassifier::<4>::new(4, ClassifierConfig::default());
    at_learned.set_profile(p);
    at_learned.on_stroke(&stroke(0, 4, 12_000_000));
    let mut slower = EventClassifier::<4>::new(4, ClassifierConfig::default());
    slower.set_profile(p);
    slower.on_stroke(&stroke(0, 4, 4_800_000));
    let (t0, t1) = (at_learned.threshold_ppm(), slower.threshold_ppm());
    assert!(t1 * 100 >= t0 * 600 && t1 * 100 <= t0 * 650, "{t0} -> {t1}");
    // Once only: the running spread follows from there.
    let before = slower.threshold_ppm();
    slower.on_stroke(&stroke(1, 4, 2_400_000));
    assert!(slower.threshold_ppm() <= before, "not scaled again");
    // A profile with no learning speed (learned in place) keeps its spread.
    let mut q = EventClassifier::<4>::new(4, ClassifierConfig::default());
    q.set_profile(crate::profile::Profile::<4>::identity(4, 1000));
    q.on_stroke(&stroke(0, 4, 4_800_000));
    assert_eq!(q.threshold_ppm(), at_learned.threshold_ppm());
}
