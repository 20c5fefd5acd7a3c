//! Throughput of the monitor core: tooth events per second and cost per engine cycle on a
//! synthetic 36-1, 4-cylinder, 3000 rpm stream (generated here, cylinder 3 misfiring), with
//! a baseline in the same run that only sums the tooth periods (the least any consumer of
//! the stream must do).
//!
//! Also: `MarkovCounters::limiting_q30` against its part-1 implementation (kept here as
//! `limiting_q30_part1`, u128 divisions in every iteration) in the same run, and the part-2
//! `Detector` (monitor + classifier + regulation + CUSUM) on the same stream.
//!
//! `cargo bench -p misfire --bench monitor`

#[path = "../tests/support/synth.rs"]
mod synth;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use misfire::{
    Channel, Detector, DetectorConfig, MarkovCounters, Monitor, MonitorConfig, Profile, ToothEvent,
    Wheel,
};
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

/// The part-1 `limiting_q30` (u128 division per element per iteration), for the ratio.
fn limiting_q30_part1<const N: usize>(f: &[[u32; N]; N], n: usize, max_iters: u32) -> [u32; N] {
    const ONE: u64 = 1 << 30;
    let mut pi = [0u64; N];
    for p in pi.iter_mut().take(n) {
        *p = ONE / n as u64;
    }
    let mut rows = [0u64; N];
    for i in 0..n {
        rows[i] = f[i][..n].iter().map(|&x| u64::from(x)).sum();
    }
    for _ in 0..max_iters {
        let mut next = [0u64; N];
        for i in 0..n {
            let half = pi[i] / 2;
            next[i] += pi[i] - half;
            if rows[i] == 0 {
                for x in next.iter_mut().take(n) {
                    *x += half / n as u64;
                }
            } else {
                for j in 0..n {
                    next[j] +=
                        ((u128::from(half) * u128::from(f[i][j])) / u128::from(rows[i])) as u64;
                }
            }
        }
        let sum: u64 = next[..n].iter().sum();
        if sum < ONE {
            let (k, _) = next[..n]
                .iter()
                .enumerate()
                .max_by_key(|(_, v)| **v)
                .unwrap_or((0, &0));
            next[k] += ONE - sum;
        }
        if next == pi {
            break;
        }
        pi = next;
    }
    let mut out = [0u32; N];
    for i in 0..n {
        out[i] = pi[i].min(ONE) as u32;
    }
    out
}

fn bench_limiting(c: &mut Criterion) {
    // The thesis's Eq 7.5 counts and 64 iterations (the dongle's LIMIT_ITERATIONS budget).
    let f = [
        [294, 10, 6, 3],
        [11, 76, 9, 5],
        [5, 12, 105, 4],
        [2, 4, 6, 40],
    ];
    let m = MarkovCounters::<4>::from_counts(4, f);
    let new = m.limiting_q30(64);
    let old = limiting_q30_part1(&f, 4, 64);
    eprintln!("limiting_q30(64) Eq 7.5: part 2 {new:?}, part 1 {old:?}");
    let mut g = c.benchmark_group("limiting_q30_64_iterations");
    g.sample_size(30);
    g.measurement_time(std::time::Duration::from_secs(2));
    g.bench_function("part2", |b| b.iter(|| black_box(&m).limiting_q30(64)));
    g.bench_function("part1", |b| {
        b.iter(|| limiting_q30_part1(black_box(&f), 4, 64))
    });
    g.finish();
}

fn bench_detector(c: &mut Criterion, events: &[ToothEvent]) {
    let cfg = DetectorConfig::new(config());
    let profile = Profile::identity(4, 300);
    let mut g = c.benchmark_group("detector");
    g.sample_size(20);
    g.measurement_time(std::time::Duration::from_secs(3));
    g.throughput(Throughput::Elements(events.len() as u64));
    g.bench_function("handle", |b| {
        b.iter(|| {
            let mut d = Detector::new(cfg, Some(profile)).unwrap();
            for &e in events {
                black_box(d.handle(e));
            }
            d.counts().0[0]
        })
    });
    g.finish();
    eprintln!(
        "size_of Detector<4> = {} B",
        std::mem::size_of::<Detector<4>>()
    );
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
    bench_limiting(c);
    bench_detector(c, &events);
}

criterion_group!(benches, bench);
criterion_main!(benches);
