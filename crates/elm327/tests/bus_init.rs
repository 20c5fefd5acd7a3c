//! Conformance of the non-blocking bus initialisation (ISO 9141-2 §5.2 / ISO 14230-2 §5.2.4
//! inits behind `ObdBus::start_init` and `Interpreter::on_bus_init`) on a virtual clock: the
//! interpreter never waits inside a call, prints `BUS INIT: ...` as the ELM327 does, starts
//! the request's response timeout after the init, and ends an init that fails, is stopped by
//! a character, or never reports.

use elm327::Protocol;
use elm327::dongle::{
    BusFault, INIT_DOT_PERIOD, INIT_TIMEOUT, InitStart, ObdBus, RxFrame, TxFrame,
};
use elm327::tap::TapSource;
use obd_wire::Instant;

mod common;
use common::bench::{Bench, ms, with_checksum};

/// `48 6B 10 41 00 BE 1F B8 10` with its sum check (ISO 9141-2 §6).
fn pid00_reply() -> Vec<u8> {
    with_checksum(vec![0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x10])
}

/// A K-line-only bus whose initialisations take as long as the test says: `start_init`
/// records the request and answers `Pending`; CAN protocols are `Unsupported`.
#[derive(Default)]
struct SlowKLine {
    inits: Vec<(Protocol, Instant)>,
    sent: Vec<(Protocol, Vec<u8>, Instant)>,
    closes: u32,
    /// The session is gone (the ECU ended it): the next transmit fails.
    lost: bool,
}

impl TapSource for SlowKLine {}

impl ObdBus for SlowKLine {
    fn transmit(&mut self, p: Protocol, f: TxFrame<'_>, now: Instant) -> Result<(), BusFault> {
        match f {
            TxFrame::NonCan(_) if p.needs_init() && core::mem::take(&mut self.lost) => {
                Err(BusFault::InitFailed)
            }
            TxFrame::NonCan(b) if p.needs_init() => {
                self.sent.push((p, b.to_vec(), now));
                Ok(())
            }
            _ => Err(BusFault::Unsupported),
        }
    }
    fn start_init(&mut self, p: Protocol, now: Instant) -> Result<InitStart, BusFault> {
        if !p.needs_init() {
            return Err(BusFault::Unsupported);
        }
        self.inits.push((p, now));
        Ok(InitStart::Pending)
    }
    fn close(&mut self) {
        self.closes += 1;
    }
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

#[test]
fn init_success_prints_dots_then_ok_and_the_response_timeout_starts_after_it() {
    let mut b = Bench::new(SlowKLine::default(), "3");
    b.input("0100\r", ms(10));
    // The call returned at once: the init runs on the bus, the request is not sent yet.
    assert_eq!(b.bus.inits, vec![(Protocol::Iso9141, ms(10))]);
    assert!(b.bus.sent.is_empty());
    assert_eq!(b.take(), "BUS INIT: .");
    // One dot per INIT_DOT_PERIOD while the bus works.
    assert_eq!(b.i.poll_at(), Some(ms(10) + INIT_DOT_PERIOD));
    b.run_until(ms(10) + INIT_DOT_PERIOD);
    assert_eq!(b.take(), ".");
    b.run_until(ms(2_500));
    assert_eq!(b.take(), ".");
    // All dots out: the next thing the interpreter waits for is its own init bound.
    assert_eq!(b.i.poll_at(), Some(ms(10) + INIT_TIMEOUT));
    // The bus reports success 2.6 s after the start (a 5-baud init).
    b.i.on_bus_init(Ok(()), ms(2_610), &mut b.bus);
    assert_eq!(b.take(), "OK\r");
    assert_eq!(b.bus.sent.len(), 1);
    assert_eq!(b.bus.sent[0].1, vec![0x68, 0x6A, 0xF1, 0x01, 0x00]);
    assert_eq!(b.bus.sent[0].2, ms(2_610));
    // P2 (AT ST default 200 ms) counts from the end of the init, not from the command.
    assert_eq!(b.i.poll_at(), Some(ms(2_810)));
    b.i.on_frame(RxFrame::NonCan(&pid00_reply()), ms(2_700), &mut b.bus);
    b.run_until(ms(4_000));
    assert_eq!(b.take(), "41 00 BE 1F B8 10\r\r>");
    assert!(b.i.is_idle());
    // The protocol is active now: the next request needs no init.
    b.input("0100\r", ms(5_000));
    assert_eq!(b.bus.inits.len(), 1);
    assert_eq!(b.bus.sent.len(), 2);
}

#[test]
fn init_failure_prints_bus_init_error_and_sends_nothing() {
    let mut b = Bench::new(SlowKLine::default(), "4");
    b.input("0100\r", ms(0));
    b.run_until(ms(300));
    b.i.on_bus_init(Err(BusFault::InitFailed), ms(300), &mut b.bus);
    assert_eq!(b.take(), "BUS INIT: ...ERROR\r\r>");
    assert!(b.bus.sent.is_empty());
    assert!(b.i.is_idle());
    assert_eq!(b.i.poll_at(), None);
}

#[test]
fn a_character_during_the_init_stops_it() {
    let mut b = Bench::new(SlowKLine::default(), "3");
    b.input("0100\r", ms(0));
    b.run_until(ms(1_000));
    let closes = b.bus.closes;
    b.input("X", ms(1_000));
    assert_eq!(b.take(), "BUS INIT: ...STOPPED\r\r>");
    assert_eq!(
        b.bus.closes,
        closes + 1,
        "the bus is told to abandon the init"
    );
    assert!(b.i.is_idle());
    // The bus's late report is ignored: nothing printed, nothing sent.
    b.i.on_bus_init(Ok(()), ms(2_500), &mut b.bus);
    assert_eq!(b.take(), "");
    assert!(b.bus.sent.is_empty());
}

#[test]
fn an_init_the_bus_never_reports_times_out() {
    let mut b = Bench::new(SlowKLine::default(), "5");
    b.input("0100\r", ms(0));
    b.run_until(Instant((ms(0) + INIT_TIMEOUT).0 - 1));
    assert_eq!(b.take(), "BUS INIT: ...");
    assert!(!b.i.is_idle());
    b.run_until(ms(0) + INIT_TIMEOUT);
    assert_eq!(b.take(), "ERROR\r\r>");
    assert!(b.i.is_idle());
    assert!(b.bus.closes >= 1);
    assert!(b.bus.sent.is_empty());
}

#[test]
fn the_search_waits_for_each_init_silently_and_goes_on_after_a_failure() {
    let mut b = Bench::new(SlowKLine::default(), "0");
    b.input("0100\r", ms(0));
    // CAN protocols are unsupported here; the first K-line protocol's init is pending.
    assert_eq!(b.take(), "SEARCHING...\r");
    assert_eq!(b.bus.inits.len(), 1);
    let first = b.bus.inits[0].0;
    // No dots while searching: the next poll is the init bound.
    assert_eq!(b.i.poll_at(), Some(ms(0) + INIT_TIMEOUT));
    b.i.on_bus_init(Err(BusFault::InitFailed), ms(2_600), &mut b.bus);
    assert_eq!(b.take(), "");
    assert_eq!(
        b.bus.inits.len(),
        2,
        "the next K-line protocol is initialised"
    );
    assert_ne!(b.bus.inits[1].0, first);
    assert_eq!(b.bus.inits[1].1, ms(2_600));
    b.i.on_bus_init(Ok(()), ms(3_000), &mut b.bus);
    assert_eq!(b.bus.sent.len(), 1);
    assert_eq!(b.i.poll_at(), Some(ms(3_200)));
    b.i.on_frame(RxFrame::NonCan(&pid00_reply()), ms(3_050), &mut b.bus);
    b.run_until(ms(4_000));
    assert_eq!(b.take(), "41 00 BE 1F B8 10\r\r>");
    assert_eq!(b.i.active_protocol(), Some(b.bus.inits[1].0));
}

#[test]
fn frames_during_the_init_are_not_taken_as_the_answer() {
    let mut b = Bench::new(SlowKLine::default(), "3");
    b.input("0100\r", ms(0));
    b.i.on_frame(RxFrame::NonCan(&pid00_reply()), ms(100), &mut b.bus);
    assert_eq!(b.take(), "BUS INIT: .");
    assert_eq!(b.i.active_protocol(), None);
}

#[test]
fn a_session_lost_since_the_last_request_is_initialised_again() {
    let mut b = Bench::new(SlowKLine::default(), "3");
    b.input("0100\r", ms(0));
    b.i.on_bus_init(Ok(()), ms(2_500), &mut b.bus);
    b.i.on_frame(RxFrame::NonCan(&pid00_reply()), ms(2_600), &mut b.bus);
    b.run_until(ms(3_000));
    assert!(b.take().ends_with("41 00 BE 1F B8 10\r\r>"));
    b.bus.lost = true;
    b.input("0100\r", ms(10_000));
    // The bus refused: the interpreter starts the init again instead of failing.
    assert_eq!(b.bus.inits.len(), 2);
    assert_eq!(b.take(), "BUS INIT: .");
    b.i.on_bus_init(Ok(()), ms(12_500), &mut b.bus);
    assert_eq!(b.take(), "..OK\r");
    assert_eq!(b.bus.sent.len(), 2);
    // A refusal right after a fresh init is an error, not another init (no loop).
    b.i.on_frame(RxFrame::NonCan(&pid00_reply()), ms(12_600), &mut b.bus);
    b.run_until(ms(13_000));
    b.take();
    b.bus.lost = true;
    b.input("0100\r", ms(20_000));
    assert_eq!(b.bus.inits.len(), 3);
    b.bus.lost = true;
    b.i.on_bus_init(Ok(()), ms(22_000), &mut b.bus);
    assert_eq!(b.take(), "BUS INIT: ...OK\rBUS INIT: ...ERROR\r\r>");
    assert_eq!(b.bus.inits.len(), 3);
    assert!(b.i.is_idle());
}
