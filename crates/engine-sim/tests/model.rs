//! Behaviour of the hybrid engine model and its sensor chain (thesis chapter 5, section 7.2).

use engine_sim::{
    CylinderFault, EngineConfig, FiringOrder, NoiseParams, SensorParams, SimOutput, Simulator,
    simulate,
};
use misfire::{Channel, Wheel};

mod common;
use common::times;

fn quiet(order: &str, wheel: Wheel, rpm: f64) -> EngineConfig {
    let mut cfg = EngineConfig::new(FiringOrder::parse(order).unwrap(), wheel, rpm);
    cfg.noise = NoiseParams::NONE;
    cfg.sensor = SensorParams::ideal();
    cfg
}

fn wheel_positions(w: Wheel) -> u16 {
    match w {
        Wheel::MissingTooth { positions, .. } | Wheel::ExtraTooth { positions } => positions,
    }
}

/// Crank speed (degrees per ns) at time `t` from the tooth interval containing it, on a
/// missing-tooth wheel of `pitch_deg` (a gap interval is recognised by its length).
fn speed_at(crank: &[u64], pitch_deg: f64, t: u64) -> f64 {
    let k = crank.partition_point(|&x| x <= t).clamp(2, crank.len() - 2);
    let p = |j: usize| (crank[j] - crank[j - 1]) as f64;
    let (here, before) = (p(k), p(k - 1));
    let teeth = (here / before).round().max(1.0);
    pitch_deg * teeth / here
}

/// Speed change over each stroke (TDC to the next TDC) of cycles >= `from_cycle`:
/// `(cylinder, misfire, delta)` — the net acceleration the stroke's combustion produced.
fn stroke_deltas(out: &SimOutput, pitch_deg: f64, from_cycle: i64) -> Vec<(u8, bool, f64)> {
    let crank = times(out, Channel::Crank);
    out.combustions
        .windows(2)
        .filter(|w| w[0].cycle >= from_cycle)
        .map(|w| {
            let d = speed_at(&crank, pitch_deg, w[1].tdc_time_ns)
                - speed_at(&crank, pitch_deg, w[0].tdc_time_ns);
            (w[0].cylinder, w[0].misfire, d)
        })
        .collect()
}

/// Mean of the stroke deltas per cylinder.
fn mean_deltas(d: &[(u8, bool, f64)], n: usize) -> Vec<f64> {
    (1..=n as u8)
        .map(|c| {
            let v: Vec<f64> = d.iter().filter(|x| x.0 == c).map(|x| x.2).collect();
            v.iter().sum::<f64>() / v.len() as f64
        })
        .collect()
}

/// Mean stroke duration (TDC to next TDC, ns) per cylinder over cycles >= `from_cycle`.
fn stroke_ns(out: &SimOutput, n: usize, from_cycle: i64) -> Vec<f64> {
    let mut sum = vec![0.0; n];
    let mut cnt = vec![0.0; n];
    for w in out.combustions.windows(2) {
        if w[0].cycle >= from_cycle {
            let i = usize::from(w[0].cylinder) - 1;
            sum[i] += (w[1].tdc_time_ns - w[0].tdc_time_ns) as f64;
            cnt[i] += 1.0;
        }
    }
    sum.iter().zip(&cnt).map(|(s, c)| s / c).collect()
}

#[test]
fn tooth_count_per_revolution_for_every_wheel_and_cylinder_count() {
    let wheels = [
        Wheel::THESIS_12_PLUS_1,
        Wheel::W36_1,
        Wheel::W60_2,
        Wheel::parse("24-2").unwrap(),
    ];
    let orders = [
        "1-2-3",
        "1-3-4-2",
        "1-2-4-5-3",
        "1-5-3-6-2-4",
        "1-8-4-3-6-5-7-2",
    ];
    for wheel in wheels {
        for order in orders {
            let mut cfg = EngineConfig::new(FiringOrder::parse(order).unwrap(), wheel, 1500.0);
            cfg.seed = 3;
            let out = simulate(&cfg, 6).unwrap();
            let cams = times(&out, Channel::Cam);
            assert_eq!(cams.len(), 6, "{wheel} {order}");
            for w in cams.windows(2) {
                let teeth = out
                    .events
                    .iter()
                    .filter(|e| e.channel == Channel::Crank && e.time_ns > w[0] && e.time_ns < w[1])
                    .count();
                assert_eq!(teeth, 2 * usize::from(wheel.teeth()), "{wheel} {order}");
            }
            // N combustion events per cycle, in firing order.
            let n = cfg.cylinders();
            let fo = cfg.firing_order.as_slice();
            let cyc0: Vec<u8> = out
                .combustions
                .iter()
                .filter(|c| c.cycle == 0)
                .map(|c| c.cylinder)
                .collect();
            assert_eq!(cyc0.len(), n);
            let start = fo.iter().position(|&c| c == cyc0[0]).unwrap();
            for (k, &c) in cyc0.iter().enumerate() {
                assert_eq!(c, fo[(start + k) % n]);
            }
            // Events are in time order.
            assert!(out.events.windows(2).all(|w| w[0].time_ns <= w[1].time_ns));
        }
    }
}

#[test]
fn healthy_engine_runs_at_the_requested_speed_and_is_periodic_per_stroke() {
    // Lemma 1: healthy, the speed is periodic with period T/N (here 180 deg).
    let mut cfg = quiet("1-3-4-2", Wheel::THESIS_12_PLUS_1, 800.0);
    cfg.cam_before_deg = 5.0; // the first tooth after the cam is the reference
    let out = simulate(&cfg, 30).unwrap();
    let strokes = stroke_ns(&out, 4, 2);
    for s in &strokes {
        assert!((s / 37_500_000.0 - 1.0).abs() < 1e-6, "{strokes:?}");
    }
    // On the 12+1 wheel the regular tooth intervals 180 degrees apart must be equal:
    // teeth 1..=12 sit at 15 + 30 (i - 1) degrees; interval (i, i+1) and (i+6, i+7).
    let crank = times(&out, Channel::Crank);
    let cams = times(&out, Channel::Cam);
    let first = crank.iter().position(|&t| t > cams[5]).unwrap(); // reference tooth, angle 0
    let t = &crank[first..first + 14];
    for i in 1..6 {
        let a = (t[i + 1] - t[i]) as f64;
        let b = (t[i + 7] - t[i + 6]) as f64;
        assert!((a / b - 1.0).abs() < 1e-5, "interval {i}: {a} vs {b}");
    }
    // And periodic cycle to cycle.
    let per_cycle = 26;
    for i in 0..per_cycle {
        let a = (crank[first + i + 1] - crank[first + i]) as f64;
        let b = (crank[first + per_cycle + i + 1] - crank[first + per_cycle + i]) as f64;
        assert!((a / b - 1.0).abs() < 1e-6);
    }
}

#[test]
fn healthy_fluctuation_is_a_few_percent_at_idle_and_falls_with_speed() {
    let mut pp = Vec::new();
    for rpm in [800.0, 3000.0] {
        let cfg = quiet("1-3-4-2", Wheel::W60_2, rpm);
        let out = simulate(&cfg, 10).unwrap();
        let crank = times(&out, Channel::Crank);
        let pitch_ns = 1e9 / (rpm / 60.0) / 60.0;
        let speeds: Vec<f64> = crank
            .windows(2)
            .skip(120)
            .map(|w| (w[1] - w[0]) as f64)
            .filter(|&p| p < 1.5 * pitch_ns) // skip the gap
            .map(|p| pitch_ns / p)
            .collect();
        let max = speeds.iter().cloned().fold(f64::MIN, f64::max);
        let min = speeds.iter().cloned().fold(f64::MAX, f64::min);
        pp.push(max - min);
    }
    assert!(pp[0] > 0.02 && pp[0] < 0.06, "{pp:?}");
    assert!(pp[1] < pp[0] / 5.0, "{pp:?}");
}

#[test]
fn same_seed_same_output_other_seed_other_output() {
    let mut cfg = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 900.0);
    cfg.set_fault(2, CylinderFault::misfiring(0.3));
    cfg.seed = 11;
    let a = simulate(&cfg, 20).unwrap();
    let b = simulate(&cfg, 20).unwrap();
    assert_eq!(a, b);
    cfg.seed = 12;
    let c = simulate(&cfg, 20).unwrap();
    assert_ne!(a.events, c.events);
    assert_ne!(
        a.combustions.iter().map(|e| e.misfire).collect::<Vec<_>>(),
        c.combustions.iter().map(|e| e.misfire).collect::<Vec<_>>()
    );
    // Running in pieces gives the same stream as one run.
    cfg.seed = 11;
    let mut sim = Simulator::new(cfg).unwrap();
    let mut pieces = SimOutput::default();
    sim.run_cycles(7, &mut pieces);
    sim.run_cycles(13, &mut pieces);
    assert_eq!(pieces, a);
}

#[test]
fn a_misfire_lowers_the_speed_in_that_cylinders_stroke() {
    // Lemma 4: no combustion, no peak: the misfiring cylinder's stroke is the slowest.
    for (order, wheel, bad) in [
        ("1-3-4-2", Wheel::W36_1, 3u8),
        ("1-2-3", Wheel::W60_2, 2),
        ("1-5-3-6-2-4", Wheel::W60_2, 6),
        ("1-8-4-3-6-5-7-2", Wheel::W36_1, 5),
    ] {
        let mut cfg = quiet(order, wheel, 800.0);
        cfg.set_fault(bad, CylinderFault::misfiring(1.0));
        let out = simulate(&cfg, 40).unwrap();
        assert!(
            out.combustions
                .iter()
                .all(|c| c.misfire == (c.cylinder == bad))
        );
        let n = cfg.cylinders();
        let pitch = 360.0 / f64::from(wheel_positions(wheel));
        let d = mean_deltas(&stroke_deltas(&out, pitch, 20), n);
        let worst = (0..n).min_by(|&i, &j| d[i].total_cmp(&d[j])).unwrap();
        assert_eq!(worst + 1, usize::from(bad), "{order}: {d:?}");
        assert!(d[worst] < 0.0, "{order}: {d:?}");
        let s = stroke_ns(&out, n, 20);
        // The governor holds the cycle-mean speed near the requested one.
        let cycle: f64 = s.iter().sum();
        assert!((cycle / 150e6 - 1.0).abs() < 0.01, "{order}: {cycle}");
    }
}

#[test]
fn random_misfire_happens_at_the_requested_rate_and_each_one_slows_its_stroke() {
    let mut cfg = quiet("1-3-4-2", Wheel::W36_1, 800.0);
    cfg.set_fault(1, CylinderFault::misfiring(0.3));
    cfg.seed = 5;
    let out = simulate(&cfg, 400).unwrap();
    let c1: Vec<_> = out.combustions.iter().filter(|c| c.cylinder == 1).collect();
    let rate = c1.iter().filter(|c| c.misfire).count() as f64 / c1.len() as f64;
    assert!((rate - 0.3).abs() < 0.07, "{rate}");
    assert!(
        out.combustions
            .iter()
            .filter(|c| c.cylinder != 1)
            .all(|c| !c.misfire)
    );
    let d = stroke_deltas(&out, 10.0, 1);
    let fired_min = d
        .iter()
        .filter(|x| !x.1)
        .map(|x| x.2)
        .fold(f64::MAX, f64::min);
    let missed_max = d
        .iter()
        .filter(|x| x.1)
        .map(|x| x.2)
        .fold(f64::MIN, f64::max);
    assert!(
        missed_max < 0.0 && missed_max < fired_min,
        "{missed_max} vs {fired_min}"
    );
}

#[test]
fn a_weak_cylinder_is_slightly_slower() {
    let mut cfg = quiet("1-3-4-2", Wheel::W36_1, 800.0);
    cfg.set_fault(
        2,
        CylinderFault {
            misfire_probability: 0.0,
            gain: 0.9,
        },
    );
    let out = simulate(&cfg, 40).unwrap();
    let d = mean_deltas(&stroke_deltas(&out, 10.0, 20), 4);
    let others = [d[0], d[2], d[3]];
    assert!(others.iter().all(|&o| d[1] < o), "{d:?}");
    // ... but by much less than a misfire would.
    cfg.set_fault(2, CylinderFault::misfiring(1.0));
    let dm = mean_deltas(&stroke_deltas(&simulate(&cfg, 40).unwrap(), 10.0, 20), 4);
    assert!(d[1] > dm[1] / 3.0, "{d:?} {dm:?}");
}

#[test]
fn spacing_error_shifts_each_tooth_by_its_error_over_the_speed() {
    let mut a = quiet("1-3-4-2", Wheel::W36_1, 800.0);
    a.governor_gain = 0.0;
    a.cam_before_deg = 5.0;
    let mut b = a.clone();
    b.sensor.spacing_error_sd_deg = 0.05;
    b.seed = 9;
    a.seed = 9;
    let sim_b = Simulator::new(b.clone()).unwrap();
    let errors = sim_b.tooth_errors_deg().to_vec();
    assert_eq!(errors.len(), 35);
    let sd = (errors.iter().map(|e| e * e).sum::<f64>() / 35.0).sqrt();
    assert!(sd > 0.025 && sd < 0.08, "{sd}");
    let oa = simulate(&a, 4).unwrap();
    let ob = simulate(&b, 4).unwrap();
    // Spacing errors move the teeth, not the engine: TDC times are identical.
    assert_eq!(oa.combustions, ob.combustions);
    let ta = times(&oa, Channel::Crank);
    let tb = times(&ob, Channel::Crank);
    let cams = times(&oa, Channel::Cam);
    let first = ta.iter().position(|&t| t > cams[1]).unwrap(); // tooth 0
    let deg_per_ns = 800.0 * 6.0 / 1e9;
    for i in 1..35 {
        let shift_deg = (tb[first + i] as f64 - ta[first + i] as f64) * deg_per_ns;
        // The tooth passes `error / speed` later; speed varies by a few % around the mean.
        assert!(
            (shift_deg - errors[i]).abs() < 0.05 * errors[i].abs() + 1e-5,
            "tooth {i}: shift {shift_deg} error {}",
            errors[i]
        );
        let period_change =
            (tb[first + i + 1] - tb[first + i]) as f64 - (ta[first + i + 1] - ta[first + i]) as f64;
        let expected = (errors[(i + 1) % 35] - errors[i]) / deg_per_ns;
        assert!((period_change - expected).abs() < 0.05 * expected.abs() + 10.0);
    }
}

#[test]
fn timer_quantises_and_igniter_pulses_precede_tdc() {
    let mut cfg = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 800.0);
    cfg.sensor.quantum_ns = 500;
    cfg.ignition_advance_deg = Some(10.0);
    let out = simulate(&cfg, 10).unwrap();
    assert!(out.events.iter().all(|e| e.time_ns % 500 == 0));
    for cyl in 1..=4u8 {
        let ign = times(&out, Channel::Ignition(cyl));
        assert!(ign.len() >= 10);
        for c in out
            .combustions
            .iter()
            .filter(|c| c.cylinder == cyl && c.cycle >= 0)
        {
            // 10 degrees at ~800 rpm is about 2.1 ms.
            let before = ign.iter().rev().find(|&&t| t <= c.tdc_time_ns).unwrap();
            let lead = (c.tdc_time_ns - before) as f64;
            assert!((lead - 2.083e6).abs() < 0.15e6, "cyl {cyl}: {lead}");
        }
    }
}

#[test]
fn noise_is_about_ten_percent_of_the_ac_component() {
    let base = quiet("1-3-4-2", Wheel::W36_1, 800.0);
    let mut noisy = base.clone();
    noisy.noise = NoiseParams::THESIS;
    let c = Simulator::new(noisy.clone()).unwrap().calibration();
    assert!((c.noise_sd_rad_s / c.healthy_pp_rad_s - 0.1).abs() < 1e-12);
    let q = simulate(&base, 20).unwrap();
    let n = simulate(&noisy, 20).unwrap();
    let tq = times(&q, Channel::Crank);
    let tn = times(&n, Channel::Crank);
    let pq: Vec<f64> = tq.windows(2).map(|w| (w[1] - w[0]) as f64).collect();
    let pn: Vec<f64> = tn.windows(2).map(|w| (w[1] - w[0]) as f64).collect();
    let diff = pq
        .iter()
        .zip(&pn)
        .map(|(a, b)| ((a - b) / a).abs())
        .fold(0.0, f64::max);
    assert!(diff > 1e-4 && diff < 0.05, "{diff}");
}

#[test]
fn rejects_bad_configurations() {
    let good = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 800.0);
    let mut bad = good.clone();
    bad.rpm = f64::NAN;
    assert!(Simulator::new(bad).is_err());
    let mut bad = good.clone();
    bad.faults.pop();
    assert!(Simulator::new(bad).is_err());
    let mut bad = good.clone();
    bad.model.pulse_deg = 200.0;
    assert!(Simulator::new(bad).is_err());
    let mut bad = good.clone();
    bad.faults[0].misfire_probability = 1.5;
    assert!(Simulator::new(bad).is_err());
    let mut bad = good;
    bad.cam_before_deg = 0.0;
    assert!(Simulator::new(bad).is_err());
}

/// Standard deviation of the per-stroke speed change over cycles >= 5.
fn delta_sd(out: &SimOutput) -> f64 {
    let d: Vec<f64> = stroke_deltas(out, 10.0, 5).iter().map(|x| x.2).collect();
    let m = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
}

#[test]
fn rough_road_adds_stroke_to_stroke_variation_and_stays_deterministic() {
    let mut cfg = quiet("1-3-4-2", Wheel::W36_1, 1500.0);
    cfg.seed = 4;
    let smooth = simulate(&cfg, 40).unwrap();
    cfg.noise.rough_road = 0.5;
    let rough = simulate(&cfg, 40).unwrap();
    assert_eq!(rough, simulate(&cfg, 40).unwrap());
    let (s, r) = (delta_sd(&smooth), delta_sd(&rough));
    assert!(r > 5.0 * s.max(1e-12), "smooth {s} rough {r}");
}

#[test]
fn lighter_load_fluctuates_less() {
    let pp = |load: f64| {
        let mut cfg = quiet("1-3-4-2", Wheel::W36_1, 800.0);
        cfg.load = load;
        Simulator::new(cfg).unwrap().calibration().healthy_pp_rad_s
    };
    let (full, half) = (pp(1.0), pp(0.5));
    // Eq 5.16 is linear in its input: half the power, half the fluctuation.
    assert!((half / full - 0.5).abs() < 0.01, "{half} / {full}");
}
