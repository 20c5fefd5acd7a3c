//! The detection goals on the engine simulator (4 cylinders, 36-1, 3 % cycle-to-cycle variation,
//! 0.05 degree tooth error, 0.5 us timer), at idle where the debug build is fast enough; the
//! speed sweep is in `docs/misfire-performance.md` (`misfire-performance`).

use misfire::regulation::MisfireCode;
use misfire::{Detector, Profile, Q16_ONE};
use misfire_eval::{run, scenarios};

const LEARN: u32 = 100;

#[test]
fn healthy_engine_with_tooth_error_stays_healthy_after_learning() {
    let cfg = scenarios::goal_engine(800.0, 1.0, 11);
    let profile = run::learn(&cfg, LEARN).unwrap();
    assert!(profile.is_plausible());
    let o = run::score(&cfg, profile, LEARN, 600).unwrap();
    let (judged, pos, _, fp) = o.confusion();
    assert_eq!(pos, 0);
    assert!(judged > 2300, "{judged}");
    assert_eq!(fp, 0, "no healthy event flagged");
    assert_eq!(o.dtc, None);
    assert!(o.cusum_alarm_cycle.iter().all(Option::is_none));
    assert_eq!(o.emission_windows.len(), 1);
    assert!(o.emission_windows.iter().all(|(_, ex)| !ex));
    // The thesis's limiting probability with the profile's peak correction.
    let max = o.limiting.iter().cloned().fold(0.0, f64::max);
    assert!(max <= 0.25 + 0.1, "{:?}", o.limiting);
}

#[test]
fn without_the_profile_the_tooth_error_biases_the_thesis_states() {
    // The same engine through the identity profile: no correction of the peaks.
    let cfg = scenarios::goal_engine(800.0, 1.0, 11);
    let learned = run::learn(&cfg, LEARN).unwrap();
    let mut identity = Profile::identity(4, learned.metric_spread_ppm);
    identity.speed_mdeg_s = learned.speed_mdeg_s;
    let raw = run::score(&cfg, identity, LEARN, 600).unwrap();
    let corrected = run::score(&cfg, learned, LEARN, 600).unwrap();
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    assert!(
        max(&raw.limiting) > max(&corrected.limiting),
        "raw {:?} corrected {:?}",
        raw.limiting,
        corrected.limiting
    );
    assert!(learned.peak_q16.iter().any(|&q| q != Q16_ONE));
}

#[test]
fn one_percent_misfire_in_one_cylinder_is_isolated_in_one_1000_revolution_window() {
    let base = scenarios::goal_engine(800.0, 1.0, 5);
    let profile = run::learn(&base, LEARN).unwrap();
    // 1 % of all combustions = 4 % of cylinder 3's.
    let cfg = scenarios::with_misfire(base, 3, 0.04);
    let o = run::score(&cfg, profile, LEARN, 520).unwrap();
    let (_, pos, tp, fp) = o.confusion();
    assert!(pos >= 10, "{pos}");
    assert!(tp * 100 >= pos * 95, "{tp}/{pos}");
    assert_eq!(fp, 0);
    let (set, exceeded) = o.emission_windows[0];
    assert!(
        exceeded,
        "{set:?} tp {tp}/{pos}, suspended {}, windows {:?}",
        o.suspended_share(),
        o.emission_windows
    );
    assert_eq!(set.primary(), Some(MisfireCode::Cylinder(3)));
    assert_eq!(o.dtc, Some(MisfireCode::Cylinder(3)));
}

#[test]
fn continuous_misfire_is_isolated_within_20_cycles() {
    let base = scenarios::goal_engine(800.0, 1.0, 7);
    let profile = run::learn(&base, LEARN).unwrap();
    let cfg = scenarios::with_misfire(base, 2, 1.0);
    let o = run::score(&cfg, profile, LEARN, 40).unwrap();
    let alarm = o.cusum_alarm_cycle[1].expect("cylinder 2 alarmed");
    assert!(alarm <= 20, "{alarm}");
    for (c, a) in o.cusum_alarm_cycle.iter().enumerate() {
        if c != 1 {
            assert!(a.is_none(), "cylinder {} alarmed", c + 1);
        }
    }
    // Every judged cylinder-2 event is flagged, no other.
    let judged: Vec<_> = o.events.iter().filter(|e| !e.suspended).collect();
    assert!(judged.iter().all(|e| e.flagged == (e.cylinder == 2)));
}

#[test]
fn the_detector_learns_in_place_and_then_judges() {
    let cfg = scenarios::goal_engine(800.0, 1.0, 13);
    let out = run::simulate(&cfg, 2 * u64::from(LEARN) + 50).unwrap();
    let mut dc = run::detector_config(&cfg);
    dc.learn_cycles = LEARN;
    let mut d = Detector::new(dc, None).unwrap();
    assert!(d.learning());
    let verdicts = run::feed_all(&mut d, &out.events);
    assert!(!d.learning());
    assert!(verdicts > 150, "{verdicts}");
    assert_eq!(d.counts().1, &[0; 4]);
}
