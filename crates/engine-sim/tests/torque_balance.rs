//! Physics of the torque-balance engine model (`Dynamics::TorqueBalance`): steady state,
//! energy balance, the misfire's energy signal, the reciprocating inertia torque, the load
//! and governor, determinism and validation.

use engine_sim::torque::TorqueModel;
use engine_sim::{
    CombustionEvent, ConfigError, CylinderFault, Dynamics, EngineConfig, FiringOrder, NoiseParams,
    PhysicalParams, SensorParams, SimOutput, Simulator, simulate,
};
use misfire::{Channel, Wheel};

mod common;
use common::times;

const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;

/// A noise-free torque-balance engine with an ideal sensor and the governor off.
fn quiet(order: &str, wheel: Wheel, rpm: f64, load: f64) -> EngineConfig {
    let mut cfg =
        EngineConfig::torque_balance(FiringOrder::parse(order).unwrap(), wheel, rpm, load);
    cfg.noise = NoiseParams::NONE;
    cfg.sensor = SensorParams::ideal();
    cfg.governor_gain = 0.0;
    cfg
}

fn params(cfg: &mut EngineConfig) -> &mut PhysicalParams {
    match &mut cfg.dynamics {
        Dynamics::TorqueBalance(p) => p,
        Dynamics::Thesis => unreachable!("a torque-balance config"),
    }
}

fn run(cfg: &EngineConfig, cycles: u64) -> (Simulator, SimOutput) {
    let mut sim = Simulator::new(cfg.clone()).unwrap();
    let mut out = SimOutput::default();
    sim.run_cycles(cycles, &mut out);
    (sim, out)
}

/// Kinetic energy change of each stroke (TDC to next TDC): `(stroke's combustion, dK)`.
fn stroke_energy(out: &SimOutput, j_tdc: f64) -> Vec<(CombustionEvent, f64)> {
    out.combustions
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].tdc_speed_rad_s, w[1].tdc_speed_rad_s);
            (w[0], 0.5 * j_tdc * (b * b - a * a))
        })
        .collect()
}

#[test]
fn healthy_engine_runs_at_the_requested_mean_speed_from_800_to_6000_rpm() {
    for rpm in [800.0, 2000.0, 4000.0, 6000.0] {
        for load in [0.2, 0.6, 1.0] {
            let cfg = quiet("1-3-4-2", Wheel::W36_1, rpm, load);
            let (sim, out) = run(&cfg, 6);
            let w0 = rpm * std::f64::consts::TAU / 60.0;
            let op = sim.operating_point().unwrap();
            assert_eq!(op.mean_rad_s, w0);
            // Mean speed of every cycle from the cam edges (720 degrees apart).
            let cams = times(&out, Channel::Cam);
            assert_eq!(cams.len(), 6);
            for c in cams.windows(2) {
                let w = FOUR_PI / ((c[1] - c[0]) as f64 * 1e-9);
                assert!((w / w0 - 1.0).abs() < 1e-6, "{rpm} {load}: {}", w / w0);
            }
            // Periodic per stroke: every cylinder's stroke takes as long.
            let strokes: Vec<f64> = out
                .combustions
                .windows(2)
                .map(|w| (w[1].tdc_time_ns - w[0].tdc_time_ns) as f64)
                .collect();
            let ideal = 30.0 / rpm * 1e9;
            assert!(
                strokes.iter().all(|s| (s / ideal - 1.0).abs() < 1e-6),
                "{rpm} {load}: {strokes:?}"
            );
            // The per-cycle load work equals the indicated work.
            let resisting = op.load_torque_nm + op.friction_torque_nm;
            assert!(
                (resisting / op.mean_indicated_torque_nm - 1.0).abs() < 1e-3,
                "{rpm} {load}: {op:?}"
            );
        }
    }
}

#[test]
fn any_cylinder_count_and_firing_order_runs_steadily() {
    for order in [
        "1",
        "1-2",
        "1-2-3",
        "1-2-4-5-3",
        "1-5-3-6-2-4",
        "1-8-4-3-6-5-7-2",
    ] {
        let cfg = quiet(order, Wheel::W60_2, 2500.0, 0.5);
        let (_, out) = run(&cfg, 4);
        let cams = times(&out, Channel::Cam);
        let w0 = 2500.0 * std::f64::consts::TAU / 60.0;
        for c in cams.windows(2) {
            let w = FOUR_PI / ((c[1] - c[0]) as f64 * 1e-9);
            assert!((w / w0 - 1.0).abs() < 1e-6, "{order}: {}", w / w0);
        }
        let n = order.split('-').count();
        assert_eq!(out.combustions.iter().filter(|c| c.cycle == 1).count(), n);
    }
}

/// Constant friction and a speed-independent load: the net external torque of a stroke is
/// known exactly, `g W - (T_load + T_fric) * stroke`.
fn energy_config(order: &str) -> EngineConfig {
    let mut cfg = quiet(order, Wheel::W36_1, 4000.0, 0.7);
    cfg.noise.cycle_variation = 0.05;
    cfg.set_fault(
        2,
        CylinderFault {
            misfire_probability: 0.3,
            gain: 0.9,
        },
    );
    cfg.seed = 9;
    let p = params(&mut cfg);
    p.fmep_pa = [120e3, 0.0, 0.0];
    p.load_speed_exponent = 0.0;
    cfg
}

#[test]
fn kinetic_energy_change_of_every_stroke_is_the_work_of_the_net_torque() {
    // With 3 or 4 cylinders a stroke (240 or 180 degrees) holds exactly one whole
    // combustion pulse, one whole compression of the next cylinder (net 0) and a period of
    // the reciprocating inertia (conservative).
    for order in ["1-3-4-2", "1-2-3"] {
        let cfg = energy_config(order);
        let n = cfg.cylinders() as f64;
        let (sim, out) = run(&cfg, 16);
        let op = sim.operating_point().unwrap();
        let resisting = (op.load_torque_nm + op.friction_torque_nm) * FOUR_PI / n;
        let strokes = stroke_energy(&out, op.inertia_at_tdc_kg_m2);
        let mut misfires = 0;
        for (c, dk) in &strokes {
            let work = c.gain * op.work_per_cylinder_j - resisting;
            assert!(
                (dk - work).abs() < 1e-6 * op.work_per_cylinder_j,
                "{order}: {c:?}: dK {dk} vs {work}"
            );
            misfires += usize::from(c.misfire);
        }
        assert!(misfires > 0 && strokes.len() > 20, "{order}");
        // Over whole cycles too (4 cylinders: combustions 0..4 are one cycle).
        let cycle: f64 = strokes[4..8].iter().map(|s| s.1).sum();
        let work: f64 = strokes[4..8]
            .iter()
            .map(|s| s.0.gain * op.work_per_cylinder_j - resisting)
            .sum();
        assert!((cycle - work).abs() < 1e-6 * op.work_per_cylinder_j);
    }
}

#[test]
fn kinetic_energy_change_of_a_six_cylinder_cycle_is_the_work_of_the_net_torque() {
    // With 6 cylinders pulses overlap strokes; over a healthy cycle the gas work is 6 W.
    let mut cfg = energy_config("1-5-3-6-2-4");
    cfg.faults = vec![CylinderFault::HEALTHY; 6];
    cfg.noise.cycle_variation = 0.0;
    cfg.noise.rough_road = 0.0;
    let (sim, out) = run(&cfg, 5);
    let op = sim.operating_point().unwrap();
    let strokes = stroke_energy(&out, op.inertia_at_tdc_kg_m2);
    let cycle: f64 = strokes[6..12].iter().map(|s| s.1).sum();
    let work = 6.0 * op.work_per_cylinder_j - (op.load_torque_nm + op.friction_torque_nm) * FOUR_PI;
    assert!(
        (cycle - work).abs() < 1e-6 * op.work_per_cylinder_j,
        "{cycle} vs {work}"
    );
}

/// The first misfire of cylinder 1 (random, p = 0.1) in a healthy steady engine: the energy
/// change of its stroke, the work of one cylinder `W`, and the speed change.
fn isolated_misfire(mut cfg: EngineConfig) -> (f64, f64, f64, f64) {
    cfg.set_fault(1, CylinderFault::misfiring(0.1));
    cfg.seed = 4;
    let (sim, out) = run(&cfg, 80);
    let op = sim.operating_point().unwrap();
    let strokes = stroke_energy(&out, op.inertia_at_tdc_kg_m2);
    let k = strokes.iter().position(|s| s.0.misfire).expect("a misfire");
    assert!(k > 4, "the engine ran healthy before");
    // Before it, every stroke is energy-neutral.
    for s in &strokes[..k] {
        assert!(s.1.abs() < 1e-6 * op.work_per_cylinder_j, "{s:?}");
    }
    let dw = out.combustions[k + 1].tdc_speed_rad_s - out.combustions[k].tdc_speed_rad_s;
    let w_mean =
        0.5 * (out.combustions[k + 1].tdc_speed_rad_s + out.combustions[k].tdc_speed_rad_s);
    (strokes[k].1, op.work_per_cylinder_j, dw, w_mean)
}

#[test]
fn a_misfire_removes_one_cylinders_indicated_work_at_any_speed() {
    for (rpm, load) in [
        (800.0, 0.2),
        (3000.0, 0.2),
        (6000.0, 0.2),
        (3000.0, 1.0),
        (6000.0, 1.0),
    ] {
        let (dk, w, dw, w_mean) = isolated_misfire(quiet("1-3-4-2", Wheel::W36_1, rpm, load));
        assert!((dk / w + 1.0).abs() < 0.03, "{rpm} {load}: dK {dk}, W {w}");
        // dK = J w dw, so the speed drop is W / (J w).
        let j = 0.15;
        assert!(
            (dw * w_mean * j / w + 1.0).abs() < 0.03,
            "{rpm} {load}: dw {dw}"
        );
    }
}

#[test]
fn continuous_misfire_energy_signal_is_w_and_the_speed_drop_falls_as_one_over_w() {
    // A speed-independent IMEP (constant friction mep) isolates the speed scaling.
    let mut drops = Vec::new();
    for rpm in [800.0, 1500.0, 3000.0, 6000.0] {
        let mut cfg = quiet("1-3-4-2", Wheel::W36_1, rpm, 0.2);
        params(&mut cfg).fmep_pa = [100e3, 0.0, 0.0];
        cfg.set_fault(1, CylinderFault::HEALTHY);
        let (_, w, dw, w_mid) = isolated_misfire(cfg.clone());
        drops.push((rpm * std::f64::consts::TAU / 60.0, dw, w, w_mid));
        // Continuous misfire, settled: the misfiring stroke loses W more than a healthy one.
        cfg.set_fault(1, CylinderFault::misfiring(1.0));
        let (sim, out) = run(&cfg, 60);
        let op = sim.operating_point().unwrap();
        let strokes = stroke_energy(&out, op.inertia_at_tdc_kg_m2);
        let tail = &strokes[strokes.len() - 40..];
        let mean = |m: bool| {
            let v: Vec<f64> = tail
                .iter()
                .filter(|s| s.0.misfire == m)
                .map(|s| s.1)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let signal = mean(false) - mean(true);
        assert!((signal / w - 1.0).abs() < 0.03, "{rpm}: {signal} vs W {w}");
    }
    // Same W at every speed, so the same drop of w^2 (2 w_mid dw = 2 W / J)...
    for d in &drops {
        assert!((d.2 / drops[0].2 - 1.0).abs() < 1e-9);
        let ratio = (d.1 * d.3) / (drops[0].1 * drops[0].3);
        assert!((ratio - 1.0).abs() < 0.02, "{drops:?}");
    }
    // ...and, where the drop is small against the speed, dw = W / (J w_0): 1/w scaling.
    for d in &drops[1..] {
        let ratio = (d.1 * d.0) / (drops[3].1 * drops[3].0);
        assert!((ratio - 1.0).abs() < 0.05, "{drops:?}");
    }
    assert!(drops[0].1 / drops[3].1 > 6.0, "{drops:?}");
}

/// No gas torque, no friction, no load: only the flywheel and the reciprocating masses.
fn free_running(order: &str, rpm: f64) -> EngineConfig {
    let mut cfg = quiet(order, Wheel::W60_2, rpm, 0.5);
    let p = params(&mut cfg);
    p.imep_full_pa = 0.0;
    p.fmep_pa = [0.0; 3];
    p.compression_ratio = 1.0;
    cfg
}

#[test]
fn reciprocating_inertia_alone_gives_a_relative_fluctuation_independent_of_speed() {
    // Derivation: J_eff w dw/dtheta = T_rec = -m w^2 x' x'' (proportional to w^2), so
    // dw/dtheta is proportional to w and dw/w does not depend on the speed: the amplitude
    // grows as w. Exactly, K = J_eff(theta) w^2 / 2 is conserved, so
    // w(theta) = sqrt(2K / J_eff(theta)), fastest where J_eff is smallest (every piston at a
    // dead centre, i.e. at the TDCs), with period 720 / N.
    for (order, teeth_per_period) in [("1-3-4-2", 30usize), ("1-2-3", 40)] {
        let mut relative = Vec::new();
        for rpm in [1000.0, 3000.0, 6000.0] {
            let cfg = free_running(order, rpm);
            let (sim, out) = run(&cfg, 4);
            let op = sim.operating_point().unwrap();
            let w0 = op.mean_rad_s;
            assert_eq!(op.work_per_cylinder_j, 0.0);
            relative.push(op.healthy_pp_rad_s / w0);
            // The prediction from J_eff(theta) alone.
            let n = cfg.cylinders();
            let tdc: Vec<f64> = (0..n)
                .map(|s| cfg.firing_order.tdc_cycle_deg(s, cfg.tdc_offset_deg))
                .collect();
            let model = TorqueModel::new(&PhysicalParams::inline_four_2l(), tdc, 0.0);
            let samples: Vec<f64> = (0..7200)
                .map(|k| model.inertia_kg_m2(k as f64 * 0.1))
                .collect();
            let (jmin, jmax) = samples
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &j| (a.min(j), b.max(j)));
            let sqrt_mean = samples.iter().map(|j| j.sqrt()).sum::<f64>() / samples.len() as f64;
            let predicted = (jmin.powf(-0.5) - jmax.powf(-0.5)) * sqrt_mean;
            assert!(
                (op.healthy_pp_rad_s / w0 / predicted - 1.0).abs() < 1e-3,
                "{order} {rpm}: {} vs {predicted}",
                op.healthy_pp_rad_s / w0
            );
            // Fastest at the TDCs, where the speed is sqrt(2K / J).
            let k = 0.5 * jmin * out.combustions[3].tdc_speed_rad_s.powi(2);
            assert!(jmin == op.inertia_at_tdc_kg_m2);
            let w_top = (2.0 * k / jmin).sqrt();
            assert!(w_top > w0 * (1.0 + 0.3 * predicted), "{order} {rpm}");
            // Period 720 / N on the tooth periods (away from the gap): index the intervals
            // by wheel position (a gap interval spans 3 positions of the 60-2 wheel).
            let crank = times(&out, Channel::Crank);
            let pitch = 1e9 / (rpm / 60.0) / 60.0;
            let mut by_position = std::collections::HashMap::new();
            let mut position = 0usize;
            for w in crank.windows(2) {
                let p = (w[1] - w[0]) as f64;
                if p > 1.5 * pitch {
                    position += 3;
                } else {
                    by_position.insert(position, p);
                    position += 1;
                }
            }
            let mut compared = 0;
            for (&q, &a) in &by_position {
                if let Some(&b) = by_position.get(&(q + teeth_per_period)) {
                    assert!(
                        (a / b - 1.0).abs() < 1e-5,
                        "{order} {rpm} position {q}: {a} {b}"
                    );
                    compared += 1;
                }
            }
            assert!(compared > 100);
        }
        // Same relative fluctuation at every speed: the amplitude scales as w.
        for r in &relative {
            assert!(
                (r / relative[0] - 1.0).abs() < 1e-4,
                "{order}: {relative:?}"
            );
        }
        // About 4 m r^2 / (2 J) for the four (1.2 %); the three cancel most of it (0.3 %).
        assert!(relative[0] > 0.002 && relative[0] < 0.03, "{relative:?}");
    }
}

#[test]
fn same_seed_same_output_other_seed_other_output() {
    let mut cfg =
        EngineConfig::torque_balance(FiringOrder::common(4).unwrap(), Wheel::W60_2, 3500.0, 0.4);
    cfg.set_fault(
        3,
        CylinderFault {
            misfire_probability: 0.2,
            gain: 0.95,
        },
    );
    cfg.noise.rough_road = 0.1;
    cfg.noise.speed_noise = 0.05;
    cfg.ignition_advance_deg = Some(15.0);
    cfg.seed = 21;
    let a = simulate(&cfg, 20).unwrap();
    assert_eq!(a, simulate(&cfg, 20).unwrap());
    assert!(a.combustions.iter().any(|c| c.misfire));
    cfg.seed = 22;
    let b = simulate(&cfg, 20).unwrap();
    assert_ne!(a.events, b.events);
    assert_ne!(a.combustions, b.combustions);
    // Running in pieces gives the same stream as in one go.
    cfg.seed = 21;
    let mut sim = Simulator::new(cfg).unwrap();
    let mut out = SimOutput::default();
    for _ in 0..4 {
        sim.run_cycles(5, &mut out);
    }
    assert_eq!(out, a);
}

#[test]
fn every_new_field_is_validated_with_a_typed_error() {
    let base =
        EngineConfig::torque_balance(FiringOrder::common(4).unwrap(), Wheel::W36_1, 3000.0, 0.5);
    assert!(base.validate().is_ok());
    type Edit = fn(&mut PhysicalParams);
    let cases: [(&str, Edit); 13] = [
        ("displacement_m3", |p| p.displacement_m3 = 0.0),
        ("inertia_kg_m2", |p| p.inertia_kg_m2 = -1.0),
        ("imep_full_pa", |p| p.imep_full_pa = f64::NAN),
        ("imep_full_pa", |p| p.imep_full_pa = 1e5),
        ("reciprocating_mass_kg", |p| p.reciprocating_mass_kg = -0.1),
        ("crank_radius_m", |p| p.crank_radius_m = 0.0),
        ("rod_ratio", |p| p.rod_ratio = 0.9),
        ("compression_ratio", |p| p.compression_ratio = 0.5),
        ("polytropic_exponent", |p| p.polytropic_exponent = 2.0),
        ("intake_pressure_full_pa", |p| {
            p.intake_pressure_full_pa = f64::INFINITY
        }),
        ("gas_peak_deg", |p| p.gas_peak_deg = 0.0),
        ("fmep_pa", |p| p.fmep_pa[2] = -1.0),
        ("load_speed_exponent", |p| p.load_speed_exponent = 5.0),
    ];
    for (field, edit) in cases {
        let mut cfg = base.clone();
        edit(params(&mut cfg));
        let want = Err(ConfigError::OutOfRange {
            field,
            range: match cfg.validate() {
                Err(ConfigError::OutOfRange { range, .. }) => range,
                other => panic!("{field}: {other:?}"),
            },
        });
        assert_eq!(cfg.validate(), want, "{field}");
        assert_eq!(Simulator::new(cfg).err(), want.err(), "{field}");
    }
    for (load, rpm, field) in [
        (1.6, 3000.0, "load"),
        (-0.1, 3000.0, "load"),
        (0.5, 12_000.0, "rpm"),
    ] {
        let mut cfg = base.clone();
        cfg.load = load;
        cfg.rpm = rpm;
        assert!(
            matches!(cfg.validate(), Err(ConfigError::OutOfRange { field: f, .. }) if f == field),
            "{load} {rpm}"
        );
    }
    // Valid fields, but no sustainable cycle: a 2 l single cylinder at 700 rpm on a
    // 0.15 kg m^2 flywheel (its compression takes more than the flywheel holds).
    let single =
        EngineConfig::torque_balance(FiringOrder::common(1).unwrap(), Wheel::W36_1, 700.0, 0.75);
    assert!(single.validate().is_ok());
    assert!(matches!(
        Simulator::new(single).err(),
        Some(ConfigError::OutOfRange {
            field: "physical parameters",
            ..
        })
    ));
    // The thesis dynamics keeps its own load range.
    let mut thesis = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 3000.0);
    thesis.load = 5.0;
    assert!(thesis.validate().is_ok());
}

#[test]
fn the_governor_restores_the_speed_after_a_dead_cylinder_and_leaves_a_healthy_engine_alone() {
    let cycle_speeds = |out: &SimOutput, w0: f64| -> Vec<f64> {
        let cams = times(out, Channel::Cam);
        cams.windows(2)
            .map(|c| FOUR_PI / ((c[1] - c[0]) as f64 * 1e-9) / w0)
            .collect()
    };
    let w0 = 800.0 * std::f64::consts::TAU / 60.0;
    let mut cfg = quiet("1-3-4-2", Wheel::W36_1, 800.0, 0.2);
    cfg.governor_gain = 0.5;
    let healthy = cycle_speeds(&simulate(&cfg, 20).unwrap(), w0);
    assert!(
        healthy.iter().all(|s| (s - 1.0).abs() < 1e-6),
        "{healthy:?}"
    );
    cfg.set_fault(2, CylinderFault::misfiring(1.0));
    let governed = cycle_speeds(&simulate(&cfg, 80).unwrap(), w0);
    cfg.governor_gain = 0.0;
    let open = cycle_speeds(&simulate(&cfg, 80).unwrap(), w0);
    let last = |v: &[f64]| v[v.len() - 1];
    assert!(last(&open) < 0.9, "open loop {}", last(&open));
    assert!(
        (last(&governed) - 1.0).abs() < 0.01,
        "governed {governed:?}"
    );
    assert!(governed.iter().all(|&s| s > 0.7), "{governed:?}");
}

#[test]
fn rough_road_and_cycle_variation_spread_the_stroke_energy_by_their_share_of_w() {
    for (rough, cv) in [(0.1, 0.0), (0.0, 0.05)] {
        let mut cfg = quiet("1-3-4-2", Wheel::W36_1, 3000.0, 0.5);
        cfg.noise.rough_road = rough;
        cfg.noise.cycle_variation = cv;
        cfg.seed = 2;
        let (sim, out) = run(&cfg, 120);
        let op = sim.operating_point().unwrap();
        let dk: Vec<f64> = stroke_energy(&out, op.inertia_at_tdc_kg_m2)
            .iter()
            .map(|s| s.1 / op.work_per_cylinder_j)
            .collect();
        let mean = dk.iter().sum::<f64>() / dk.len() as f64;
        let sd = (dk.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / dk.len() as f64).sqrt();
        // 4 cylinders: a stroke's mean indicated work is W, the road torque's sd over a
        // stroke is rough * W, the combustion's cv * W.
        let want = rough + cv;
        assert!((sd / want - 1.0).abs() < 0.15, "{rough} {cv}: sd {sd}");
        assert!(mean.abs() < 0.02, "{mean}");
        // The speed stays near the requested one (the load follows the cycle-mean speed).
        let cams = times(&out, Channel::Cam);
        let w =
            FOUR_PI / ((cams[cams.len() - 1] - cams[0]) as f64 * 1e-9 / (cams.len() - 1) as f64);
        assert!((w / op.mean_rad_s - 1.0).abs() < 0.01, "{w}");
    }
}

#[test]
fn gas_torque_fluctuation_falls_as_one_over_w_squared_and_inertia_takes_over_at_speed() {
    // Without reciprocating mass the energy swing over a stroke is a fixed function of the
    // angle (same IMEP at every speed: constant friction mep), so dw/w = dK / (J w^2).
    let pp = |rpm: f64, m_rec: f64| {
        let mut cfg = quiet("1-3-4-2", Wheel::W36_1, rpm, 0.3);
        let p = params(&mut cfg);
        p.fmep_pa = [100e3, 0.0, 0.0];
        p.reciprocating_mass_kg = m_rec;
        let sim = Simulator::new(cfg).unwrap();
        let op = sim.operating_point().unwrap();
        op.healthy_pp_rad_s / op.mean_rad_s
    };
    let (a, b) = (pp(3000.0, 0.0), pp(6000.0, 0.0));
    assert!((a / b / 4.0 - 1.0).abs() < 0.02, "{a} {b}");
    // With the default 0.5 kg the inertia's speed-independent ~1 % dominates at 6000 rpm.
    assert!(pp(6000.0, 0.5) > 3.0 * b, "{} vs {b}", pp(6000.0, 0.5));
}

mod energy_props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(8))]

        /// For any geometry, inertia and operating point, every stroke's kinetic-energy
        /// change is the work of the net torque (3 or 4 cylinders, constant friction mep,
        /// speed-independent load, random combustion gains). The ranges keep even six
        /// misfires in a row above the stall floor, which would add energy.
        #[test]
        fn stroke_energy_identity_holds_for_any_geometry(
            four in any::<bool>(),
            rpm in 2500.0f64..6000.0,
            load in 0.1f64..0.6,
            inertia in 0.12f64..0.4,
            m_rec in 0.0f64..1.0,
            lambda in 0.0f64..0.4,
            cr in 1.0f64..14.0,
            seed in any::<u64>(),
        ) {
            let mut cfg = energy_config(if four { "1-3-4-2" } else { "1-2-3" });
            cfg.rpm = rpm;
            cfg.load = load;
            cfg.seed = seed;
            let p = params(&mut cfg);
            p.inertia_kg_m2 = inertia;
            p.reciprocating_mass_kg = m_rec;
            p.rod_ratio = lambda;
            p.compression_ratio = cr;
            let n = cfg.cylinders() as f64;
            let (sim, out) = run(&cfg, 6);
            let op = sim.operating_point().unwrap();
            let resisting = (op.load_torque_nm + op.friction_torque_nm) * FOUR_PI / n;
            for (c, dk) in stroke_energy(&out, op.inertia_at_tdc_kg_m2) {
                let work = c.gain * op.work_per_cylinder_j - resisting;
                prop_assert!((dk - work).abs() < 1e-6 * op.work_per_cylinder_j, "{c:?}: {dk} vs {work}");
            }
        }
    }
}
