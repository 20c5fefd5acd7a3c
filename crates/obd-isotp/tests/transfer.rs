//! Sender and receiver, byte-exact on the bus (ISO 15765-2 §9.6, §9.7, §9.8).

mod common;

use common::{From, drive};
use obd_isotp::{Config, Error, Event, Receiver, SendError, Sender, StMin};
use obd_wire::{CanFrame, CanId, Duration, Instant};

const TESTER: CanId = CanId::Standard(0x7E0);
const ECU: CanId = CanId::Standard(0x7E8);

fn vin_response() -> Vec<u8> {
    let mut v = vec![0x49, 0x02, 0x01];
    v.extend_from_slice(b"1G1JC5444R7252367");
    v
}

#[test]
fn single_frame_is_padded_to_dlc_8() {
    let mut s: Sender<64> = Sender::new(Config::OBD, TESTER);
    let mut r: Receiver<64> = Receiver::new(Config::OBD, ECU);
    s.send(&[0x01, 0x00]).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    assert_eq!(log.frames.len(), 1);
    assert_eq!(
        log.frames[0].2.data(),
        &[0x02, 0x01, 0x00, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA]
    );
    assert_eq!(log.sender_events, [Event::Sent]);
    assert_eq!(log.receiver_events, [Event::Received { len: 2 }]);
    assert_eq!(r.message(), Some(&[0x01, 0x00][..]));
}

#[test]
fn unpadded_single_frame_uses_shortest_dlc() {
    let config = Config {
        padding: None,
        require_full_dlc: false,
        ..Config::OBD
    };
    let mut s: Sender<64> = Sender::new(config, TESTER);
    let mut r: Receiver<64> = Receiver::new(config, ECU);
    s.send(&[0x3E, 0x00]).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    assert_eq!(log.frames[0].2.data(), &[0x02, 0x3E, 0x00]);
    assert_eq!(r.message(), Some(&[0x3E, 0x00][..]));
}

#[test]
fn vin_multi_frame_byte_exact() {
    let vin = vin_response();
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU);
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER);
    s.send(&vin).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    let bytes: Vec<(From, &[u8])> = log.frames.iter().map(|(_, f, c)| (*f, c.data())).collect();
    assert_eq!(
        bytes,
        [
            (
                From::Sender,
                &[0x10, 0x14, 0x49, 0x02, 0x01, b'1', b'G', b'1'][..]
            ),
            (
                From::Receiver,
                &[0x30, 0x00, 0x00, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA][..]
            ),
            (
                From::Sender,
                &[0x21, b'J', b'C', b'5', b'4', b'4', b'4', b'R'][..]
            ),
            (
                From::Sender,
                &[0x22, b'7', b'2', b'5', b'2', b'3', b'6', b'7'][..]
            ),
        ]
    );
    assert_eq!(log.frames[1].2.id(), TESTER);
    assert_eq!(r.message(), Some(&vin[..]));
    assert_eq!(
        log.receiver_events,
        [
            Event::FirstFrameReceived { len: 20 },
            Event::Received { len: 20 }
        ]
    );
}

#[test]
fn last_consecutive_frame_is_padded() {
    let payload: Vec<u8> = (0..9).collect();
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU);
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER);
    s.send(&payload).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    assert_eq!(log.frames[0].2.data(), &[0x10, 0x09, 0, 1, 2, 3, 4, 5]);
    assert_eq!(
        log.frames[2].2.data(),
        &[0x21, 6, 7, 8, 0xAA, 0xAA, 0xAA, 0xAA]
    );
    assert_eq!(r.message(), Some(&payload[..]));
}

#[test]
fn block_size_and_st_min_in_flow_control() {
    let config = Config {
        block_size: 2,
        st_min: StMin(0x0A),
        ..Config::OBD
    };
    let payload: Vec<u8> = (0..40).collect();
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU);
    let mut r: Receiver<64> = Receiver::new(config, TESTER);
    s.send(&payload).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    let kinds: Vec<u8> = log.frames.iter().map(|(_, _, f)| f.data()[0]).collect();
    // FF, FC, CF1, CF2, FC, CF3, CF4, FC, CF5 (6 + 5*7 = 41 >= 40).
    assert_eq!(
        kinds,
        [0x10, 0x30, 0x21, 0x22, 0x30, 0x23, 0x24, 0x30, 0x25]
    );
    assert_eq!(log.frames[1].2.data()[..3], [0x30, 0x02, 0x0A]);
    // CF2 10 ms after CF1; the first CF after each FC is immediate.
    let t = |i: usize| log.frames[i].0;
    assert_eq!(t(3) - t(2), Duration::from_millis(10));
    assert_eq!(t(5), t(4));
    assert_eq!(r.message(), Some(&payload[..]));
}

#[test]
fn empty_and_oversized_messages_are_refused() {
    let mut s: Sender<16> = Sender::new(Config::OBD, TESTER);
    assert_eq!(s.send(&[]), Err(SendError::Empty));
    assert_eq!(
        s.send(&[0; 17]),
        Err(SendError::TooLong { len: 17, max: 16 })
    );
    assert_eq!(
        s.send_functional(&[0; 8]),
        Err(SendError::NeedsSegmentation)
    );
    s.send(&[1; 10]).unwrap();
    assert_eq!(s.send(&[1]), Err(SendError::Busy));
}

#[test]
fn receiver_refuses_too_long_first_frame_with_overflow() {
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU);
    let mut r: Receiver<16> = Receiver::new(Config::OBD, TESTER);
    s.send(&[7; 20]).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    assert_eq!(log.frames.len(), 2);
    assert_eq!(
        log.frames[1].2.data(),
        &[0x32, 0x00, 0x00, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA]
    );
    assert_eq!(log.sender_events, [Event::Error(Error::PeerOverflow)]);
    assert_eq!(
        log.receiver_events,
        [Event::Error(Error::BufferOverflow { len: 20 })]
    );
    assert_eq!(r.message(), None);
}

#[test]
fn can_fd_single_frame_escape_and_long_consecutive_frames() {
    let config = Config {
        tx_dl: 64,
        ..Config::OBD
    };
    let mut s: Sender<256> = Sender::new(config, ECU);
    let mut r: Receiver<256> = Receiver::new(config, TESTER);
    let small: Vec<u8> = (0..20).collect();
    s.send(&small).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    assert_eq!(log.frames.len(), 1);
    let f = log.frames[0].2;
    assert!(f.is_fd());
    assert_eq!(f.data().len(), 24);
    assert_eq!(&f.data()[..3], &[0x00, 20, 0]);
    assert_eq!(r.message(), Some(&small[..]));

    let big: Vec<u8> = (0..200).map(|i| i as u8).collect();
    s.send(&big).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    // FF carries 62, each CF 63, the last 12 + 1 header padded to 16.
    let lens: Vec<usize> = log.frames.iter().map(|(_, _, f)| f.data().len()).collect();
    assert_eq!(lens, [64, 8, 64, 64, 16]);
    assert_eq!(r.message(), Some(&big[..]));
}

#[test]
fn first_frame_escape_above_4095_bytes() {
    let payload: Vec<u8> = (0..5000).map(|i| (i * 7) as u8).collect();
    let mut s: Sender<5000> = Sender::new(Config::OBD, ECU);
    let mut r: Receiver<5000> = Receiver::new(Config::OBD, TESTER);
    s.send(&payload).unwrap();
    let log = drive(&mut s, &mut r, Instant::ZERO);
    assert_eq!(
        log.frames[0].2.data(),
        &[0x10, 0x00, 0x00, 0x00, 0x13, 0x88, payload[0], payload[1]]
    );
    assert_eq!(r.message(), Some(&payload[..]));
}

#[test]
fn short_frames_are_ignored_when_dlc_8_is_required() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER);
    let f = CanFrame::new(ECU, &[0x02, 0x41, 0x00]).unwrap();
    r.on_frame(Instant::ZERO, &f);
    assert_eq!(r.next_event(), None);
    assert_eq!(r.message(), None);
}

#[test]
fn tx_confirmation_gates_the_next_frame() {
    let config = Config {
        tx_confirm: true,
        ..Config::OBD
    };
    let mut s: Sender<64> = Sender::new(config, ECU);
    s.send(&[1; 20]).unwrap();
    let t0 = Instant(1_000);
    assert!(s.poll(t0).is_some());
    // Until confirmed the sender waits for N_As, not for a flow control.
    assert_eq!(s.next_deadline(), Some(t0 + Duration::from_millis(25)));
    let t1 = t0 + Duration::from_millis(3);
    s.on_tx_done(t1);
    assert_eq!(s.next_deadline(), Some(t1 + Duration::from_millis(75)));
}

/// Two full-duplex channels send multi-frame messages to each other at the same time, with
/// transmit confirmation routed to the half that produced each frame (ISO 15765-2 §9.8.3
/// full duplex).
#[test]
fn full_duplex_channels_with_tx_confirmation() {
    use obd_isotp::Channel;
    let config = Config {
        tx_confirm: true,
        ..Config::OBD
    };
    let mut tester: Channel<64, 64> = Channel::new(config, TESTER, ECU);
    let mut ecu: Channel<64, 64> = Channel::new(config, ECU, TESTER);
    let a: Vec<u8> = (0..30).collect();
    let b: Vec<u8> = (100..140).collect();
    tester.send(&a).unwrap();
    ecu.send(&b).unwrap();
    let mut now = Instant::ZERO;
    for _ in 0..1000 {
        if let Some(f) = tester.poll(now) {
            tester.on_tx_done(now);
            ecu.on_frame(now, &f);
        }
        if let Some(f) = ecu.poll(now) {
            ecu.on_tx_done(now);
            tester.on_frame(now, &f);
        }
        now += Duration::from_micros(100);
    }
    assert_eq!(ecu.message(), Some(&a[..]));
    assert_eq!(tester.message(), Some(&b[..]));
    let ev: Vec<Event> = std::iter::from_fn(|| tester.next_event()).collect();
    assert!(ev.contains(&Event::Sent));
    assert!(ev.contains(&Event::Received { len: 40 }));
    assert!(!ev.iter().any(|e| matches!(e, Event::Error(_))));
}

/// A flow control (or CF) that arrives before the driver's transmit confirmation implies
/// the confirmation: the transfer goes on instead of waiting for N_As / N_Ar.
#[test]
fn late_transmit_confirmation_is_implied_by_the_answer() {
    let config = Config {
        tx_confirm: true,
        ..Config::OBD
    };
    let mut s: Sender<64> = Sender::new(config, ECU);
    let mut r: Receiver<64> = Receiver::new(config, TESTER);
    s.send(&[3; 20]).unwrap();
    let t0 = Instant(0);
    let ff = s.poll(t0).unwrap();
    r.on_frame(t0, &ff);
    let fc = r.poll(t0).unwrap();
    s.on_frame(t0, &fc);
    let cf = s.poll(t0).unwrap();
    assert_eq!(cf.data()[0], 0x21);
    r.on_frame(t0, &cf);
    // The receiver is now waiting for CF 2 with N_Cr, not for an FC confirmation.
    assert_eq!(r.next_deadline(), Some(t0 + Duration::from_millis(150)));
}
