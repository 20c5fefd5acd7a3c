//! ISO 15765-2 / ISO 15765-4 conformance of `obd-isotp`, timing checked exactly on a
//! virtual clock. Every test name starts with the clause it checks.

use obd_isotp::addressing::Addressing;
use obd_isotp::timing::{N_AR, N_AS, N_BS, N_CR, P2_CAN, P2_STAR_CAN};
use obd_isotp::{
    Config, EcuEndpoint, Error, Event, ObdRequest, Receiver, RequestError, SendError, Sender,
    StMin, Target,
};
use obd_wire::{CanFrame, CanId, Duration, Instant};

#[path = "isotp_conformance/obd_requests.rs"]
mod obd_requests;

const TESTER_TX: CanId = CanId::Standard(0x7E0);
const ECU_TX: CanId = CanId::Standard(0x7E8);
const US: Duration = Duration::from_micros(1);

/// A classic frame padded to 8 bytes with 0xAA.
fn frame(id: CanId, bytes: &[u8]) -> CanFrame {
    let mut data = [0xAA; 8];
    data[..bytes.len()].copy_from_slice(bytes);
    CanFrame::new(id, &data).unwrap()
}

fn events<const N: usize>(s: &mut Sender<N>) -> Vec<Event> {
    std::iter::from_fn(|| s.next_event()).collect()
}

fn rx_events<const N: usize>(r: &mut Receiver<N>) -> Vec<Event> {
    std::iter::from_fn(|| r.next_event()).collect()
}

/// A sender that took `payload` and put its first frame (or single frame) out at t = 0.
fn first_frame_sent(config: Config, payload: &[u8]) -> Sender<64> {
    let mut s = Sender::new(config, ECU_TX);
    s.send(payload).unwrap();
    s.poll(t(0)).unwrap();
    s
}

fn t(ms: u64) -> Instant {
    Instant(1_000_000) + Duration::from_millis(ms)
}

/// Subtracts one microsecond.
fn just_before(i: Instant) -> Instant {
    Instant(i.0 - US.0)
}

/// ISO 15765-4 network layer timing values (§6.3.2 / 2021 §10.2.1) and P2CAN / P2*CAN.
#[test]
fn iso15765_4_timing_constants() {
    assert_eq!(N_AS, Duration::from_millis(25));
    assert_eq!(N_AR, Duration::from_millis(25));
    assert_eq!(N_BS, Duration::from_millis(75));
    assert_eq!(N_CR, Duration::from_millis(150));
    assert_eq!(P2_CAN, Duration::from_millis(50));
    assert_eq!(P2_STAR_CAN, Duration::from_secs(5));
}

/// ISO 15765-2 §9.7 Table 16 N_Bs: the sender gives up exactly N_Bs after the first frame.
#[test]
fn iso15765_2_9_7_n_bs_expires_exactly_after_first_frame() {
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 20]).unwrap();
    assert!(s.poll(t(0)).is_some());
    assert_eq!(s.next_deadline(), Some(t(0) + N_BS));
    assert!(s.poll(just_before(t(0) + N_BS)).is_none());
    assert_eq!(events(&mut s), []);
    assert!(s.is_busy());
    s.poll(t(0) + N_BS);
    assert_eq!(events(&mut s), [Event::Error(Error::TimeoutBs)]);
    assert!(!s.is_busy());
}

/// ISO 15765-2 §9.7 N_Bs also runs after the last CF of a block (BS > 0).
#[test]
fn iso15765_2_9_7_n_bs_restarts_after_each_block() {
    let mut s = first_frame_sent(Config::OBD, &[1; 30]);
    s.on_frame(t(1), &frame(TESTER_TX, &[0x30, 0x01, 0x00]));
    assert_eq!(s.poll(t(1)).unwrap().data()[0], 0x21);
    assert_eq!(s.next_deadline(), Some(t(1) + N_BS));
    s.poll(t(1) + N_BS);
    assert_eq!(events(&mut s), [Event::Error(Error::TimeoutBs)]);
}

/// ISO 15765-2 §9.7 N_Cr: the receiver gives up exactly N_Cr after its flow control and
/// after each consecutive frame.
#[test]
fn iso15765_2_9_7_n_cr_expires_exactly_after_fc_and_after_each_cf() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x10, 0x14, 1, 2, 3, 4, 5, 6]));
    let fc = r.poll(t(0)).unwrap();
    assert_eq!(fc.id(), TESTER_TX);
    assert_eq!(r.next_deadline(), Some(t(0) + N_CR));
    r.on_frame(t(10), &frame(ECU_TX, &[0x21, 7, 8, 9, 10, 11, 12, 13]));
    assert_eq!(r.next_deadline(), Some(t(10) + N_CR));
    r.poll(just_before(t(10) + N_CR));
    assert!(r.is_busy());
    r.poll(t(10) + N_CR);
    assert_eq!(
        rx_events(&mut r),
        [
            Event::FirstFrameReceived { len: 20 },
            Event::Error(Error::TimeoutCr)
        ]
    );
    assert!(!r.is_busy());
    assert_eq!(r.message(), None);
}

/// ISO 15765-2 §9.7 N_As: with transmit confirmation on, an unconfirmed frame fails
/// exactly N_As after it was handed to the driver.
#[test]
fn iso15765_2_9_7_n_as_expires_without_transmit_confirmation() {
    let config = Config {
        tx_confirm: true,
        ..Config::OBD
    };
    let mut s = first_frame_sent(config, &[1, 2]);
    assert_eq!(s.next_deadline(), Some(t(0) + N_AS));
    s.poll(just_before(t(0) + N_AS));
    assert_eq!(events(&mut s), []);
    s.poll(t(0) + N_AS);
    assert_eq!(events(&mut s), [Event::Error(Error::TimeoutAs)]);

    // Confirmed in time: the transfer completes at the confirmation.
    s.send(&[1, 2]).unwrap();
    s.poll(t(100)).unwrap();
    s.on_tx_done(t(101));
    assert_eq!(events(&mut s), [Event::Sent]);
}

/// ISO 15765-2 §9.7 N_Ar: the receiver's flow control must be confirmed within N_Ar.
#[test]
fn iso15765_2_9_7_n_ar_expires_without_fc_confirmation() {
    let config = Config {
        tx_confirm: true,
        ..Config::OBD
    };
    let mut r: Receiver<64> = Receiver::new(config, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x10, 0x14, 1, 2, 3, 4, 5, 6]));
    r.poll(t(0)).unwrap();
    assert_eq!(r.next_deadline(), Some(t(0) + N_AR));
    r.poll(t(0) + N_AR);
    assert_eq!(
        rx_events(&mut r),
        [
            Event::FirstFrameReceived { len: 20 },
            Event::Error(Error::TimeoutAr)
        ]
    );
    // Confirmed: N_Cr starts at the confirmation.
    r.on_frame(t(100), &frame(ECU_TX, &[0x10, 0x14, 1, 2, 3, 4, 5, 6]));
    r.poll(t(100)).unwrap();
    r.on_tx_done(t(102));
    assert_eq!(r.next_deadline(), Some(t(102) + N_CR));
}

/// ISO 15765-2 §9.6.4.3: SN starts at 1 after the FF, counts to 15 and wraps to 0.
#[test]
fn iso15765_2_9_6_4_3_sequence_number_wraps_after_15() {
    let payload: Vec<u8> = (0..6 + 7 * 18).map(|i| i as u8).collect();
    let mut s: Sender<256> = Sender::new(Config::OBD, ECU_TX);
    let mut r: Receiver<256> = Receiver::new(Config::OBD, TESTER_TX);
    s.send(&payload).unwrap();
    let ff = s.poll(t(0)).unwrap();
    r.on_frame(t(0), &ff);
    let fc = r.poll(t(0)).unwrap();
    s.on_frame(t(0), &fc);
    let mut sns = Vec::new();
    while let Some(cf) = s.poll(t(0)) {
        sns.push(cf.data()[0]);
        r.on_frame(t(0), &cf);
    }
    let expected: Vec<u8> = (1..=18u8).map(|i| 0x20 | (i & 0x0F)).collect();
    assert_eq!(sns, expected);
    assert_eq!(sns[14..17], [0x2F, 0x20, 0x21]);
    assert_eq!(r.message(), Some(&payload[..]));
}

/// ISO 15765-2 §9.6.4.3: a CF with the wrong SN aborts the reception (N_WRONG_SN); later
/// CFs of that message are ignored.
#[test]
fn iso15765_2_9_6_4_3_wrong_sequence_number_aborts() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x10, 0x14, 1, 2, 3, 4, 5, 6]));
    r.poll(t(0)).unwrap();
    r.on_frame(t(1), &frame(ECU_TX, &[0x22, 7, 8, 9, 10, 11, 12, 13]));
    r.on_frame(t(2), &frame(ECU_TX, &[0x21, 7, 8, 9, 10, 11, 12, 13]));
    assert_eq!(
        rx_events(&mut r),
        [
            Event::FirstFrameReceived { len: 20 },
            Event::Error(Error::WrongSequenceNumber {
                expected: 1,
                got: 2
            })
        ]
    );
    assert!(!r.is_busy());
    assert_eq!(r.message(), None);
}

/// ISO 15765-2 §9.6.5.1 / N_WFTmax: each FC.WAIT restarts N_Bs; one WAIT more than
/// N_WFTmax aborts with N_WFT_OVRN.
#[test]
fn iso15765_2_9_6_5_1_wait_frames_are_bounded() {
    let config = Config {
        max_wait_frames: 3,
        ..Config::OBD
    };
    let mut s = first_frame_sent(config, &[1; 20]);
    for i in 1..=3 {
        s.on_frame(t(50 * i), &frame(TESTER_TX, &[0x31, 0, 0]));
        assert_eq!(s.next_deadline(), Some(t(50 * i) + N_BS));
        s.poll(t(50 * i));
        assert_eq!(events(&mut s), []);
    }
    s.on_frame(t(200), &frame(TESTER_TX, &[0x31, 0, 0]));
    assert_eq!(events(&mut s), [Event::Error(Error::WaitLimitExceeded)]);
    assert!(!s.is_busy());
}

/// ISO 15765-2 §9.6.5.1: after WAITs, a CTS resumes the transfer.
#[test]
fn iso15765_2_9_6_5_1_wait_then_continue() {
    let mut s = first_frame_sent(Config::OBD, &[1; 20]);
    s.on_frame(t(70), &frame(TESTER_TX, &[0x31, 0, 0]));
    s.poll(t(100));
    assert_eq!(events(&mut s), []);
    s.on_frame(t(140), &frame(TESTER_TX, &[0x30, 0, 0]));
    assert_eq!(s.poll(t(140)).unwrap().data()[0], 0x21);
    assert_eq!(s.poll(t(140)).unwrap().data()[0], 0x22);
    assert_eq!(events(&mut s), [Event::Sent]);
}

/// ISO 15765-2 §9.6.5.1: FC.OVFLW aborts the transfer (N_BUFFER_OVFLW).
#[test]
fn iso15765_2_9_6_5_1_overflow_aborts_transfer() {
    let mut s = first_frame_sent(Config::OBD, &[1; 20]);
    s.on_frame(t(1), &frame(TESTER_TX, &[0x32, 0, 0]));
    assert_eq!(events(&mut s), [Event::Error(Error::PeerOverflow)]);
    assert!(s.poll(t(2)).is_none());
}

/// ISO 15765-2 §9.6.5.1: a reserved flow status aborts the transfer (N_INVALID_FS).
#[test]
fn iso15765_2_9_6_5_1_reserved_flow_status_aborts() {
    let mut s = first_frame_sent(Config::OBD, &[1; 20]);
    s.on_frame(t(1), &frame(TESTER_TX, &[0x35, 0, 0]));
    assert_eq!(events(&mut s), [Event::Error(Error::InvalidFlowStatus(5))]);
}

/// ISO 15765-2 §9.6.5.4: the sender asks to be polled exactly STmin after each CF, for
/// the millisecond codes, the 100-900 µs codes, and reserved codes (127 ms).
#[test]
fn iso15765_2_9_6_5_4_st_min_spacing_exact() {
    for (code, gap) in [
        (0x14u8, Duration::from_millis(20)),
        (0xF5, Duration::from_micros(500)),
        (0xF1, Duration::from_micros(100)),
        (0x80, Duration::from_millis(127)),
        (0xFA, Duration::from_millis(127)),
    ] {
        let mut s = first_frame_sent(Config::OBD, &[1; 27]);
        s.on_frame(t(5), &frame(TESTER_TX, &[0x30, 0, code]));
        assert_eq!(s.poll(t(5)).unwrap().data()[0], 0x21);
        assert_eq!(s.next_deadline(), Some(t(5) + gap), "STmin {code:#04x}");
        assert!(s.poll(just_before(t(5) + gap)).is_none());
        assert_eq!(s.poll(t(5) + gap).unwrap().data()[0], 0x22);
        assert_eq!(s.next_deadline(), Some(t(5) + gap + gap));
    }
    assert!(StMin(0x80).is_reserved());
}

/// ISO 15765-2 §9.6.5.3: with BS = 2 the sender stops after two CFs until the next FC,
/// and the receiver sends that FC after every second CF.
#[test]
fn iso15765_2_9_6_5_3_block_size() {
    let mut s = first_frame_sent(Config::OBD, &[9; 34]);
    s.on_frame(t(1), &frame(TESTER_TX, &[0x30, 2, 0]));
    assert!(s.poll(t(1)).is_some());
    assert!(s.poll(t(1)).is_some());
    assert!(s.poll(t(1)).is_none());
    assert_eq!(s.next_deadline(), Some(t(1) + N_BS));

    let config = Config {
        block_size: 2,
        ..Config::OBD
    };
    let mut r: Receiver<64> = Receiver::new(config, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x10, 34, 0, 0, 0, 0, 0, 0]));
    assert_eq!(r.poll(t(0)).unwrap().data()[..3], [0x30, 2, 0]);
    r.on_frame(t(1), &frame(ECU_TX, &[0x21, 0, 0, 0, 0, 0, 0, 0]));
    assert!(r.poll(t(1)).is_none());
    r.on_frame(t(2), &frame(ECU_TX, &[0x22, 0, 0, 0, 0, 0, 0, 0]));
    assert_eq!(r.poll(t(2)).unwrap().data()[..3], [0x30, 2, 0]);
}

/// ISO 15765-2 §9.8.3 Table 23: a SF during a segmented reception ends it with
/// N_UNEXP_PDU and is processed as a new reception.
#[test]
fn iso15765_2_9_8_3_single_frame_during_reception() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x10, 0x14, 1, 2, 3, 4, 5, 6]));
    r.poll(t(0)).unwrap();
    r.on_frame(t(1), &frame(ECU_TX, &[0x03, 0x41, 0x0D, 0x32]));
    assert_eq!(
        rx_events(&mut r),
        [
            Event::FirstFrameReceived { len: 20 },
            Event::Error(Error::UnexpectedPdu),
            Event::Received { len: 3 }
        ]
    );
    assert_eq!(r.message(), Some(&[0x41, 0x0D, 0x32][..]));
    assert!(!r.is_busy());
}

/// ISO 15765-2 §9.8.3 Table 23: a FF during a segmented reception ends it with
/// N_UNEXP_PDU and starts the new one.
#[test]
fn iso15765_2_9_8_3_first_frame_during_reception() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x10, 0x14, 1, 2, 3, 4, 5, 6]));
    r.poll(t(0)).unwrap();
    r.on_frame(t(1), &frame(ECU_TX, &[0x10, 0x09, 9, 9, 9, 9, 9, 9]));
    assert!(r.poll(t(1)).is_some());
    r.on_frame(t(2), &frame(ECU_TX, &[0x21, 8, 7, 6]));
    assert_eq!(r.message(), Some(&[9, 9, 9, 9, 9, 9, 8, 7, 6][..]));
    assert!(rx_events(&mut r).contains(&Event::Error(Error::UnexpectedPdu)));
}

/// ISO 15765-2 §9.8.3 Table 23: a CF while idle, an FC at a receiver, an FC at a sender
/// that is not waiting for one, and unknown N_PCI types are ignored.
#[test]
fn iso15765_2_9_8_3_stray_frames_are_ignored() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER_TX);
    r.on_frame(t(0), &frame(ECU_TX, &[0x21, 1, 2, 3, 4, 5, 6, 7]));
    r.on_frame(t(0), &frame(ECU_TX, &[0x30, 0, 0]));
    r.on_frame(t(0), &frame(ECU_TX, &[0x40, 0, 0]));
    r.on_frame(t(0), &frame(ECU_TX, &[0xF3, 0, 0]));
    assert_eq!(rx_events(&mut r), []);
    assert!(!r.is_busy());
    assert!(r.poll(t(0)).is_none());

    let mut s = first_frame_sent(Config::OBD, &[1; 40]);
    s.on_frame(t(1), &frame(TESTER_TX, &[0x30, 0, 10]));
    s.poll(t(1)).unwrap();
    // Mid-block: another FC is not awaited and must not change STmin.
    s.on_frame(t(2), &frame(TESTER_TX, &[0x30, 0, 0]));
    assert_eq!(s.next_deadline(), Some(t(11)));
}

/// ISO 15765-4 (DLC 8 for all diagnostic frames): frames with DLC < 8 are ignored.
#[test]
fn iso15765_4_short_dlc_frames_are_ignored() {
    let mut r: Receiver<64> = Receiver::new(Config::OBD, TESTER_TX);
    r.on_frame(t(0), &CanFrame::new(ECU_TX, &[0x02, 0x41, 0x00]).unwrap());
    assert_eq!(rx_events(&mut r), []);
    let mut s = first_frame_sent(Config::OBD, &[1; 20]);
    s.on_frame(t(1), &CanFrame::new(TESTER_TX, &[0x30, 0, 0]).unwrap());
    assert!(s.poll(t(1)).is_none());
}
