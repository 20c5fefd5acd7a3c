//! The tester core driven by hand (no ECU model): error paths of ISO 9141-2 §5.2 /
//! ISO 14230-2 §5.2.4 initialisation, echo checking (ISO 9141-2 §5.1), and arbitrary input.

use obd_kline::ecu::{EcuConfig, EcuResponder};
use obd_kline::five_baud::{FiveBaudDecoder, FiveBaudError, runs};
use obd_kline::frame::Header;
use obd_kline::tester::{Event, LinkError, Tester};
use obd_kline::timing::*;
use obd_kline::{Frame, InitMode, LineAction, LineLevel, Protocol};
use obd_wire::{Duration, Instant};
use proptest::prelude::*;

/// Polls the tester at each of its deadlines up to `until`; returns the actions.
fn run_to(t: &mut Tester, from: Instant, until: Instant) -> Vec<(Instant, LineAction)> {
    let mut out = Vec::new();
    let mut now = from;
    loop {
        while let Some(a) = t.poll(now) {
            out.push((now, a));
        }
        match t.next_deadline() {
            Some(d) if d <= until => now = d.max(now + Duration::from_micros(1)),
            _ => return out,
        }
    }
}

fn events(t: &mut Tester) -> Vec<Event> {
    core::iter::from_fn(|| t.poll_event()).collect()
}

/// Runs a 5-baud init up to the end of the address byte; returns that time.
fn after_address(t: &mut Tester) -> Instant {
    t.connect(Instant::ZERO, InitMode::FiveBaud);
    let acts = run_to(t, Instant::ZERO, Instant(2_300_000));
    assert_eq!(
        acts.last().unwrap(),
        &(Instant(2_300_000), LineAction::Release)
    );
    Instant(2_300_000)
}

/// Feeds the sync and key bytes and answers the inverted key byte; returns when connected.
fn connect_iso9141(t: &mut Tester) -> Instant {
    let t0 = after_address(t);
    let mut now = t0 + Duration::from_millis(100);
    t.on_byte(now, 0x55);
    now += Duration::from_millis(10);
    t.on_byte(now, 0x08);
    now += Duration::from_millis(10);
    t.on_byte(now, 0x08);
    let acts = run_to(t, now, now + Duration::from_millis(40));
    assert_eq!(
        acts,
        [(now + TesterTiming::default().w4, LineAction::Send(0xF7))]
    );
    now = acts[0].0 + BYTE_TIME;
    t.on_byte(now, 0xF7);
    now += Duration::from_millis(30);
    t.on_byte(now, 0xCC);
    assert_eq!(
        events(t),
        [Event::Connected {
            protocol: Protocol::Iso9141,
            key_bytes: [8, 8]
        }]
    );
    now
}

/// ISO 9141-2 §5.2.3: a first byte other than 0x55 is a bad sync.
#[test]
fn bad_sync_is_reported() {
    let mut t = Tester::default();
    let t0 = after_address(&mut t);
    t.on_byte(t0 + Duration::from_millis(80), 0x12);
    assert_eq!(events(&mut t), [Event::Error(LinkError::BadSync(0x12))]);
    assert!(!t.is_connected());
    assert_eq!(t.next_deadline(), None);
}

/// ISO 9141-2 §5.2.4: key bytes other than 08 08, 94 94 or xx 8F are refused.
#[test]
fn unsupported_key_bytes() {
    let mut t = Tester::default();
    let t0 = after_address(&mut t);
    t.on_byte(t0 + Duration::from_millis(80), 0x55);
    t.on_byte(t0 + Duration::from_millis(90), 0x01);
    t.on_byte(t0 + Duration::from_millis(100), 0x02);
    assert_eq!(
        events(&mut t),
        [Event::Error(LinkError::UnsupportedKeyBytes([1, 2]))]
    );
}

/// ISO 9141-2 §5.3.1 W2 max: no key byte 1 within W2 is an error.
#[test]
fn missing_key_byte_after_w2_max() {
    let mut t = Tester::default();
    let t0 = after_address(&mut t);
    let sync = t0 + Duration::from_millis(80);
    t.on_byte(sync, 0x55);
    run_to(&mut t, sync, sync + Duration::from_millis(100));
    assert_eq!(events(&mut t), [Event::Error(LinkError::NoKeyBytes)]);
}

/// ISO 9141-2 §5.2.3: the ECU must answer the inverted key byte with 0xCC.
#[test]
fn bad_inverted_address() {
    let mut t = Tester::default();
    let t0 = after_address(&mut t);
    let mut now = t0 + Duration::from_millis(80);
    for b in [0x55, 0x94, 0x94] {
        t.on_byte(now, b);
        now += Duration::from_millis(5);
    }
    let acts = run_to(&mut t, now, now + Duration::from_millis(40));
    assert_eq!(acts[0].1, LineAction::Send(0x6B));
    t.on_byte(acts[0].0 + BYTE_TIME, 0x6B);
    t.on_byte(acts[0].0 + Duration::from_millis(30), 0x33);
    assert_eq!(
        events(&mut t),
        [Event::Error(LinkError::BadInvertedAddress(0x33))]
    );
}

/// ISO 9141-2 §5.1: an echo that differs from the byte sent is a bus error; the request
/// is abandoned and the tester stays connected.
#[test]
fn echo_mismatch_is_a_bus_error() {
    let mut t = Tester::default();
    let c = connect_iso9141(&mut t);
    t.request(&[0x01, 0x00]).unwrap();
    let acts = run_to(&mut t, c, c + P3_MIN);
    assert_eq!(acts, [(c + P3_MIN, LineAction::Send(0x68))]);
    t.on_byte(c + P3_MIN + BYTE_TIME, 0x69);
    assert_eq!(
        events(&mut t),
        [Event::Error(LinkError::EchoMismatch {
            sent: 0x68,
            got: 0x69
        })]
    );
    assert!(t.is_connected() && t.is_ready());
}

/// ISO 9141-2 §5.1: a missing echo times out (no hang).
#[test]
fn missing_echo_times_out() {
    let mut t = Tester::default();
    let c = connect_iso9141(&mut t);
    t.request(&[0x01, 0x00]).unwrap();
    let start = c + P3_MIN;
    run_to(&mut t, c, start + Duration::from_millis(30));
    assert_eq!(events(&mut t), [Event::Error(LinkError::EchoTimeout)]);
}

/// Sends the request `01 00` after connecting (each echo back one byte time after its
/// byte), then the ECU's `answer` bytes 1 ms apart; runs past the P2 window and returns
/// the events of the exchange.
fn exchange(answer: &[u8]) -> Vec<Event> {
    let mut t = Tester::default();
    let mut now = connect_iso9141(&mut t);
    events(&mut t);
    t.request(&[0x01, 0x00]).unwrap();
    let mut sent = 0;
    while sent < 6 {
        let d = t.next_deadline().expect("the request is due");
        now = d.max(now);
        while let Some(a) = t.poll(now) {
            if let LineAction::Send(b) = a {
                now += BYTE_TIME;
                t.on_byte(now, b);
                sent += 1;
            }
        }
    }
    now += Duration::from_millis(30);
    for &b in answer {
        t.on_byte(now, b);
        now += Duration::from_millis(1);
    }
    run_to(&mut t, now, now + Duration::from_millis(200));
    events(&mut t)
}

/// ISO 14230-3 §4.4: `7F sid 21` (busy, repeat request) is reported, not shown as an answer.
#[test]
fn busy_repeat_is_reported() {
    let ev = exchange(&[0x48, 0x6B, 0x10, 0x7F, 0x01, 0x21, 0x64]);
    assert_eq!(
        ev.first(),
        Some(&Event::BusyRepeat {
            source: 0x10,
            sid: 0x01
        }),
        "{ev:?}"
    );
    assert!(
        !ev.iter().any(|e| matches!(e, Event::Response { .. })),
        "{ev:?}"
    );
}

/// ISO 9141-2 §6: a response with a bad checksum is reported with its bytes, then its error.
#[test]
fn bad_frame_is_reported_with_its_bytes() {
    let bad = [0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x3F, 0xB8, 0x13, 0x00];
    let ev = exchange(&bad);
    assert!(
        matches!(&ev[..], [Event::BadFrame { bytes }, Event::Error(LinkError::Frame(_)), ..] if bytes[..] == bad),
        "{ev:?}"
    );
}

/// ISO 14230-2 §5.2.4.2: a negative StartCommunication response `7F 81 xx` is reported.
#[test]
fn start_communication_rejected() {
    let mut t = Tester::default();
    t.connect(Instant::ZERO, InitMode::Fast);
    let mut now = Instant::ZERO;
    let mut sent = 0;
    while sent < 5 {
        let (at, b) = loop {
            if let Some(LineAction::Send(b)) = t.poll(now) {
                break (now, b);
            }
            now = t.next_deadline().unwrap().max(now);
        };
        now = at + BYTE_TIME;
        t.on_byte(now, b);
        sent += 1;
    }
    let nrc = Frame {
        header: Header::kwp_response(0x10),
        data: &[0x7F, 0x81, 0x10],
    }
    .to_vec()
    .unwrap();
    for b in nrc {
        now += Duration::from_millis(2);
        t.on_byte(now, b);
    }
    assert_eq!(
        events(&mut t),
        [Event::Error(LinkError::StartCommunicationRejected(0x10))]
    );
}

/// Requests need a session and one at a time.
#[test]
fn request_preconditions() {
    let mut t = Tester::default();
    assert!(t.request(&[1, 0]).is_err());
    let _ = connect_iso9141(&mut t);
    assert!(
        t.request(&[0; 8]).is_err(),
        "ISO 9141-2 carries 7 data bytes"
    );
    t.request(&[1, 0]).unwrap();
    assert!(t.request(&[1, 0]).is_err(), "one at a time");
}

/// ISO 9141-2 §5.2.2: every address encodes to 10 bits and decodes back from its edges.
#[test]
fn five_baud_every_address_roundtrips() {
    for addr in 0..=255u8 {
        let mut now = Instant(1_000);
        let mut dec = FiveBaudDecoder::new(now);
        let r = runs(addr);
        assert_eq!(r.iter().map(|x| x.1 as u32).sum::<u32>(), 10);
        for (i, (level, bits)) in r.iter().enumerate() {
            if i > 0 {
                dec.on_edge(now, *level).unwrap();
            }
            now += Duration::from_micros(FIVE_BAUD_BIT.as_micros() * *bits as u64);
        }
        assert_eq!(dec.end(), now);
        assert_eq!(dec.finish(), Ok(addr));
    }
}

/// ISO 9141-2 §5.2.2: a level that lasts no whole number of bits is not an address.
#[test]
fn five_baud_bad_bit_time() {
    let mut dec = FiveBaudDecoder::new(Instant::ZERO);
    assert_eq!(
        dec.on_edge(Instant(300_000), LineLevel::High),
        Err(FiveBaudError::BadBitTime(Duration::from_millis(300)))
    );
}

#[derive(Clone, Debug)]
enum Input {
    Byte(u8),
    Level(bool),
    Request(Vec<u8>),
    Connect(bool),
}

fn input() -> impl Strategy<Value = (u32, Input)> {
    (
        0u32..400_000,
        prop_oneof![
            4 => any::<u8>().prop_map(Input::Byte),
            1 => any::<bool>().prop_map(Input::Level),
            1 => proptest::collection::vec(any::<u8>(), 0..10).prop_map(Input::Request),
            1 => any::<bool>().prop_map(Input::Connect),
        ],
    )
}

proptest! {
    /// Garbage bytes, levels and requests at any times: the tester and an ECU of each kind
    /// return typed errors, never panic, and never ask to be polled in the past forever.
    #[test]
    fn garbage_never_panics(inputs in proptest::collection::vec(input(), 0..200)) {
        let mut t = Tester::default();
        let mut ecus = [
            EcuResponder::new(EcuConfig::new(Protocol::Iso9141, 0x10)),
            EcuResponder::new(EcuConfig::new(Protocol::Kwp5Baud, 0x10)),
            EcuResponder::new(EcuConfig::new(Protocol::KwpFast, 0x10)),
        ];
        let mut now = Instant::ZERO;
        for (dt, inp) in inputs {
            now += Duration::from_micros(dt as u64);
            match inp {
                Input::Byte(b) => {
                    t.on_byte(now, b);
                    for e in &mut ecus { e.on_byte(now, b); }
                }
                Input::Level(h) => {
                    let l = if h { LineLevel::High } else { LineLevel::Low };
                    for e in &mut ecus { e.on_line_level(now, l); }
                }
                Input::Request(d) => {
                    let _ = t.request(&d);
                    for e in &mut ecus { let _ = e.respond(&d); }
                }
                Input::Connect(fast) => {
                    t.connect(now, if fast { InitMode::Fast } else { InitMode::FiveBaud });
                }
            }
            let mut n = 0;
            while t.poll(now).is_some() { n += 1; prop_assert!(n < 16); }
            for e in &mut ecus {
                let mut n = 0;
                while e.poll(now).is_some() { n += 1; prop_assert!(n < 16); }
                while e.poll_event().is_some() {}
            }
            while t.poll_event().is_some() {}
        }
    }
}
