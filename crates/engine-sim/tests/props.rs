//! Property tests: any valid configuration yields a well-formed, deterministic stream.

use engine_sim::{CylinderFault, Dynamics, EngineConfig, FiringOrder, simulate};
use misfire::{Channel, Wheel};
use proptest::prelude::*;

/// `cfg` with its first `n` cylinders given the faults (misfire probability, gain).
fn with_faults(mut cfg: EngineConfig, faults: Vec<(f64, f64)>, n: u8) -> EngineConfig {
    for (i, (p, g)) in faults.into_iter().take(usize::from(n)).enumerate() {
        cfg.faults[i] = CylinderFault {
            misfire_probability: p,
            gain: g,
        };
    }
    cfg
}

fn config() -> impl Strategy<Value = EngineConfig> {
    (
        prop::sample::select(vec![3u8, 4, 5, 6, 8]),
        prop::sample::select(vec!["12+1", "36-1", "60-2", "24-1"]),
        600.0f64..7000.0,
        any::<u64>(),
        prop::collection::vec((0.0f64..=1.0, 0.5f64..=1.0), 8),
        0.0f64..720.0,
        1.0f64..359.0,
    )
        .prop_map(|(n, wheel, rpm, seed, faults, tdc, cam)| {
            let mut cfg = EngineConfig::new(
                FiringOrder::common(n).unwrap(),
                Wheel::parse(wheel).unwrap(),
                rpm,
            );
            cfg.seed = seed;
            cfg.tdc_offset_deg = tdc;
            cfg.cam_before_deg = cam;
            cfg.ignition_advance_deg = Some(12.0);
            with_faults(cfg, faults, n)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn stream_is_well_formed(cfg in config()) {
        let out = simulate(&cfg, 3).unwrap();
        prop_assert!(out.events.windows(2).all(|w| w[0].time_ns <= w[1].time_ns));
        let cams = out.events.iter().filter(|e| e.channel == Channel::Cam).count();
        prop_assert_eq!(cams, 3);
        let teeth = out.events.iter().filter(|e| e.channel == Channel::Crank).count();
        let per_cycle = 2 * usize::from(cfg.wheel.teeth());
        prop_assert!(teeth >= 3 * per_cycle && teeth <= 4 * per_cycle);
        let n = cfg.cylinders();
        prop_assert_eq!(out.combustions.iter().filter(|c| c.cycle >= 0 && c.cycle < 2).count(), 2 * n);
        for c in &out.combustions {
            let f = cfg.faults[usize::from(c.cylinder) - 1];
            if f.misfire_probability == 0.0 { prop_assert!(!c.misfire); }
            if f.misfire_probability == 1.0 { prop_assert!(c.misfire); }
        }
        prop_assert_eq!(simulate(&cfg, 3).unwrap(), out);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The fuzz target's entry point on arbitrary bytes: an error or a run, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(data in prop::collection::vec(any::<u8>(), 0..96)) {
        let _ = engine_sim::fuzzing::run_bytes(&data);
    }

    /// Text firing orders: accepted ones are permutations and print back the same.
    #[test]
    fn firing_order_text_round_trips(s in "[0-9,-]{0,24}") {
        if let Ok(f) = FiringOrder::parse(&s) {
            let mut v = f.as_slice().to_vec();
            v.sort();
            prop_assert_eq!(v, (1..=f.cylinders() as u8).collect::<Vec<_>>());
            prop_assert_eq!(FiringOrder::parse(&f.to_string()), Ok(f));
        }
    }

    /// A valid configuration of the fuzz format runs.
    #[test]
    fn valid_fuzz_input_is_accepted(rpm in 600.0f64..6000.0, p in 0.0f64..=1.0) {
        let mut data = b"1-3-4-2;36-1;".to_vec();
        for x in [rpm, 90.0, 57.0, p, 1.0, 0.1] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        prop_assert!(engine_sim::fuzzing::run_bytes(&data));
    }
}

/// Torque-balance configurations: any cylinder count, wheel, speed, load, faults, noise.
fn physical_config() -> impl Strategy<Value = EngineConfig> {
    (
        prop::sample::select(vec![1u8, 2, 3, 4, 5, 6, 8]),
        prop::sample::select(vec!["12+1", "36-1", "60-2"]),
        700.0f64..6500.0,
        0.0f64..=1.0,
        any::<u64>(),
        prop::collection::vec((0.0f64..=1.0, 0.5f64..=1.0), 8),
        (0.0f64..0.2, 0.0f64..0.1),
    )
        .prop_map(|(n, wheel, rpm, load, seed, faults, (rough, cv))| {
            let mut cfg = EngineConfig::torque_balance(
                FiringOrder::common(n).unwrap(),
                Wheel::parse(wheel).unwrap(),
                rpm,
                load,
            );
            // Cylinders of the default 0.5 l each below four (a 2 l single cannot idle on a
            // 0.15 kg m^2 flywheel: its compression stroke takes more than the flywheel holds).
            if let Dynamics::TorqueBalance(p) = &mut cfg.dynamics {
                p.displacement_m3 = 0.5e-3 * f64::from(n.min(4));
            }
            cfg.seed = seed;
            cfg.noise.rough_road = rough;
            cfg.noise.cycle_variation = cv;
            with_faults(cfg, faults, n)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10))]

    #[test]
    fn torque_balance_stream_is_well_formed(cfg in physical_config()) {
        let out = simulate(&cfg, 3).unwrap();
        prop_assert!(out.events.windows(2).all(|w| w[0].time_ns <= w[1].time_ns));
        prop_assert_eq!(out.events.iter().filter(|e| e.channel == Channel::Cam).count(), 3);
        let n = cfg.cylinders();
        prop_assert_eq!(out.combustions.iter().filter(|c| c.cycle >= 0 && c.cycle < 2).count(), 2 * n);
        prop_assert!(out.combustions.iter().all(|c| c.tdc_speed_rad_s.is_finite() && c.tdc_speed_rad_s > 0.0));
        prop_assert_eq!(simulate(&cfg, 3).unwrap(), out);
    }

    /// The fuzz entry point with the torque-balance selector set and arbitrary numbers.
    #[test]
    fn arbitrary_torque_balance_bytes_never_panic(
        rpm in 300.0f64..9000.0,
        nums in prop::collection::vec(any::<f64>(), 0..11),
        pick in prop::collection::vec(0.0f64..1.0, 11),
    ) {
        let mut data = b"1-3-4-2;36-1;".to_vec();
        for x in [rpm, 90.0, 57.0, 0.5, 1.0, 0.0] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        data.push(1);
        // Half of the fields in their plausible range, half arbitrary bit patterns.
        let plausible = [0.5, 0.15, 0.5, 0.3, 10.0, 0.1, 11e5, 2.0, 20.0, 1.3, 0.0];
        for (i, x) in nums.iter().enumerate() {
            let v = if pick[i] < 0.5 { plausible[i] * (0.5 + pick[i] * 2.0) } else { *x };
            data.extend_from_slice(&v.to_le_bytes());
        }
        let _ = engine_sim::fuzzing::run_bytes(&data);
    }

    /// A valid torque-balance configuration of the fuzz format runs.
    #[test]
    fn valid_torque_balance_fuzz_input_is_accepted(rpm in 800.0f64..6000.0, load in 0.0f64..=1.0) {
        let mut data = b"1-3-4-2;60-2;".to_vec();
        for x in [rpm, 90.0, 57.0, 0.1, 1.0, 0.0] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        data.push(3);
        for x in [load, 0.15, 0.5, 0.3, 10.0, 0.05, 11e5, 2.0, 20.0, 1.3] {
            data.extend_from_slice(&x.to_le_bytes());
        }
        prop_assert!(engine_sim::fuzzing::run_bytes(&data));
        let mut cfg = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W60_2, rpm);
        cfg.dynamics = Dynamics::TorqueBalance(engine_sim::PhysicalParams::inline_four_2l());
        prop_assert!(cfg.validate().is_ok());
    }
}
