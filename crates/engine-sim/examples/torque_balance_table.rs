//! Figures of the torque-balance engine (default 2.0 l inline four, 36-1 wheel, ideal
//! sensor, no noise, governor off unless stated): healthy speed fluctuation, the speed drop of
//! a misfire and the tooth-period change it causes, at 800 / 2000 / 4000 / 6000 rpm and loads
//! 1.0 and 0.2; and, for comparison, the tooth-period change of the thesis dynamics.
//!
//! `cargo run --release -p engine-sim --example torque_balance_table`

use engine_sim::{
    CylinderFault, EngineConfig, FiringOrder, NoiseParams, SensorParams, SimOutput, Simulator,
};
use misfire::{Channel, Wheel};

const FOUR_PI: f64 = 4.0 * std::f64::consts::PI;

fn quiet(mut cfg: EngineConfig) -> EngineConfig {
    cfg.noise = NoiseParams::NONE;
    cfg.sensor = SensorParams::ideal();
    cfg.governor_gain = 0.0;
    cfg
}

fn physical(rpm: f64, load: f64) -> EngineConfig {
    quiet(EngineConfig::torque_balance(
        FiringOrder::common(4).unwrap(),
        Wheel::W36_1,
        rpm,
        load,
    ))
}

fn thesis(rpm: f64) -> EngineConfig {
    quiet(EngineConfig::new(
        FiringOrder::common(4).unwrap(),
        Wheel::W36_1,
        rpm,
    ))
}

fn run(cfg: &EngineConfig, cycles: u64) -> (Simulator, SimOutput) {
    let mut sim = Simulator::new(cfg.clone()).unwrap();
    let mut out = SimOutput::default();
    sim.run_cycles(cycles, &mut out);
    (sim, out)
}

fn crank(out: &SimOutput) -> Vec<u64> {
    out.events
        .iter()
        .filter(|e| e.channel == Channel::Crank)
        .map(|e| e.time_ns)
        .collect()
}

/// Whether the crank nearly stopped (a tooth interval, the gap included, over 10 mean tooth
/// periods, i.e. below 10 to 30 % of the mean speed): the
/// flywheel held less energy than the misfire took, the engine stalls (the model floors the
/// speed at 5 % and its figures mean nothing).
fn stalled(out: &SimOutput, w0: f64) -> bool {
    let pitch_ns = 10.0 * std::f64::consts::PI / 180.0 / w0 * 1e9;
    crank(out)
        .windows(2)
        .any(|w| (w[1] - w[0]) as f64 > 10.0 * pitch_ns)
}

fn with_fault(cfg: &EngineConfig, p: f64) -> EngineConfig {
    let mut c = cfg.clone();
    c.set_fault(1, CylinderFault::misfiring(p));
    c
}

/// An isolated misfire (cylinder 1 misfires at random, p = 0.08; the same seed without the
/// fault is the reference, identical up to the first misfire): the speed change over the
/// misfiring stroke (fraction of the mean) and the largest tooth-period change (ns) over
/// that stroke and the next.
fn isolated(cfg: &EngineConfig, w0: f64) -> Option<(f64, f64)> {
    let mut reference = cfg.clone();
    reference.seed = 1;
    let mut single = with_fault(&reference, 0.08);
    single.seed = 1;
    let (_, m) = run(&single, 60);
    let (_, r) = run(&reference, 60);
    if stalled(&m, w0) {
        return None;
    }
    let k = m
        .combustions
        .iter()
        .position(|c| c.misfire)
        .expect("a misfire");
    let drop = (m.combustions[k + 1].tdc_speed_rad_s - m.combustions[k].tdc_speed_rad_s) / w0;
    let (cm, cr) = (crank(&m), crank(&r));
    let (t0, t1) = (
        m.combustions[k].tdc_time_ns,
        m.combustions[k + 2].tdc_time_ns,
    );
    let mut dp: f64 = 0.0;
    for i in 1..cm.len().min(cr.len()) {
        if cm[i] > t0 && cm[i] <= t1 {
            let pm = (cm[i] - cm[i - 1]) as f64;
            let pr = (cr[i] - cr[i - 1]) as f64;
            dp = dp.max((pm - pr).abs());
        }
    }
    Some((drop, dp))
}

/// Continuous misfire of cylinder 1 after 60 cycles: the misfiring stroke's speed change
/// relative to the healthy strokes' (fraction of the mean) and the mean speed over the last
/// cycle (fraction of the requested).
fn continuous(cfg: &EngineConfig, w0: f64) -> Option<(f64, f64)> {
    let (_, c) = run(&with_fault(cfg, 1.0), 80);
    if stalled(&c, w0) {
        return None;
    }
    let strokes: Vec<(bool, f64)> = c
        .combustions
        .windows(2)
        .skip(4 * 60)
        .map(|w| {
            (
                w[0].misfire,
                (w[1].tdc_speed_rad_s - w[0].tdc_speed_rad_s) / w0,
            )
        })
        .collect();
    let mean = |f: bool| {
        let v: Vec<f64> = strokes.iter().filter(|s| s.0 == f).map(|s| s.1).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let n = c.combustions.len();
    let cycle_s = (c.combustions[n - 1].tdc_time_ns - c.combustions[n - 5].tdc_time_ns) as f64;
    Some((mean(true) - mean(false), FOUR_PI / (cycle_s * 1e-9) / w0))
}

fn cell(x: Option<f64>, scale: f64, digits: usize) -> String {
    match x {
        Some(v) => format!("{:.*}", digits, v * scale),
        None => "stall".to_string(),
    }
}

fn main() {
    println!("Torque-balance dynamics, default 2.0 l I4, 36-1 wheel, noise-free, governor off");
    println!("(except the last column: default governor gain 0.5).");
    println!();
    println!(
        "| rpm | load | IMEP bar | W J | healthy pp % | isolated misfire: stroke drop % | tooth-period change us | / 0.5 us | continuous: stroke drop % | mean speed % (gov off) | mean speed % (gov 0.5) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for load in [1.0, 0.2] {
        for rpm in [800.0, 2000.0, 4000.0, 6000.0] {
            let cfg = physical(rpm, load);
            let (sim, _) = run(&cfg, 1);
            let op = sim.operating_point().unwrap();
            let w0 = op.mean_rad_s;
            let iso = isolated(&cfg, w0);
            let cont = continuous(&cfg, w0);
            let mut governed = cfg.clone();
            governed.governor_gain = 0.5;
            let gov = continuous(&governed, w0);
            println!(
                "| {rpm:.0} | {load:.1} | {:.2} | {:.0} | {:.2} | {} | {} | {} | {} | {} | {} |",
                op.imep_pa / 1e5,
                op.work_per_cylinder_j,
                100.0 * op.healthy_pp_rad_s / w0,
                cell(iso.map(|x| x.0), 100.0, 2),
                cell(iso.map(|x| x.1), 1e-3, 2),
                cell(iso.map(|x| x.1), 1.0 / 500.0, 1),
                cell(cont.map(|x| x.0), 100.0, 2),
                cell(cont.map(|x| x.1), 100.0, 1),
                cell(gov.map(|x| x.1), 100.0, 1),
            );
        }
    }
    println!();
    println!("Thesis dynamics (default calibration, load 1), same isolated misfire:");
    println!();
    println!("| rpm | healthy pp % | stroke drop % | tooth-period change us | / 0.5 us |");
    println!("|---|---|---|---|---|");
    for rpm in [800.0, 2000.0, 4000.0, 6000.0] {
        let cfg = thesis(rpm);
        let (sim, _) = run(&cfg, 1);
        let cal = sim.calibration();
        let (drop, dp) = isolated(&cfg, cal.mean_rad_s).expect("no stall");
        println!(
            "| {rpm:.0} | {:.3} | {:.3} | {:.3} | {:.2} |",
            100.0 * cal.healthy_pp_rad_s / cal.mean_rad_s,
            100.0 * drop,
            dp / 1000.0,
            dp / 500.0
        );
    }
}
