//! Physics of the torque-balance engine model (`Dynamics::TorqueBalance`): steady state,
//! energy balance, the misfire's energy signal, the reciprocating inertia torque, the load
//! and governor, determinism and validation.

use engine_sim::{
    CombustionEvent, CylinderFault, Dynamics, EngineConfig, FiringOrder, NoiseParams,
    PhysicalParams, SensorParams, SimOutput, Simulator,
};
use misfire::{Channel, Wheel};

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

fn times(out: &SimOutput, ch: Channel) -> Vec<u64> {
    out.events
        .iter()
        .filter(|e| e.channel == ch)
        .map(|e| e.time_ns)
        .collect()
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
    cfg.set_fault(
        1,
        CylinderFault {
            misfire_probability: 0.1,
            gain: 1.0,
        },
    );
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
        cfg.set_fault(
            1,
            CylinderFault {
                misfire_probability: 1.0,
                gain: 1.0,
            },
        );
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
