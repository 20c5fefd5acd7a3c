//! Throughput of the Misfire screen's host-side monitor (`obdkit::misfire_live::HostMonitor`:
//! misfire::live::LiveTap plus the flagged-cycle chain) on engine-sim tooth events, and the
//! cost of one screen view.
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use engine_sim::{EngineConfig, FiringOrder, SimOutput, Simulator};
use obdkit::misfire_live::{EngineSetup, HostMonitor};

fn bench(c: &mut Criterion) {
    let setup = EngineSetup::sim_car();
    let cfg = EngineConfig::new(FiringOrder::parse("1-3-4-2").unwrap(), setup.wheel, 800.0);
    let mut out = SimOutput::default();
    Simulator::new(cfg).unwrap().run_cycles(600, &mut out);
    let events = out.events;
    let mut g = c.benchmark_group("host_monitor");
    g.throughput(Throughput::Elements(events.len() as u64));
    g.sample_size(10);
    g.bench_function("600_cycles_800rpm_36-1", |b| {
        b.iter(|| {
            let mut m = HostMonitor::new(&setup, "bench".into(), Vec::new()).unwrap();
            for e in &events {
                m.push(*e);
            }
            m.events()
        })
    });
    g.finish();
    let mut m = HostMonitor::new(&setup, "bench".into(), Vec::new()).unwrap();
    for e in &events {
        m.push(*e);
    }
    c.bench_function("host_monitor_view", |b| b.iter(|| m.view()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
