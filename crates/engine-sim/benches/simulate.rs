//! Simulator throughput: engine cycles per second (4 cylinders, 36-1 wheel, 800 rpm,
//! default noise and sensor), reported by criterion as elements (cycles) per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use engine_sim::{EngineConfig, FiringOrder, SimOutput, Simulator};
use misfire::Wheel;

fn bench(c: &mut Criterion) {
    let cfg = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 800.0);
    let mut g = c.benchmark_group("engine_sim");
    g.throughput(Throughput::Elements(100));
    g.bench_function("100_cycles_4cyl_36-1_800rpm", |b| {
        let mut sim = Simulator::new(cfg.clone()).unwrap();
        let mut out = SimOutput::default();
        b.iter(|| {
            out.events.clear();
            out.combustions.clear();
            sim.run_cycles(100, &mut out);
            out.events.len()
        })
    });
    g.bench_function("new_with_calibration", |b| {
        b.iter(|| Simulator::new(cfg.clone()).unwrap().calibration().scale)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
