//! Figures of the torque-balance engine (default 2.0 l inline four, 36-1 wheel, ideal sensor,
//! no noise): healthy speed fluctuation, the speed drop of a misfire and the tooth-period
//! change it causes, at 800 / 2000 / 4000 / 6000 rpm and loads 1.0 and 0.2.
//!
//! `cargo run --release -p engine-sim --example torque_balance_table`

use engine_sim::{
    CylinderFault, EngineConfig, FiringOrder, NoiseParams, SensorParams, SimOutput, Simulator,
};
use misfire::{Channel, Wheel};

fn config(rpm: f64, load: f64) -> EngineConfig {
    let mut cfg =
        EngineConfig::torque_balance(FiringOrder::common(4).unwrap(), Wheel::W36_1, rpm, load);
    cfg.noise = NoiseParams::NONE;
    cfg.sensor = SensorParams::ideal();
    cfg.governor_gain = 0.0;
    cfg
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

fn main() {
    println!(
        "{:>5} {:>5} {:>6} {:>7} {:>9} {:>10} {:>10} {:>11} {:>9} {:>8}",
        "rpm",
        "load",
        "IMEP",
        "W",
        "healthy",
        "misfire",
        "cont.mis",
        "mean drop",
        "tooth",
        "dP/0.5us"
    );
    println!(
        "{:>5} {:>5} {:>6} {:>7} {:>9} {:>10} {:>10} {:>11} {:>9} {:>8}",
        "", "", "bar", "J", "pp %", "stroke %", "stroke %", "cont. %", "dP us", ""
    );
    for load in [1.0, 0.2] {
        for rpm in [800.0, 2000.0, 4000.0, 6000.0] {
            let healthy = config(rpm, load);
            let (sim, h) = run(&healthy, 12);
            let op = sim.operating_point().unwrap();
            let w0 = op.mean_rad_s;
            // An isolated misfire: same seed, cylinder 1 misfires with p = 0.08; the misfire
            // stream is drawn on every combustion, so both runs agree up to the first one.
            let mut single = healthy.clone();
            single.set_fault(
                1,
                CylinderFault {
                    misfire_probability: 0.08,
                    gain: 1.0,
                },
            );
            single.seed = 1;
            let mut reference = healthy.clone();
            reference.seed = 1;
            let (_, m) = run(&single, 60);
            let (_, r) = run(&reference, 60);
            let k = m
                .combustions
                .iter()
                .position(|c| c.misfire)
                .expect("a misfire");
            let drop =
                (m.combustions[k + 1].tdc_speed_rad_s - m.combustions[k].tdc_speed_rad_s) / w0;
            // Largest tooth-period change over the misfiring stroke and the next one.
            let (cm, cr) = (crank(&m), crank(&r));
            let t0 = m.combustions[k].tdc_time_ns;
            let t1 = m.combustions[k + 2].tdc_time_ns;
            let mut dp: f64 = 0.0;
            for i in 1..cm.len().min(cr.len()) {
                if cm[i] > t0 && cm[i] <= t1 {
                    let pm = (cm[i] - cm[i - 1]) as f64;
                    let pr = (cr[i] - cr[i - 1]) as f64;
                    dp = dp.max((pm - pr).abs());
                }
            }
            // Continuous misfire of cylinder 1, steady state: the misfiring stroke's speed
            // change relative to the healthy strokes', and the fall of the mean speed.
            let mut cont = healthy.clone();
            cont.set_fault(
                1,
                CylinderFault {
                    misfire_probability: 1.0,
                    gain: 1.0,
                },
            );
            let (_, c) = run(&cont, 80);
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
            let cont_drop = mean(true) - mean(false);
            let cc = c.combustions.len();
            let mean_speed = 4.0 * std::f64::consts::PI
                / ((c.combustions[cc - 1].tdc_time_ns - c.combustions[cc - 5].tdc_time_ns) as f64
                    * 1e-9);
            let _ = h;
            println!(
                "{:>5.0} {:>5.1} {:>6.2} {:>7.1} {:>9.3} {:>10.3} {:>10.3} {:>11.2} {:>9.3} {:>8.2}",
                rpm,
                load,
                op.imep_pa / 1e5,
                op.work_per_cylinder_j,
                100.0 * op.healthy_pp_rad_s / w0,
                100.0 * drop,
                100.0 * cont_drop,
                100.0 * (1.0 - mean_speed / w0),
                dp / 1000.0,
                dp / 500.0
            );
        }
    }
}
