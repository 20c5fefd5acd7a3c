//! Cost of the J1979 decoders on typical responses (criterion). Run with
//! `cargo bench -p obd-service --bench decode`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use obd_service::dtc_list::{DtcKind, dtcs};
use obd_service::{Dtc, Framing, describe, mode06, pid, vehinfo};

fn benches(c: &mut Criterion) {
    // Six PIDs in one CAN response: rpm, speed, coolant, load, throttle, IAT.
    let six = [
        0x41, 0x0C, 0x1A, 0xF8, 0x0D, 0x32, 0x05, 0x7B, 0x04, 0x33, 0x11, 0x33, 0x0F, 0x3C,
    ];
    c.bench_function("service01_six_pids", |b| {
        b.iter(|| {
            pid::current_data(black_box(&six))
                .unwrap()
                .filter(Result::is_ok)
                .count()
        })
    });
    let rpm = [0x41, 0x0C, 0x1A, 0xF8];
    c.bench_function("service01_rpm", |b| {
        b.iter(|| pid::current_data(black_box(&rpm)).unwrap().next())
    });
    let mut dtc_msg = vec![0x43, 20];
    for i in 0..20u16 {
        dtc_msg.extend_from_slice(&(0x0100 + i * 7).to_be_bytes());
    }
    c.bench_function("service03_20_dtcs", |b| {
        b.iter(|| {
            dtcs(DtcKind::Stored, Framing::Can, black_box(&dtc_msg))
                .unwrap()
                .count()
        })
    });
    c.bench_function("dtc_description_lookup", |b| {
        b.iter(|| describe(black_box(Dtc(0x0455))))
    });
    let m06 = [
        0x46, 0xA4, 0x0B, 0x24, 0x00, 0x05, 0x00, 0x00, 0xFF, 0xFF, 0xA4, 0x0C, 0x24, 0x00, 0x0E,
        0x00, 0x00, 0xFF, 0xFF,
    ];
    c.bench_function("service06_two_results", |b| {
        b.iter(|| mode06::can_results(black_box(&m06)).unwrap().count())
    });
    let mut vin = vec![0x49, 0x02, 0x01];
    vin.extend_from_slice(b"1G1JC5444R7252367");
    c.bench_function("service09_vin_can", |b| {
        b.iter(|| vehinfo::vin(Framing::Can, [black_box(vin.as_slice())]))
    });
    let garbage: Vec<u8> = (0..64u32).map(|i| (i * 37 + 11) as u8).collect();
    c.bench_function("all_decoders_64_garbage_bytes", |b| {
        b.iter(|| obd_service::fuzzing::all_decoders(black_box(&garbage)))
    });
}

criterion_group!(decode, benches);
criterion_main!(decode);
