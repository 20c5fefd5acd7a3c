//! Fault injection: the real tester stacks against a misbehaving simulated vehicle return a
//! typed error or recover as the standards say; never a panic, never a hang (the virtual
//! clock bounds every wait).

use devices::sim::SimTransport;
use ecu_sim::fault::Faults;
use ecu_sim::server::EcuKind;
use ecu_sim::{Protocol, Scenario};
use obd_service::{Transport, TransportError};
use obd_wire::Duration;
use protocol_tests::*;

const CAN: [Protocol; 2] = [Protocol::Can11_500, Protocol::Can29_250];
const KLINE: [Protocol; 3] = [Protocol::Iso9141_2, Protocol::Kwp5Baud, Protocol::KwpFast];

fn engine_faults(f: Faults) -> Faults {
    Faults {
        target: Some(EcuKind::Engine),
        ..f
    }
}

/// A tester connected (`01 00` answered) to the healthy car on `p`, whose ECUs then
/// misbehave as `faults` says.
fn connected_with(p: Protocol, faults: Faults) -> SimTransport {
    let mut t = open(p, Scenario::Healthy);
    ask(&mut t, &[0x01, 0x00]);
    t.set_faults(faults);
    t
}

/// ISO 15765-4 §6.3.2 / ISO 14230-4 P2*: `7F SID 78` (response pending) extends the wait
/// to P2* (5 s); the final answer is returned, the pending messages are not.
#[test]
fn nrc78_response_pending_is_waited_out_on_can_and_kline() {
    for p in CAN.into_iter().chain(KLINE) {
        let mut t = connected_with(
            p,
            engine_faults(Faults {
                response_pending: 2,
                ..Faults::default()
            }),
        );
        let (r, d) = timed(&mut t, |t| ask(t, &[0x09, 0x02]));
        let m = from(&r, engine_id(p));
        assert!(!m.is_empty(), "{p}");
        assert!(m.iter().all(|m| m[0] == 0x49), "{p}: {m:02X?}");
        // Two pending messages 300 ms apart before the answer.
        assert!(d >= Duration::from_millis(600), "{p}: {d:?}");
    }
}

/// SAE J1979 §6.2 / ISO 14230-4 §6.4: `7F SID 21` (busy, repeat request) makes the tester
/// repeat the request (bounded); the repeat's answer is returned.
#[test]
fn nrc21_busy_repeat_is_retried_on_can_and_kline() {
    for p in CAN.into_iter().chain(KLINE) {
        let mut t = connected_with(
            p,
            engine_faults(Faults {
                busy_repeat: 2,
                ..Faults::default()
            }),
        );
        let r = ask(&mut t, &[0x01, 0x0C]);
        let m = from(&r, engine_id(p));
        assert_eq!(m.len(), 1, "{p}: {m:02X?}");
        assert_eq!(&m[0][..2], &[0x41, 0x0C], "{p}");
    }
}

/// ISO 15765-2 §9.6.4.3: a consecutive frame with a wrong sequence number aborts the
/// reception (N_WRONG_SN); the transport reports a protocol error instead of bad data.
#[test]
fn iso15765_2_wrong_sequence_number_is_a_typed_error() {
    for p in CAN {
        let mut t = open(p, Scenario::Healthy);
        t.set_faults(Faults {
            wrong_sequence: true,
            ..Faults::default()
        });
        match t.request(&[0x09, 0x02]) {
            Err(TransportError::Protocol(why)) => assert!(why.contains("Sequence"), "{why}"),
            other => panic!("{p}: {other:?}"),
        }
        // Single-frame answers are not affected.
        ask(&mut t, &[0x01, 0x00]);
    }
}

/// ISO 15765-4 §6.3.2 (P2CAN = 50 ms) / ISO 9141-2 §5.3.2 (P2max = 50 ms): an answer later
/// than P2 max is no answer.
/// Every frame lost: no ECU answers either, a typed `NoResponse` after one P2 window.
#[test]
fn late_answers_beyond_p2max_and_dropped_frames_count_as_no_response() {
    let late = Faults {
        extra_delay: Duration::from_millis(200),
        ..Faults::default()
    };
    let dropped = Faults {
        drop_rate: 1.0,
        ..Faults::default()
    };
    for (faults, req) in [(late, [0x09, 0x02]), (dropped, [0x01, 0x0C])] {
        for p in CAN.into_iter().chain(KLINE) {
            let mut t = connected_with(p, faults.clone());
            assert_eq!(t.request(&req), Err(TransportError::NoResponse), "{p}");
        }
    }
}

/// Randomly dropped and corrupted frames (CAN data bytes flipped, K-line checksums wrong):
/// every request ends in a reply or a typed error, within bounded virtual time.
#[test]
fn random_drops_and_corruption_never_panic_or_hang() {
    for p in CAN.into_iter().chain(KLINE) {
        let mut t = connected_with(
            p,
            Faults {
                drop_rate: 0.2,
                corrupt_rate: 0.2,
                ..Faults::default()
            },
        );
        let mut ok = 0;
        for i in 0..30u8 {
            let req: &[u8] = if i % 2 == 0 {
                &[0x09, 0x02]
            } else {
                &[0x01, 0x0C]
            };
            let (r, d) = timed(&mut t, |t| t.request(req));
            assert!(d < Duration::from_secs(30), "{p}: {d:?}");
            match r {
                Ok(_) => ok += 1,
                Err(e) => assert!(
                    is_typed_failure(&e) || matches!(e, TransportError::Disconnected(_)),
                    "{p}: {e:?}"
                ),
            }
        }
        assert!(ok > 0, "{p}: nothing got through");
    }
}

/// An ECU that stops answering: the other ECU still answers; requests only the dead ECU
/// supports end in `NoResponse`; on K-line the lost session is re-initialised or reported.
#[test]
fn an_ecu_that_stops_answering() {
    for p in CAN.into_iter().chain(KLINE) {
        let mut t = open(p, Scenario::Healthy);
        t.set_faults(engine_faults(Faults {
            stop_after: Some(1),
            ..Faults::default()
        }));
        let r = ask(&mut t, &[0x01, 0x00]);
        assert_eq!(from(&r, engine_id(p)).len(), 1, "{p}");
        let r = ask(&mut t, &[0x01, 0x00]);
        assert!(from(&r, engine_id(p)).is_empty(), "{p}");
        assert_eq!(from(&r, transmission_id(p)).len(), 1, "{p}");
        assert_eq!(
            t.request(&[0x09, 0x02]),
            Err(TransportError::NoResponse),
            "{p}"
        );
    }
}

/// ISO 9141-2 §5.3.2 P3max (5 s): after a long pause the ECUs have dropped the session;
/// the transport initialises again and the request succeeds.
#[test]
fn kline_session_lost_after_p3max_is_reinitialised() {
    for p in KLINE {
        let mut t = open(p, Scenario::Healthy);
        ask(&mut t, &[0x01, 0x00]);
        let clock = t.clock();
        clock.wait_until(clock.now() + Duration::from_secs(8));
        let (r, d) = timed(&mut t, |t| ask(t, &[0x01, 0x0C]));
        assert_eq!(from(&r, engine_id(p)).len(), 1, "{p}");
        // A new initialisation happened (at least W5 idle + the wake-up).
        assert!(d >= Duration::from_millis(300), "{p}: {d:?}");
    }
}

/// A K-line interface stuck at the wrong baud rate (a cable that ignores the 10400 setting).
struct StuckBaud(devices::sim_link::SimKLineLink);

impl backends::kline_link::KLineLink for StuckBaud {
    fn now(&self) -> obd_wire::Instant {
        self.0.now()
    }
    fn wait_until(&mut self, t: obd_wire::Instant) {
        self.0.wait_until(t)
    }
    fn set_baud(&mut self, _baud: u32) -> Result<(), backends::can_link::LinkError> {
        self.0.set_baud(9_600)
    }
    fn set_break(&mut self, low: bool) -> Result<(), backends::can_link::LinkError> {
        self.0.set_break(low)
    }
    fn send_byte(&mut self, b: u8) -> Result<(), backends::can_link::LinkError> {
        self.0.send_byte(b)
    }
    fn recv_byte(
        &mut self,
        d: obd_wire::Instant,
    ) -> Result<Option<u8>, backends::can_link::LinkError> {
        self.0.recv_byte(d)
    }
}

/// ISO 9141-2 §5.2 / ISO 14230-4: the ECUs only understand 10400 baud; at 9600 baud the
/// 5-baud init still wakes them (it is line levels) but nothing else gets through: the
/// transport reports `NoResponse` within bounded time, on every K-line protocol.
#[test]
fn kline_at_a_wrong_baud_rate_is_silent() {
    use backends::kline_link::KLineLink as _;
    use backends::kline_transport::KLineTransport;
    for p in KLINE {
        let v = ecu_sim::SimVehicle::new(p, Scenario::Healthy, SEED);
        let (_, kline) = devices::sim_link::links(v);
        let mode = if p == Protocol::KwpFast {
            obd_kline::InitMode::Fast
        } else {
            obd_kline::InitMode::FiveBaud
        };
        let mut t = KLineTransport::new(StuckBaud(kline), mode);
        let t0 = t.link_mut().now();
        assert_eq!(
            t.request(&[0x01, 0x00]),
            Err(TransportError::NoResponse),
            "{p}"
        );
        assert!(t.link_mut().now() - t0 < Duration::from_secs(10), "{p}");
    }
}
