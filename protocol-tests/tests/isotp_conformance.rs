//! ISO 15765-2 / ISO 15765-4 conformance of `obd-isotp`, timing checked exactly on a
//! virtual clock. Every test name starts with the clause it checks.

use obd_isotp::addressing::Addressing;
use obd_isotp::timing::{N_AR, N_AS, N_BS, N_CR, P2_CAN, P2_STAR_CAN};
use obd_isotp::{
    Config, EcuEndpoint, Error, Event, ObdRequest, Receiver, RequestError, SendError, Sender,
    StMin, Target,
};
use obd_wire::{CanFrame, CanId, Duration, Instant};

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
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 30]).unwrap();
    s.poll(t(0)).unwrap();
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
    let mut s: Sender<64> = Sender::new(config, ECU_TX);
    s.send(&[1, 2]).unwrap();
    s.poll(t(0)).unwrap();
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
    let mut s: Sender<64> = Sender::new(config, ECU_TX);
    s.send(&[1; 20]).unwrap();
    s.poll(t(0)).unwrap();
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
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 20]).unwrap();
    s.poll(t(0)).unwrap();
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
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 20]).unwrap();
    s.poll(t(0)).unwrap();
    s.on_frame(t(1), &frame(TESTER_TX, &[0x32, 0, 0]));
    assert_eq!(events(&mut s), [Event::Error(Error::PeerOverflow)]);
    assert!(s.poll(t(2)).is_none());
}

/// ISO 15765-2 §9.6.5.1: a reserved flow status aborts the transfer (N_INVALID_FS).
#[test]
fn iso15765_2_9_6_5_1_reserved_flow_status_aborts() {
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 20]).unwrap();
    s.poll(t(0)).unwrap();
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
        let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
        s.send(&[1; 27]).unwrap();
        s.poll(t(0)).unwrap();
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
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[9; 34]).unwrap();
    s.poll(t(0)).unwrap();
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

    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 40]).unwrap();
    s.poll(t(0)).unwrap();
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
    let mut s: Sender<64> = Sender::new(Config::OBD, ECU_TX);
    s.send(&[1; 20]).unwrap();
    s.poll(t(0)).unwrap();
    s.on_frame(t(1), &CanFrame::new(TESTER_TX, &[0x30, 0, 0]).unwrap());
    assert!(s.poll(t(1)).is_none());
}

/// A simulated bus: the tester's request machine and any number of ECU endpoints, each ECU
/// answering its request with a fixed response after `delay`.
struct Bus<'a> {
    now: Instant,
    log: Vec<(Instant, CanFrame)>,
    ecus: Vec<SimEcu<'a>>,
}

/// One ECU on the simulated bus: its endpoint, its canned response and reply delay, when
/// the reply is due, and every event its endpoint reported.
struct SimEcu<'a> {
    endpoint: EcuEndpoint<256>,
    response: &'a [u8],
    delay: Duration,
    due: Option<Instant>,
    events: Vec<Event>,
}

impl<'a> Bus<'a> {
    fn new(now: Instant) -> Self {
        Bus {
            now,
            log: Vec::new(),
            ecus: Vec::new(),
        }
    }

    fn ecu(&mut self, addressing: Addressing, ecu: u8, response: &'a [u8], delay: Duration) {
        self.ecus.push(SimEcu {
            endpoint: EcuEndpoint::new(Config::OBD, addressing, ecu).unwrap(),
            response,
            delay,
            due: None,
            events: Vec::new(),
        });
    }

    /// Runs until the request is finished.
    fn run<const E: usize, const N: usize>(&mut self, req: &mut ObdRequest<E, N>) {
        for _ in 0..100_000 {
            loop {
                let mut out = Vec::new();
                if let Some(f) = req.poll(self.now) {
                    out.push(f);
                }
                for ecu in self.ecus.iter_mut() {
                    while let Some(ev) = ecu.endpoint.next_event() {
                        if let Event::Received { .. } = ev {
                            ecu.due = Some(self.now + ecu.delay);
                        }
                        ecu.events.push(ev);
                    }
                    if ecu.due.is_some_and(|d| d <= self.now) {
                        ecu.due = None;
                        ecu.endpoint.respond(ecu.response).unwrap();
                    }
                    if let Some(f) = ecu.endpoint.poll(self.now) {
                        out.push(f);
                    }
                }
                if out.is_empty() {
                    break;
                }
                for f in out {
                    self.log.push((self.now, f));
                    req.on_frame(self.now, &f);
                    for ecu in self.ecus.iter_mut() {
                        ecu.endpoint.on_frame(self.now, &f);
                    }
                }
            }
            if req.is_finished() {
                return;
            }
            let mut next = req.next_deadline();
            for ecu in &self.ecus {
                for d in [ecu.endpoint.next_deadline(), ecu.due]
                    .into_iter()
                    .flatten()
                {
                    next = Some(next.map_or(d, |n| n.min(d)));
                }
            }
            self.now = self
                .now
                .max(next.expect("a running request has a deadline"));
        }
        panic!("request did not finish");
    }
}

/// ISO 15765-4 §6.3.2.2: a functional request answered by two ECUs whose multi-frame
/// responses interleave; each is reassembled separately and gets its flow control on its
/// own physical request ID (0x7E0, 0x7E1); the window closes P2CAN after the last frame.
#[test]
fn iso15765_4_functional_request_two_ecus_interleaved_11_bit() {
    let mut req: ObdRequest<8, 256> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x09, 0x02],
    )
    .unwrap();
    let sent = req.poll(t(0)).unwrap();
    assert_eq!(sent.id(), CanId::Standard(0x7DF));
    assert_eq!(
        sent.data(),
        &[0x02, 0x09, 0x02, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA]
    );
    let (a, b) = (CanId::Standard(0x7E8), CanId::Standard(0x7E9));
    req.on_frame(
        t(5),
        &frame(a, &[0x10, 0x14, 0x49, 0x02, 0x01, b'A', b'A', b'A']),
    );
    req.on_frame(
        t(6),
        &frame(b, &[0x10, 0x14, 0x49, 0x02, 0x01, b'B', b'B', b'B']),
    );
    let fc1 = req.poll(t(6)).unwrap();
    let fc2 = req.poll(t(6)).unwrap();
    assert_eq!(fc1.id(), CanId::Standard(0x7E0));
    assert_eq!(fc2.id(), CanId::Standard(0x7E1));
    assert_eq!(fc1.data()[..3], [0x30, 0x00, 0x00]);
    req.on_frame(
        t(7),
        &frame(a, &[0x21, b'A', b'A', b'A', b'A', b'A', b'A', b'A']),
    );
    req.on_frame(
        t(7),
        &frame(b, &[0x21, b'B', b'B', b'B', b'B', b'B', b'B', b'B']),
    );
    req.on_frame(
        t(8),
        &frame(b, &[0x22, b'B', b'B', b'B', b'B', b'B', b'B', b'B']),
    );
    req.on_frame(
        t(9),
        &frame(a, &[0x22, b'A', b'A', b'A', b'A', b'A', b'A', b'A']),
    );
    assert!(req.poll(t(9)).is_none());
    assert_eq!(req.next_deadline(), Some(t(9) + P2_CAN));
    req.poll(just_before(t(9) + P2_CAN));
    assert!(!req.is_finished());
    req.poll(t(9) + P2_CAN);
    assert!(req.is_finished());
    let responses: Vec<_> = req.responses().collect();
    assert_eq!(responses.len(), 2);
    let mut want_a = vec![0x49, 0x02, 0x01];
    want_a.extend_from_slice(&[b'A'; 17]);
    let mut want_b = vec![0x49, 0x02, 0x01];
    want_b.extend_from_slice(&[b'B'; 17]);
    assert_eq!((responses[0].ecu, responses[0].response_id), (0, a));
    assert_eq!(responses[0].result, Ok(&want_a[..]));
    assert_eq!((responses[1].ecu, responses[1].response_id), (1, b));
    assert_eq!(responses[1].result, Ok(&want_b[..]));
}

/// ISO 15765-4 §6.3.2.2, 29-bit normal fixed addressing: request on 18DB33F1, responses
/// from 18DAF110 and 18DAF118, flow control to 18DA10F1 and 18DA18F1.
#[test]
fn iso15765_4_functional_request_two_ecus_29_bit() {
    let engine: Vec<u8> = (0..30).collect();
    let gearbox = [0x41, 0x00, 0x98, 0x18, 0x00, 0x01];
    let mut bus = Bus::new(t(0));
    bus.ecu(
        Addressing::Extended29,
        0x10,
        &engine,
        Duration::from_millis(3),
    );
    bus.ecu(
        Addressing::Extended29,
        0x18,
        &gearbox,
        Duration::from_millis(4),
    );
    let mut req: ObdRequest<8, 256> = ObdRequest::new(
        Config::OBD,
        Addressing::Extended29,
        Target::Functional,
        &[0x01, 0x00],
    )
    .unwrap();
    bus.run(&mut req);
    assert_eq!(bus.log[0].1.id(), CanId::Extended(0x18DB_33F1));
    let fc: Vec<CanId> = bus
        .log
        .iter()
        .filter(|(_, f)| f.data()[0] == 0x30)
        .map(|(_, f)| f.id())
        .collect();
    assert_eq!(fc, [CanId::Extended(0x18DA_10F1)]);
    let responses: Vec<_> = req.responses().collect();
    assert_eq!(responses.len(), 2);
    assert_eq!(responses[0].response_id, CanId::Extended(0x18DA_F110));
    assert_eq!(responses[0].result, Ok(&engine[..]));
    assert_eq!(responses[1].response_id, CanId::Extended(0x18DA_F118));
    assert_eq!(responses[1].result, Ok(&gearbox[..]));
    // Finished exactly P2CAN after the last frame on the bus.
    let last = bus.log.last().unwrap().0;
    assert_eq!(bus.now, last + P2_CAN);
}

/// ISO 15765-4 / SAE J1979 P2CAN: with no answer the request finishes exactly 50 ms after
/// it was sent, with no responses.
#[test]
fn iso15765_4_p2can_no_answer() {
    let mut req: ObdRequest<8, 64> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x01, 0x00],
    )
    .unwrap();
    req.poll(t(0)).unwrap();
    assert_eq!(req.next_deadline(), Some(t(0) + P2_CAN));
    req.poll(just_before(t(0) + P2_CAN));
    assert!(!req.is_finished());
    req.poll(t(0) + P2_CAN);
    assert!(req.is_finished());
    assert_eq!(req.responses().count(), 0);
    assert_eq!(req.failure(), None);
}

/// SAE J1979 / ISO 15765-4 P2*CAN: a response-pending NRC 0x78 extends the wait to 5 s;
/// the final response then closes the window P2CAN later.
#[test]
fn iso15765_4_response_pending_extends_to_p2_star() {
    let new = || -> ObdRequest<8, 64> {
        ObdRequest::new(
            Config::OBD,
            Addressing::Standard11,
            Target::Functional,
            &[0x04],
        )
        .unwrap()
    };
    let ecu = CanId::Standard(0x7E8);
    let mut req = new();
    req.poll(t(0)).unwrap();
    req.on_frame(t(10), &frame(ecu, &[0x03, 0x7F, 0x04, 0x78]));
    req.poll(t(10) + P2_CAN);
    assert!(!req.is_finished());
    assert_eq!(req.still_pending().collect::<Vec<_>>(), [0]);
    assert_eq!(req.next_deadline(), Some(t(10) + P2_STAR_CAN));
    req.poll(just_before(t(10) + P2_STAR_CAN));
    assert!(!req.is_finished());
    req.poll(t(10) + P2_STAR_CAN);
    assert!(req.is_finished());
    assert_eq!(req.responses().count(), 0);

    let mut req = new();
    req.poll(t(0)).unwrap();
    req.on_frame(t(10), &frame(ecu, &[0x03, 0x7F, 0x04, 0x78]));
    req.on_frame(t(3000), &frame(ecu, &[0x01, 0x44]));
    assert_eq!(req.next_deadline(), Some(t(3000) + P2_CAN));
    req.poll(t(3000) + P2_CAN);
    assert!(req.is_finished());
    let r: Vec<_> = req.responses().collect();
    assert_eq!(r[0].result, Ok(&[0x44][..]));
}

/// ISO 15765-4 §6.3.2.2 physical addressing: only the addressed ECU's responses count.
#[test]
fn iso15765_4_physical_request_accepts_only_target() {
    let mut req: ObdRequest<8, 64> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Physical(1),
        &[0x01, 0x0C],
    )
    .unwrap();
    assert_eq!(req.poll(t(0)).unwrap().id(), CanId::Standard(0x7E1));
    req.on_frame(
        t(1),
        &frame(CanId::Standard(0x7E8), &[0x04, 0x41, 0x0C, 0x10, 0x00]),
    );
    req.on_frame(
        t(2),
        &frame(CanId::Standard(0x7E9), &[0x04, 0x41, 0x0C, 0x20, 0x00]),
    );
    req.poll(t(2) + P2_CAN);
    assert!(req.is_finished());
    let r: Vec<_> = req.responses().collect();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].response_id, CanId::Standard(0x7E9));
    assert_eq!(r[0].result, Ok(&[0x41, 0x0C, 0x20, 0x00][..]));
    assert!(matches!(
        ObdRequest::<8, 64>::new(
            Config::OBD,
            Addressing::Standard11,
            Target::Physical(8),
            &[1]
        ),
        Err(RequestError::NoSuchEcu(8))
    ));
}

/// ISO 15765-2 §9.2.2: functional requests are single frames only.
#[test]
fn iso15765_2_9_2_2_functional_requests_are_single_frames() {
    let r = ObdRequest::<8, 64>::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x22; 8],
    );
    assert!(matches!(
        r,
        Err(RequestError::Send(SendError::NeedsSegmentation))
    ));
    // And an ECU ignores a first frame on the functional ID.
    let mut ecu: EcuEndpoint<64> =
        EcuEndpoint::new(Config::OBD, Addressing::Standard11, 0).unwrap();
    ecu.on_frame(
        t(0),
        &frame(CanId::Standard(0x7DF), &[0x10, 0x08, 1, 2, 3, 4, 5, 6]),
    );
    assert!(ecu.poll(t(0)).is_none());
    assert_eq!(ecu.next_event(), None);
}

/// ISO 15765-4 §6.3.2.2: more ECUs than the request tracks are counted, not mixed in.
#[test]
fn iso15765_4_ecu_limit_is_bounded() {
    let mut req: ObdRequest<2, 64> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x01, 0x00],
    )
    .unwrap();
    req.poll(t(0)).unwrap();
    for i in 0..3u16 {
        req.on_frame(
            t(1),
            &frame(CanId::Standard(0x7E8 + i), &[0x02, 0x41, 0x00]),
        );
    }
    assert_eq!(req.responses().count(), 2);
    assert_eq!(req.ignored_frames(), 1);
}

/// ISO 15765-2 §9.6.4.3 at OBD level: an ECU whose response has a sequence error is
/// reported with N_WRONG_SN while the other ECU's answer is delivered.
#[test]
fn iso15765_2_9_6_4_3_sequence_error_reported_per_ecu() {
    let mut req: ObdRequest<8, 64> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x09, 0x02],
    )
    .unwrap();
    req.poll(t(0)).unwrap();
    let (a, b) = (CanId::Standard(0x7E8), CanId::Standard(0x7E9));
    req.on_frame(t(1), &frame(a, &[0x10, 0x09, 1, 2, 3, 4, 5, 6]));
    req.on_frame(t(1), &frame(b, &[0x02, 0x41, 0x00]));
    while req.poll(t(1)).is_some() {}
    req.on_frame(t(2), &frame(a, &[0x23, 7, 8, 9]));
    req.poll(t(2) + P2_CAN);
    assert!(req.is_finished());
    let r: Vec<_> = req.responses().collect();
    assert_eq!(
        r[0].result,
        Err(Error::WrongSequenceNumber {
            expected: 1,
            got: 3
        })
    );
    assert_eq!(r[1].result, Ok(&[0x41, 0x00][..]));
}

/// SAE J1979 / ISO 15765-4 P2*CAN per ECU: each ECU's response-pending extends the wait
/// for that ECU only; once it answers, its P2*CAN no longer holds the window open.
#[test]
fn iso15765_4_response_pending_is_per_ecu() {
    let mut req: ObdRequest<8, 64> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x04],
    )
    .unwrap();
    let (a, b) = (CanId::Standard(0x7E8), CanId::Standard(0x7E9));
    req.poll(t(0)).unwrap();
    req.on_frame(t(10), &frame(a, &[0x03, 0x7F, 0x04, 0x78]));
    req.on_frame(t(1000), &frame(b, &[0x03, 0x7F, 0x04, 0x78]));
    // B answers finally; A still owes its answer until t(10) + 5 s.
    req.on_frame(t(1100), &frame(b, &[0x01, 0x44]));
    assert_eq!(req.next_deadline(), Some(t(10) + P2_STAR_CAN));
    req.poll(t(10) + P2_STAR_CAN);
    assert!(req.is_finished());
    assert_eq!(req.still_pending().collect::<Vec<_>>(), [0]);
    let r: Vec<_> = req.responses().collect();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].response_id, b);
}

/// ISO 15765-4 §6.3.2.2 end to end on the simulated bus, 11-bit: two ECU endpoints send
/// multi-frame VINs at the same time; the tester reassembles both and sends each its flow
/// control on 0x7E0 / 0x7E1, and each ECU receives only its own.
#[test]
fn iso15765_4_two_ecu_endpoints_answer_vin_11_bit() {
    let mut vin_a = vec![0x49, 0x02, 0x01];
    vin_a.extend_from_slice(b"WVWZZZ1KZAW000001");
    let mut vin_b = vec![0x49, 0x02, 0x01];
    vin_b.extend_from_slice(b"WVWZZZ1KZAW000002");
    let mut bus = Bus::new(t(0));
    bus.ecu(Addressing::Standard11, 0, &vin_a, Duration::from_millis(2));
    bus.ecu(Addressing::Standard11, 1, &vin_b, Duration::from_millis(2));
    let mut req: ObdRequest<8, 256> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x09, 0x02],
    )
    .unwrap();
    bus.run(&mut req);
    let ids: Vec<u32> = bus.log.iter().map(|(_, f)| f.id().raw()).collect();
    assert_eq!(ids[0], 0x7DF);
    // Both first frames go out at the same instant, then both flow controls.
    assert_eq!(ids[1..5], [0x7E8, 0x7E9, 0x7E0, 0x7E1]);
    let r: Vec<_> = req.responses().collect();
    assert_eq!(r.len(), 2);
    assert_eq!(r[0].result, Ok(&vin_a[..]));
    assert_eq!(r[1].result, Ok(&vin_b[..]));
    for ecu in &bus.ecus {
        assert_eq!(ecu.events, [Event::Received { len: 2 }, Event::Sent]);
        assert_eq!(ecu.endpoint.request(), Some(&[0x09, 0x02][..]));
    }
}

/// ISO 15765-2 §9.5.2 TX_DL: a TX_DL that is not a CAN FD length falls back to classic
/// 8-byte frames instead of producing unencodable frames.
#[test]
fn iso15765_2_9_5_2_invalid_tx_dl_falls_back_to_classic() {
    let config = Config {
        tx_dl: 10,
        ..Config::OBD
    };
    let mut s: Sender<64> = Sender::new(config, ECU_TX);
    let mut r: Receiver<64> = Receiver::new(config, TESTER_TX);
    s.send(&[5; 8]).unwrap();
    let ff = s.poll(t(0)).unwrap();
    assert!(!ff.is_fd());
    assert_eq!(ff.data()[..2], [0x10, 0x08]);
    r.on_frame(t(0), &ff);
    s.on_frame(t(0), &r.poll(t(0)).unwrap());
    r.on_frame(t(0), &s.poll(t(0)).unwrap());
    assert_eq!(r.message(), Some(&[5; 8][..]));
}

/// ISO 15765-2 §9.7 N_Ar at OBD level: with transmit confirmation, a confirmation goes to
/// the ECU whose flow control was sent last, and the other ECU's FC times out alone.
#[test]
fn iso15765_2_9_7_n_ar_confirmation_is_per_ecu() {
    let config = Config {
        tx_confirm: true,
        ..Config::OBD
    };
    let mut req: ObdRequest<8, 64> = ObdRequest::new(
        config,
        Addressing::Standard11,
        Target::Functional,
        &[0x09, 0x02],
    )
    .unwrap();
    req.poll(t(0)).unwrap();
    req.on_tx_done(t(0));
    let (a, b) = (CanId::Standard(0x7E8), CanId::Standard(0x7E9));
    req.on_frame(t(1), &frame(a, &[0x10, 0x09, 1, 2, 3, 4, 5, 6]));
    req.on_frame(t(1), &frame(b, &[0x10, 0x09, 1, 2, 3, 4, 5, 6]));
    assert_eq!(req.poll(t(1)).unwrap().id(), CanId::Standard(0x7E0));
    req.on_tx_done(t(2));
    assert_eq!(req.poll(t(2)).unwrap().id(), CanId::Standard(0x7E1));
    // No confirmation for 0x7E1's FC: it fails at exactly N_Ar.
    req.on_frame(t(3), &frame(a, &[0x21, 7, 8, 9]));
    req.poll(just_before(t(2) + N_AR));
    req.poll(t(2) + N_AR);
    req.poll(t(3) + P2_CAN);
    assert!(req.is_finished());
    let r: Vec<_> = req.responses().collect();
    assert_eq!(r[0].result, Ok(&[1, 2, 3, 4, 5, 6, 7, 8, 9][..]));
    assert_eq!(r[1].result, Err(Error::TimeoutAr));
}

/// SAE J1979: a response-pending NRC only counts for the service that was requested;
/// `7F <other SID> 78` is an ordinary (final) negative response.
#[test]
fn iso15765_4_response_pending_must_match_the_request_sid() {
    let mut req: ObdRequest<8, 64> = ObdRequest::new(
        Config::OBD,
        Addressing::Standard11,
        Target::Functional,
        &[0x04],
    )
    .unwrap();
    req.poll(t(0)).unwrap();
    req.on_frame(
        t(10),
        &frame(CanId::Standard(0x7E8), &[0x03, 0x7F, 0x01, 0x78]),
    );
    req.poll(t(10) + P2_CAN);
    assert!(req.is_finished());
    let r: Vec<_> = req.responses().collect();
    assert_eq!(r[0].result, Ok(&[0x7F, 0x01, 0x78][..]));
}
