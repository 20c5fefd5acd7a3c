//! K-line figures: CPU cost per byte through the frame decoder and the assembler, and the
//! initialisation time each protocol costs on the virtual clock against the physical
//! minimum of ISO 9141-2 §5.3.1 / ISO 14230-2 §5.2.4 (computed, printed once).
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use obd_kline::assembler::{Assembled, FrameAssembler};
use obd_kline::ecu::{EcuConfig, EcuEvent, EcuResponder};
use obd_kline::frame::{Header, KwpAddressing};
use obd_kline::tester::Event;
use obd_kline::timing::*;
use obd_kline::{Frame, InitMode, Protocol, Tester, Trace, VirtualLine, decode};
use obd_wire::{Duration, Instant};
use std::hint::black_box;

/// Connects on the virtual line; returns (time to Connected, time to the end of the
/// first `01 00` exchange, CPU steps).
fn virtual_init(
    protocol: Protocol,
    ecu_protocol: Protocol,
) -> (Option<Duration>, Option<Duration>) {
    let mut line: VirtualLine<1> = VirtualLine::new(Tester::default());
    line.add_ecu(EcuResponder::new(EcuConfig::new(ecu_protocol, 0x10)));
    let mode = if protocol == Protocol::KwpFast {
        InitMode::Fast
    } else {
        InitMode::FiveBaud
    };
    line.tester.connect(Instant::ZERO, mode);
    let mut connected = None;
    let mut done = None;
    let limit = Instant::ZERO + Duration::from_secs(5);
    while let Some(t) = line.step(limit) {
        match t {
            Trace::Tester {
                at,
                event: Event::Connected { .. },
            } => {
                connected = Some(at - Instant::ZERO);
                line.tester.request(&[0x01, 0x00]).unwrap();
            }
            Trace::Tester {
                at,
                event: Event::RequestDone { .. },
            } => {
                done = Some(at - Instant::ZERO);
                break;
            }
            Trace::Tester {
                at,
                event: Event::Error(_),
            } => {
                done = Some(at - Instant::ZERO);
                break;
            }
            Trace::Ecu {
                event: EcuEvent::Request { .. },
                ..
            } => {
                let _ = line
                    .ecu_mut(0)
                    .unwrap()
                    .respond(&[0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13]);
            }
            _ => {}
        }
    }
    (connected, done)
}

fn ms(d: Duration) -> f64 {
    d.as_micros() as f64 / 1000.0
}

fn print_init_figures() {
    let b = BYTE_TIME;
    let bytes = |n: u64| Duration::from_micros(b.as_micros() * n);
    // 5-baud: W5 idle, 10 bits of 200 ms, then W1min sync W2min KB1 W3min KB2 W4min ~KB2
    // W4min ~addr, each byte one byte time.
    let five_min = W5 + FIVE_BAUD_BIT_TIMES + W1_MIN + W2_MIN + W3_MIN + W4_MIN + W4_MIN + bytes(5);
    // Fast: W5 idle, T_WuP, StartCommunication (5 bytes, P4min apart), P2min, 7-byte answer.
    let fast_min =
        W5 + T_WUP + bytes(5) + Duration::from_micros(4 * P4_MIN.as_micros()) + P2_MIN + bytes(7);
    println!("K-line init time, virtual clock vs physical minimum (incl. W5 300 ms idle):");
    for (name, p, min) in [
        ("ISO 9141-2 5-baud", Protocol::Iso9141, five_min),
        ("ISO 14230-4 5-baud", Protocol::Kwp5Baud, five_min),
        ("ISO 14230-4 fast", Protocol::KwpFast, fast_min),
    ] {
        let (c, d) = virtual_init(p, p);
        println!(
            "  {name:20} connected {:8.3} ms (physical min {:8.3} ms), first 01 00 done {:8.3} ms",
            ms(c.unwrap()),
            ms(min),
            ms(d.unwrap())
        );
    }
    println!(
        "  memory: Tester {} B, EcuResponder {} B, Event {} B, VirtualLine<2> {} B",
        std::mem::size_of::<Tester>(),
        std::mem::size_of::<EcuResponder>(),
        std::mem::size_of::<Event>(),
        std::mem::size_of::<VirtualLine<2>>()
    );
    // A failed attempt: what auto-detection pays for a protocol the vehicle lacks.
    let (_, fail_5) = virtual_init(Protocol::Iso9141, Protocol::KwpFast);
    let (_, fail_fast) = virtual_init(Protocol::KwpFast, Protocol::Iso9141);
    println!(
        "  failed attempt: 5-baud with no answer {:8.3} ms, fast init with no answer {:8.3} ms",
        ms(fail_5.unwrap()),
        ms(fail_fast.unwrap())
    );
}

const FIVE_BAUD_BIT_TIMES: Duration = obd_kline::five_baud::FIVE_BAUD_TIME;

fn bench(c: &mut Criterion) {
    print_init_figures();
    let iso = Frame {
        header: Header::iso9141_response(0x10),
        data: &[0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13, 0x00],
    }
    .to_vec()
    .unwrap();
    let big_data = [0xA5u8; 255];
    let big = Frame {
        header: Header::Kwp {
            addressing: KwpAddressing::Physical {
                target: 0xF1,
                source: 0x10,
            },
            length_byte: true,
        },
        data: &big_data,
    }
    .to_vec()
    .unwrap();
    let mut g = c.benchmark_group("kline_decode");
    for (name, bytes) in [("iso9141_11B", &iso[..]), ("kwp_260B", &big[..])] {
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_function(name, |bn| {
            bn.iter(|| decode(black_box(bytes)).unwrap().data.len())
        });
        g.bench_function(format!("{name}_assembled"), |bn| {
            bn.iter(|| {
                let mut asm = FrameAssembler::new();
                let mut now = Instant::ZERO;
                for &b in black_box(bytes) {
                    now += BYTE_TIME;
                    if asm.push(now, b) == Assembled::Complete {
                        break;
                    }
                }
                if asm.poll(now + Duration::from_millis(25)) == Assembled::Pending
                    && asm.bytes().len() != bytes.len()
                {
                    panic!("incomplete");
                }
                decode(asm.bytes()).unwrap().data.len()
            })
        });
    }
    g.finish();
    c.bench_function("kline_virtual_fast_init_and_0100", |bn| {
        bn.iter(|| virtual_init(Protocol::KwpFast, Protocol::KwpFast))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
