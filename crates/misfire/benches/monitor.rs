//! Throughput of the monitor core: tooth events per second and cost per engine cycle on a
//! synthetic 36-1, 4-cylinder, 3000 rpm stream (generated here, cylinder 3 misfiring), with
//! a baseline in the same run that only sums the tooth periods (the least any consumer of
//! the stream must do).
//!
//! `cargo bench -p misfire --bench monitor`

#[path = "../tests/support/synth.rs"]
mod synth;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use misfire::{Channel, Monitor, MonitorConfig, ToothEvent, Wheel};
use std::hint::black_box;

const CYCLES: usize = 1000;

fn stream() -> Vec<ToothEvent> {
    let mut s = synth::Synth::new(4, &[1, 3, 4, 2], Wheel::W36_1, 3000.0);
    s.gains[2] = 0.0;
    s.generate(CYCLES)
}

fn config() -> MonitorConfig<4> {
    MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2])
}

fn run_monitor(events: &[ToothEvent]) -> u32 {
    let mut m = Monitor::new(config()).unwrap();
    for &e in events {
        black_box(m.handle(e));
    }
    m.markov().cycles()
}

fn sum_periods(events: &[ToothEvent]) -> u64 {
    let mut last = 0u64;
    let mut sum = 0u64;
    for e in events {
        if e.channel == Channel::Crank {
            sum = sum.wrapping_add(e.time_ns.wrapping_sub(last));
            last = e.time_ns;
        }
    }
    sum
}

fn bench(c: &mut Criterion) {
    let events = stream();
    let cycles = run_monitor(&events);
    assert!(cycles as usize > CYCLES - 5, "{cycles}");
    eprintln!(
        "stream: {} events, {} cycles; size_of Monitor<4> = {} B, MarkovCounters<4> = {} B",
        events.len(),
        cycles,
        std::mem::size_of::<Monitor<4>>(),
        std::mem::size_of::<misfire::MarkovCounters<4>>()
    );
    let mut g = c.benchmark_group("tooth_events");
    g.sample_size(20);
    g.measurement_time(std::time::Duration::from_secs(3));
    g.throughput(Throughput::Elements(events.len() as u64));
    g.bench_function("monitor", |b| b.iter(|| run_monitor(black_box(&events))));
    g.bench_function("baseline_sum_periods", |b| {
        b.iter(|| sum_periods(black_box(&events)))
    });
    g.finish();

    let mut g = c.benchmark_group("engine_cycles");
    g.sample_size(20);
    g.measurement_time(std::time::Duration::from_secs(3));
    g.throughput(Throughput::Elements(u64::from(cycles)));
    g.bench_function("monitor", |b| {
        b.iter_batched(
            || Monitor::new(config()).unwrap(),
            |mut m| {
                for &e in &events {
                    black_box(m.handle(e));
                }
                m
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
