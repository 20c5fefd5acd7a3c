//! Property tests of part 2: the detector, classifier and regulation machine never
//! panic on arbitrary input and keep their invariants.

use misfire::regulation::{CodeSet, RegulationConfig, RegulationMonitor};
use misfire::{
    Channel, ClassifierConfig, Detector, DetectorConfig, EventClassifier, MonitorConfig, Profile,
    StrokeObservation, ToothEvent, Wheel,
};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn detector_never_panics_and_counts_stay_consistent(
        cylinders in 1u8..=12,
        profile in any::<bool>(),
        events in proptest::collection::vec((0u64..5_000_000, 0u8..16), 0..800),
    ) {
        let order: Vec<u8> = (1..=cylinders).collect();
        let mc = MonitorConfig::<12>::new(cylinders, Wheel::W36_1, 90_000).with_firing_order(&order);
        let mut dc = DetectorConfig::new(mc);
        dc.learn_cycles = 2;
        let p = profile.then(|| Profile::identity(cylinders, 500));
        let mut d = Detector::new(dc, p).unwrap();
        let mut t = 0u64;
        for (dt, ch) in events {
            t += dt;
            let channel = match ch {
                0..=12 => Channel::Crank,
                13 => Channel::Cam,
                n => Channel::Ignition(n - 13),
            };
            let _ = d.handle(ToothEvent { time_ns: t, channel });
        }
        let (judged, flagged) = d.counts();
        for i in 0..12 {
            prop_assert!(flagged[i] <= judged[i]);
        }
        let trip: u32 = d.regulation().trip_counts().iter().map(|&c| u32::from(c)).sum();
        prop_assert!(trip <= flagged.iter().sum::<u32>());
    }

    #[test]
    fn classifier_never_panics_on_arbitrary_strokes(
        strokes in proptest::collection::vec(
            (any::<u8>(), any::<u8>(), any::<u64>(), any::<u64>(), any::<u32>()), 0..300),
    ) {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        for (cyl, pos, start, end, speed) in strokes {
            let s = StrokeObservation {
                cylinder: cyl % 6,
                position: pos % 6,
                tdc_time_ns: start,
                start_time_ns: start,
                end_time_ns: end,
                max_speed: speed,
                min_speed: speed,
                segment_speed: speed,
                teeth: 1,
            };
            let v = c.on_stroke(&s);
            prop_assert!(!(v.misfire && v.suspended));
        }
    }

    #[test]
    fn ninety_ten_rule_names_one_cylinder_or_p0300(counts in proptest::collection::vec(0u16..500, 1..12)) {
        let s = CodeSet::from_counts(&counts);
        let total: u32 = counts.iter().map(|&c| u32::from(c)).sum();
        if total == 0 {
            prop_assert!(s.primary().is_none());
        } else if s.multiple {
            prop_assert!(counts.iter().all(|&c| u32::from(c) * 10 < total * 9));
        } else {
            prop_assert_eq!(s.cylinders.count_ones(), 1);
        }
    }

    #[test]
    fn regulation_never_panics_and_windows_hold_their_counts(
        events in proptest::collection::vec((0u8..14, any::<bool>(), 0u8..200), 0..3000),
    ) {
        let mut m = RegulationMonitor::<4>::new(RegulationConfig::new(4));
        for (cyl, mis, op) in events {
            if op == 0 {
                m.end_trip();
            } else {
                let _ = m.on_event(cyl, mis);
            }
            if let Some(w) = m.last_catalyst_window() {
                prop_assert_eq!(w.events, 400);
                prop_assert!(w.misfires.iter().map(|&x| u32::from(x)).sum::<u32>() <= 400);
            }
            for mid in 0xA0..=0xAE {
                let _ = m.mode06(mid);
            }
        }
    }
}
