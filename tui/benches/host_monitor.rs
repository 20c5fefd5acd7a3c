//! Throughput of the Misfire screen's host-side monitor (`obdkit::misfire_live::HostMonitor`:
//! misfire::detector::Detector plus the flagged-cycle chain and the regulation windows) on
//! engine-sim tooth events, the same events as the dongle's `OBKT` lines (crank teeth and cam
//! edges unwrapped on one time line), and the cost of one screen view.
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
    // The same stream as tap lines: 32-bit microsecond times, running counters.
    let (mut crank, mut cam) = (0u16, 0u16);
    let lines: Vec<elm327::tap::TapLine> = events
        .iter()
        .map(|e| {
            let time_low = (e.time_ns / 1000) as u32;
            match e.channel {
                misfire::Channel::Cam => {
                    cam = cam.wrapping_add(1);
                    elm327::tap::TapLine::Cam {
                        time_low,
                        edge: cam,
                    }
                }
                _ => {
                    crank = crank.wrapping_add(1);
                    elm327::tap::TapLine::Tooth {
                        time_low,
                        tooth: crank,
                    }
                }
            }
        })
        .collect();
    g.bench_function("600_cycles_800rpm_36-1_tap_lines", |b| {
        b.iter(|| {
            let mut m = HostMonitor::new(&setup, "bench".into(), Vec::new()).unwrap();
            for l in &lines {
                m.push_tap_line(l);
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
