//! Simulator throughput: engine cycles per second (4 cylinders, 36-1 wheel, 800 rpm,
//! default noise and sensor), reported by criterion as elements (cycles) per second, for the
//! thesis dynamics and the torque-balance dynamics in the same run; and the cost of building
//! a simulator (its calibration) for each.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use engine_sim::{EngineConfig, FiringOrder, SimOutput, Simulator};
use misfire::Wheel;

fn bench(c: &mut Criterion) {
    let thesis = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 800.0);
    let physical =
        EngineConfig::torque_balance(FiringOrder::common(4).unwrap(), Wheel::W36_1, 800.0, 0.2);
    let mut g = c.benchmark_group("engine_sim");
    g.throughput(Throughput::Elements(100));
    for (name, cfg) in [("thesis", &thesis), ("torque_balance", &physical)] {
        g.bench_function(format!("100_cycles_4cyl_36-1_800rpm_{name}"), |b| {
            let mut sim = Simulator::new(cfg.clone()).unwrap();
            let mut out = SimOutput::default();
            b.iter(|| {
                out.events.clear();
                out.combustions.clear();
                sim.run_cycles(100, &mut out);
                out.events.len()
            })
        });
    }
    g.throughput(Throughput::Elements(1));
    for (name, cfg) in [("thesis", &thesis), ("torque_balance", &physical)] {
        g.bench_function(format!("new_with_calibration_{name}"), |b| {
            b.iter(|| {
                Simulator::new(cfg.clone())
                    .unwrap()
                    .calibration()
                    .mean_rad_s
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
