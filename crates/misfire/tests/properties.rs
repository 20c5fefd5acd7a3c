//! Property tests: the core never panics on arbitrary input, sync recovers after a glitch,
//! the readers never panic on arbitrary bytes (the same entry points as the fuzz targets in
//! `fuzz/fuzz_targets/misfire_*.rs`).

use misfire::decoder::{Decoded, ToothDecoder};
use misfire::io::edges::{Hysteresis, Polarity};
use misfire::{Channel, Monitor, MonitorConfig, ResidualKind, ToothEvent, Wheel};
use proptest::prelude::*;

fn wheel_strategy() -> impl Strategy<Value = Wheel> {
    prop_oneof![
        Just(Wheel::W36_1),
        Just(Wheel::W60_2),
        Just(Wheel::THESIS_12_PLUS_1),
        (4u16..=120, 1u16..=3).prop_filter_map("valid", |(p, m)| {
            let w = Wheel::MissingTooth {
                positions: p,
                missing: m,
            };
            w.validate().ok().map(|_| w)
        }),
        (2u16..=60).prop_map(|p| Wheel::ExtraTooth { positions: p }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn monitor_never_panics_on_arbitrary_streams(
        wheel in wheel_strategy(),
        cylinders in 1u8..=12,
        tdc in 0u32..720_000,
        diff in any::<bool>(),
        events in proptest::collection::vec((any::<u64>(), 0u8..20, any::<bool>()), 0..600),
    ) {
        let order: Vec<u8> = (1..=cylinders).collect();
        let mut cfg = MonitorConfig::<12>::new(cylinders, wheel, tdc).with_firing_order(&order);
        if diff {
            cfg.residual = ResidualKind::ConsecutiveDifference;
        }
        let mut m = Monitor::new(cfg).unwrap();
        let mut t = 0u64;
        for (x, ch, jump) in events {
            // Mostly small forward steps, sometimes anything at all.
            t = if jump { x } else { t.saturating_add(x % 5_000_000) };
            let channel = match ch {
                0..=13 => Channel::Crank,
                14 => Channel::Cam,
                n => Channel::Ignition(n - 14),
            };
            let out = m.handle(ToothEvent { time_ns: t, channel });
            if let Some(c) = out.cycle {
                prop_assert!(c.state.is_none_or(|s| s >= 1 && s <= cylinders));
            }
            if let Some(deadline) = m.poll_at() {
                let _ = m.handle_timeout(deadline);
            }
        }
        let mk = m.markov();
        let total: u32 = mk.state_counts().iter().sum();
        prop_assert_eq!(total, mk.cycles());
    }

    #[test]
    fn sync_recovers_after_a_glitch(
        wheel in prop_oneof![Just(Wheel::W36_1), Just(Wheel::W60_2), Just(Wheel::THESIS_12_PLUS_1)],
        rpm in 300.0f64..7000.0,
        at in 0.0f64..1.0,
        extra in any::<bool>(),
        frac in 0.05f64..0.95,
    ) {
        let teeth = wheel.teeth() as usize;
        let ns_per_rev = 60e9 / rpm;
        let revs = 6;
        let mut edges: Vec<(u64, u16)> = (0..revs * teeth)
            .map(|k| {
                let i = (k % teeth) as u16;
                let a = f64::from(wheel.tooth_angle_mdeg(i).unwrap()) / 360_000.0;
                (((k / teeth) as f64 + a) * ns_per_rev + 1e6) as u64
            })
            .zip((0..revs * teeth).map(|k| (k % teeth) as u16))
            .collect();
        // The glitch lands in revolution 2, after the first confirmation (which happens at
        // revolution 2's reference: a glitch during acquisition is not a counted loss).
        let g = 2 * teeth + 1 + (at * (teeth as f64 - 3.0)) as usize;
        if extra {
            let t = edges[g].0 + ((edges[g + 1].0 - edges[g].0) as f64 * frac) as u64;
            edges.insert(g + 1, (t, u16::MAX));
        } else {
            edges.remove(g);
        }
        let mut d = ToothDecoder::new(wheel).unwrap();
        let mut last_ok = None;
        for &(t, truth) in &edges {
            if let Decoded::Tooth(tooth) = d.on_edge(t) {
                last_ok = Some((tooth, truth));
            }
        }
        prop_assert_eq!(d.sync_losses(), 1);
        prop_assert!(d.is_confirmed());
        let (tooth, truth) = last_ok.unwrap();
        prop_assert!(tooth.confirmed);
        prop_assert_eq!(tooth.index, truth);
    }

    #[test]
    fn tooth_csv_reader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = misfire::io::event_csv::read_tooth_csv(&bytes);
    }

    #[test]
    fn tooth_csv_reader_never_panics_on_near_valid_text(
        lines in proptest::collection::vec(
            prop_oneof![
                "[0-9]{0,12}(\\.[0-9]{0,6})?,(crank|cam|ign[0-9]{0,4}|x)",
                "# [a-z_]{1,14}=[0-9a-z+-]{0,8}",
                "time_us,channel",
                ".{0,20}",
            ],
            0..40,
        )
    ) {
        let text = lines.join("\n");
        if let Ok(f) = misfire::io::event_csv::read_tooth_csv(text.as_bytes()) {
            prop_assert!(f.events.windows(2).all(|w| w[0].time_ns <= w[1].time_ns));
        }
    }

    #[test]
    fn wav_reader_never_panics(mut bytes in proptest::collection::vec(any::<u8>(), 0..600), riff in any::<bool>()) {
        if riff && bytes.len() >= 36 {
            // Make it look like a WAV more often, so the chunk parser is exercised.
            bytes[..4].copy_from_slice(b"RIFF");
            bytes[8..16].copy_from_slice(b"WAVEfmt ");
        }
        let h = Hysteresis::new(0.1, -0.1, Polarity::Rising).unwrap();
        let _ = misfire::io::waveform::wav_edges(&bytes, h);
    }

    #[test]
    fn volts_csv_reader_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..400), header in any::<bool>()) {
        let mut b = if header { b"time_s,volts\n".to_vec() } else { Vec::new() };
        b.extend_from_slice(&bytes);
        let h = Hysteresis::new(1.0, 0.5, Polarity::Falling).unwrap();
        let _ = misfire::io::waveform::volts_csv_edges(&b, h);
    }
}

proptest! {
    // Each case iterates the fixed point until it settles (slow in a debug build).
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn fixed_point_limit_matches_the_f64_analysis(
        n in 2usize..=6,
        counts in proptest::collection::vec(0u32..500, 36),
    ) {
        // Ones-seeded counts (irreducible), as the monitor keeps them.
        let mut f = [[0u32; 6]; 6];
        let mut rows = vec![vec![0u32; n]; n];
        for i in 0..n {
            for j in 0..n {
                f[i][j] = 1 + counts[i * 6 + j];
                rows[i][j] = f[i][j];
            }
        }
        let m = misfire::MarkovCounters::<6>::from_counts(n as u8, f);
        let q = m.limiting_q30(200_000);
        let pi = misfire::analysis::limiting_distribution(&misfire::analysis::transition_matrix(&rows));
        for i in 0..n {
            let x = f64::from(q[i]) / f64::from(misfire::markov::Q30_ONE);
            prop_assert!((x - pi[i]).abs() < 5e-4, "{i}: {x} vs {}", pi[i]);
        }
    }
}
