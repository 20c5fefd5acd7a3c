//! Speed of the reply grammar, the AT grammar and the interpreter (criterion).
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use elm327::Protocol;
use elm327::at::AtCommand;
use elm327::reply::{ReplyFormat, parse_response};
use std::hint::black_box;

const VIN_H0: &[u8] =
    b"014\r0: 49 02 01 31 44 34\r1: 47 50 30 30 52 35 35\r2: 42 31 32 33 34 35 36\r\r";
const TWO_ECUS_H1: &[u8] = b"7E8064100BE3FA813\r7E906410098180001\r\r";

fn bench(c: &mut Criterion) {
    let h0 = ReplyFormat {
        protocol: Protocol::Can11_500,
        headers: false,
        caf: true,
        dlc: false,
    };
    let h1 = ReplyFormat {
        headers: true,
        ..h0
    };
    c.bench_function("parse VIN multi-frame (headers off)", |b| {
        b.iter(|| parse_response(black_box(VIN_H0), &h0).unwrap())
    });
    c.bench_function("parse 0100 from two ECUs (headers on, S0)", |b| {
        b.iter(|| parse_response(black_box(TWO_ECUS_H1), &h1).unwrap())
    });
    c.bench_function("parse AT SH 7E0", |b| {
        b.iter(|| AtCommand::parse(black_box(b"AT SH 7E0")).unwrap())
    });
    c.bench_function("interpreter: AT command line in, reply out", |b| {
        let mut i = elm327::dongle::Interpreter::new();
        let mut bus = Bus;
        let mut out = [0u8; 64];
        b.iter(|| {
            i.receive(black_box(b"ATH1\r"), obd_wire::Instant(0), &mut bus);
            i.read_output(&mut out)
        })
    });
}

struct Bus;
impl elm327::tap::TapSource for Bus {}
impl elm327::dongle::ObdBus for Bus {
    fn transmit(
        &mut self,
        _: Protocol,
        _: elm327::dongle::TxFrame<'_>,
        _: obd_wire::Instant,
    ) -> Result<(), elm327::dongle::BusFault> {
        Ok(())
    }
    fn init(&mut self, _: Protocol, _: obd_wire::Instant) -> Result<(), elm327::dongle::BusFault> {
        Ok(())
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
