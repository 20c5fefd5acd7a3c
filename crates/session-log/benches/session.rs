//! Costs of recording, reading, replaying and exporting: per recorded exchange (to memory
//! and to a real file flushed per line), reading a 10 000-exchange recording, one replayed
//! request, and exporting an hour of three PIDs at 1 Hz to CSV and SVG.
//!
//! `cargo bench -p session-log --bench session`

use std::hint::black_box;
use std::time::Duration;

#[path = "../tests/common/mod.rs"]
mod common;

use common::Shared;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use obd_service::{EcuReply, Framing, Transport};
use session_log::export::{ChartOptions, LiveSeries, SeriesId, csv_long, csv_wide, svg_chart};
use session_log::{Pacing, Recorder, Recording, ReplayTransport, SessionInfo, VirtualClock};

fn info() -> SessionInfo {
    SessionInfo {
        device: "bench".into(),
        protocol: None,
        framing: Framing::Can,
    }
}

fn reply(i: u32) -> Result<Vec<EcuReply>, obd_service::TransportError> {
    Ok(vec![EcuReply {
        ecu: "7E8".parse().unwrap(),
        data: vec![0x41, 0x0C, (i >> 8) as u8, i as u8, 0x0D, 0x32, 0x05, 0x7B],
    }])
}

fn recording_bytes(n: u32) -> Vec<u8> {
    let out = Shared::default();
    let clock = VirtualClock::new();
    let rec = Recorder::to_writer(out.clone(), &info(), clock.clone(), 0).unwrap();
    for i in 0..n {
        let p = rec.request(&[0x01, 0x0C, 0x0D, 0x05]);
        clock.advance(obd_wire::Duration::from_millis(40));
        rec.response(p, &reply(i));
    }
    out.bytes()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("record");
    g.throughput(Throughput::Elements(1));
    let rec = Recorder::to_writer(std::io::sink(), &info(), VirtualClock::new(), 0).unwrap();
    let r = reply(3200);
    g.bench_function("exchange_to_memory", |b| {
        b.iter(|| {
            let p = rec.request(black_box(&[0x01, 0x0C, 0x0D, 0x05]));
            rec.response(p, black_box(&r));
        })
    });
    let path =
        std::env::temp_dir().join(format!("session-log-bench-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let file_rec = Recorder::append(&path, &info()).unwrap();
    g.bench_function("exchange_to_file_flushed", |b| {
        b.iter(|| {
            let p = file_rec.request(black_box(&[0x01, 0x0C, 0x0D, 0x05]));
            file_rec.response(p, black_box(&r));
        })
    });
    drop(file_rec);
    let _ = std::fs::remove_file(&path);
    g.finish();

    let bytes = recording_bytes(10_000);
    let mut g = c.benchmark_group("read");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("recording_10k_exchanges", |b| {
        b.iter(|| Recording::from_bytes(black_box(&bytes)).unwrap())
    });
    g.finish();

    let recording = Recording::from_bytes(&bytes).unwrap();
    let mut replay = ReplayTransport::new(&recording, Pacing::Instant).unwrap();
    c.bench_function("replay/request", |b| {
        b.iter(|| {
            replay
                .request(black_box(&[0x01, 0x0C, 0x0D, 0x05]))
                .unwrap()
        })
    });

    let mut series = LiveSeries::new();
    let e = "7E8".parse().unwrap();
    for i in 0..3600 {
        let t = f64::from(i);
        series.push_sample(
            SeriesId::pid(e, 0x0C, "Engine speed", "rpm", "rpm"),
            t,
            800.0 + (t / 60.0).sin() * 2000.0,
        );
        series.push_sample(
            SeriesId::pid(e, 0x0D, "Vehicle speed", "speed", "km/h"),
            t,
            50.0 + (t / 90.0).cos() * 40.0,
        );
        series.push_sample(
            SeriesId::pid(e, 0x05, "Engine coolant temperature", "coolant", "°C"),
            t,
            20.0 + (t / 40.0).min(70.0),
        );
    }
    let mut g = c.benchmark_group("export_hour_3pids_1hz");
    g.bench_function("csv_long", |b| b.iter(|| csv_long(black_box(&series))));
    g.bench_function("csv_wide", |b| b.iter(|| csv_wide(black_box(&series))));
    g.bench_function("svg_chart", |b| {
        b.iter(|| svg_chart(black_box(&series), &ChartOptions::default()))
    });
    g.finish();
    let svg = svg_chart(&series, &ChartOptions::default());
    println!(
        "svg of an hour of 3 PIDs: {} bytes; recording of 10k exchanges: {} bytes",
        svg.len(),
        bytes.len()
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
