//! A 4095-byte ISO-TP transfer sender -> receiver in memory (ISO 15765-2 segmentation and
//! reassembly, BS 0, STmin 0), against a baseline that copies the same payload in 7-byte
//! chunks (the CAN payload per consecutive frame).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use obd_isotp::{Config, Receiver, Sender};
use obd_wire::{CanId, Instant};

const LEN: usize = 4095;

/// One whole transfer; returns the number of CAN frames exchanged.
fn transfer(payload: &[u8], sender: &mut Sender<LEN>, receiver: &mut Receiver<LEN>) -> usize {
    let now = Instant::ZERO;
    sender.send(payload).expect("idle sender");
    let mut frames = 0;
    loop {
        let mut moved = false;
        if let Some(f) = sender.poll(now) {
            receiver.on_frame(now, &f);
            frames += 1;
            moved = true;
        }
        if let Some(fc) = receiver.poll(now) {
            sender.on_frame(now, &fc);
            frames += 1;
            moved = true;
        }
        if !moved {
            break;
        }
    }
    while sender.next_event().is_some() {}
    while receiver.next_event().is_some() {}
    assert_eq!(receiver.message().map(<[u8]>::len), Some(LEN));
    frames
}

/// The baseline: copy the payload into a buffer 7 bytes at a time.
fn chunked_copy(payload: &[u8], out: &mut Vec<u8>) {
    out.clear();
    for chunk in payload.chunks(7) {
        out.extend_from_slice(black_box(chunk));
    }
}

fn bench(c: &mut Criterion) {
    let payload: Vec<u8> = (0..LEN).map(|i| i as u8).collect();
    let config = Config::OBD;
    let mut sender: Sender<LEN> = Sender::new(config, CanId::Standard(0x7E8));
    let mut receiver: Receiver<LEN> = Receiver::new(config, CanId::Standard(0x7E0));
    let frames = transfer(&payload, &mut sender, &mut receiver);
    eprintln!("frames per 4095-byte transfer: {frames}");

    let mut group = c.benchmark_group("isotp_4095");
    group.throughput(Throughput::Bytes(LEN as u64));
    group.bench_function("isotp_transfer", |b| {
        b.iter(|| transfer(black_box(&payload), &mut sender, &mut receiver))
    });
    let mut out = Vec::with_capacity(LEN);
    group.bench_function("baseline_7_byte_memcpy", |b| {
        b.iter(|| chunked_copy(black_box(&payload), &mut out))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
