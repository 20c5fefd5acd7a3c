//! Conformance of a request the bus holds (`TxStatus::Queued`, a K-line bus waiting for P3
//! and a keep-alive exchange, ISO 14230-4 §6) on a virtual clock: the response timeout
//! (`AT ST`, SAE J1979 §5.2) starts when the bus reports the request on the line
//! (`Interpreter::on_request_sent`), not when the interpreter handed it over; answers come
//! through `on_frame`; a failure the bus reports later prints the ELM327 message it would
//! have printed at once; a request the bus never reports ends at `QUEUE_TIMEOUT`.

use elm327::Protocol;
use elm327::dongle::{BusFault, InitStart, ObdBus, QUEUE_TIMEOUT, RxFrame, TxFrame, TxStatus};
use elm327::tap::TapSource;
use obd_wire::{Duration, Instant};

mod common;
use common::bench::{Bench, ms, with_checksum};

/// The interpreter on the queueing bus with `01 00` asked at t = 0 (and its BUS INIT
/// printed).
fn requested() -> Bench<QueueingKLine> {
    let mut b = Bench::new(QueueingKLine::default(), "3");
    b.input("0100\r", ms(0));
    b.take();
    b
}

/// The ISO 9141-2 answer `48 6B 10 41 00 BE 1F A8 13` with its sum check byte.
fn answer() -> Vec<u8> {
    with_checksum(vec![0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x1F, 0xA8, 0x13])
}

/// An ISO 9141-2 bus with an open session that queues every request.
#[derive(Default)]
struct QueueingKLine {
    queued: Vec<(Vec<u8>, Instant)>,
    inits: u32,
}

impl TapSource for QueueingKLine {}

impl ObdBus for QueueingKLine {
    fn transmit(&mut self, _p: Protocol, _f: TxFrame<'_>, _now: Instant) -> Result<(), BusFault> {
        // Requests go through transmit_request; nothing else is sent on the K-line.
        Err(BusFault::Unsupported)
    }
    fn transmit_request(
        &mut self,
        p: Protocol,
        f: TxFrame<'_>,
        now: Instant,
    ) -> Result<TxStatus, BusFault> {
        match f {
            TxFrame::NonCan(b) if p == Protocol::Iso9141 => {
                self.queued.push((b.to_vec(), now));
                Ok(TxStatus::Queued)
            }
            _ => Err(BusFault::Unsupported),
        }
    }
    fn start_init(&mut self, _p: Protocol, _now: Instant) -> Result<InitStart, BusFault> {
        self.inits += 1;
        Ok(InitStart::Done)
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

#[test]
fn the_response_timeout_starts_when_the_request_is_on_the_line() {
    let mut b = Bench::new(QueueingKLine::default(), "3");
    b.input("0100\r", ms(1_000));
    // BUS INIT with a session already open prints its dots and OK at once.
    assert_eq!(b.take(), "BUS INIT: ...OK\r");
    assert_eq!(b.bus.queued.len(), 1);
    assert_eq!(b.bus.queued[0].0, [0x68, 0x6A, 0xF1, 0x01, 0x00]);
    // Held by the bus: only the queue bound is armed, not the 200 ms response timeout.
    assert_eq!(b.i.poll_at(), Some(ms(1_000) + QUEUE_TIMEOUT));
    // A keep-alive exchange holds the request 350 ms (past the 200 ms AT ST default).
    b.run_until(ms(1_350));
    assert_eq!(b.take(), "");
    assert!(!b.i.is_idle());
    b.i.on_request_sent(ms(1_350));
    assert_eq!(b.i.poll_at(), Some(ms(1_350) + Duration::from_millis(200)));
    let a = answer();
    b.i.on_frame(RxFrame::NonCan(&a), ms(1_420), &mut b.bus);
    b.run_until(ms(2_000));
    assert_eq!(b.take(), "41 00 BE 1F A8 13\r\r>");
    assert!(b.i.is_idle());
}

#[test]
fn an_unanswered_request_is_no_data_one_timeout_after_it_went_out() {
    let mut b = requested();
    b.i.on_request_sent(ms(300));
    b.run_until(ms(499));
    assert!(!b.i.is_idle(), "still waiting at 199 ms after the request");
    b.run_until(ms(500));
    assert_eq!(b.take(), "NO DATA\r\r>");
}

#[test]
fn a_resent_request_restarts_the_timeout_until_an_answer_came() {
    let mut b = requested();
    b.i.on_request_sent(ms(100));
    // Busy-repeat: the bus sent it again 150 ms later.
    b.i.on_request_sent(ms(250));
    assert_eq!(b.i.poll_at(), Some(ms(450)));
    let a = answer();
    b.i.on_frame(RxFrame::NonCan(&a), ms(300), &mut b.bus);
    let after_answer = b.i.poll_at();
    // Once an answer is shown, a further report changes nothing.
    b.i.on_request_sent(ms(320));
    assert_eq!(b.i.poll_at(), after_answer);
}

#[test]
fn a_failure_reported_later_prints_the_same_message() {
    for (fault, text) in [
        (BusFault::Feedback, "FB ERROR\r\r>"),
        (BusFault::Busy, "BUS BUSY\r\r>"),
    ] {
        let mut b = requested();
        b.i.on_request_sent(ms(60));
        b.i.on_request_failed(fault, ms(90), &mut b.bus);
        assert_eq!(b.take(), text);
        assert!(b.i.is_idle());
        // Nobody waits any more: late reports are ignored.
        b.i.on_request_failed(fault, ms(95), &mut b.bus);
        b.i.on_request_sent(ms(96));
        assert_eq!(b.take(), "");
    }
}

#[test]
fn a_session_lost_while_queued_is_initialised_again_once() {
    let mut b = requested();
    b.i.on_request_sent(ms(60));
    let a = answer();
    b.i.on_frame(RxFrame::NonCan(&a), ms(100), &mut b.bus);
    b.run_until(ms(400));
    assert!(b.take().contains("41 00"));
    assert_eq!(b.i.active_protocol(), Some(Protocol::Iso9141));
    let inits = b.bus.inits;
    b.input("0100\r", ms(1_000));
    b.i.on_request_failed(BusFault::InitFailed, ms(1_010), &mut b.bus);
    // The interpreter initialised the protocol again and queued the request once more.
    assert_eq!(b.bus.inits, inits + 1);
    assert_eq!(b.bus.queued.len(), 3);
    assert_eq!(b.take(), "BUS INIT: ...OK\r");
}

#[test]
fn a_request_the_bus_never_reports_ends_at_the_queue_bound() {
    let mut b = requested();
    b.run_until(Instant(QUEUE_TIMEOUT.0 - 1));
    assert!(!b.i.is_idle());
    b.run_until(ms(0) + QUEUE_TIMEOUT);
    assert_eq!(b.take(), "NO DATA\r\r>");
}

#[test]
fn a_character_stops_a_queued_request() {
    let mut b = requested();
    b.input("X", ms(50));
    assert_eq!(b.take(), "STOPPED\r\r>");
    // The answer of the abandoned exchange reaches an idle interpreter: not shown.
    b.i.on_request_sent(ms(60));
    let a = answer();
    b.i.on_frame(RxFrame::NonCan(&a), ms(100), &mut b.bus);
    assert_eq!(b.take(), "");
}
