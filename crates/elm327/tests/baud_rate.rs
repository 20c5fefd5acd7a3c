//! `AT BRD hh` / `AT BRT hh` as the ELM327 data sheet's "Using Higher RS232 Baud Rates"
//! describes them, on a virtual clock: `OK` (no prompt) at the old rate, the switch placed
//! in the output stream, the `BRT` wait, the ID string at the new rate, a CR within the
//! window keeps the rate (`OK` and the prompt at it), silence goes back to the old rate.

use elm327::dongle::{BRD_CLOCK, BusFault, DEFAULT_BAUD, Interpreter, ObdBus, TxFrame};
use elm327::tap::TapSource;
use elm327::{Protocol, dongle::IDENTITY};
use obd_wire::{Duration, Instant};

mod common;
use common::bench::ms;

struct NoBus;
impl TapSource for NoBus {}
impl ObdBus for NoBus {
    fn transmit(&mut self, _: Protocol, _: TxFrame<'_>, _: Instant) -> Result<(), BusFault> {
        Err(BusFault::Unsupported)
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

/// The host's side: output read at the rate the interpreter works at, in segments split by
/// the rate changes.
struct Host {
    i: Interpreter,
    /// (rate, bytes) as they left the UART.
    segments: Vec<(u32, String)>,
}

impl Host {
    fn new() -> Self {
        let mut h = Host {
            i: Interpreter::new(),
            segments: Vec::new(),
        };
        h.input("ATE0\r", ms(0));
        h.drain(ms(0));
        h.segments.clear();
        h
    }
    fn input(&mut self, s: &str, t: Instant) {
        self.i.receive(s.as_bytes(), t, &mut NoBus);
    }
    /// Reads everything, making each rate change when the interpreter asks.
    fn drain(&mut self, now: Instant) {
        let mut buf = [0u8; 64];
        loop {
            let n = self.i.read_output(&mut buf);
            if n > 0 {
                let rate = self.i.baud();
                let text = String::from_utf8(buf[..n].to_vec()).expect("ASCII");
                match self.segments.last_mut() {
                    Some((r, s)) if *r == rate => s.push_str(&text),
                    _ => self.segments.push((rate, text)),
                }
                continue;
            }
            if self.i.take_baud_change(now).is_none() {
                break;
            }
        }
    }
    fn run_to(&mut self, t: Instant) {
        while let Some(at) = self.i.poll_at() {
            if at > t {
                break;
            }
            self.i.poll(at, &mut NoBus);
            self.drain(at);
        }
    }
}

#[test]
fn a_cr_at_the_new_rate_keeps_it() {
    let mut h = Host::new();
    h.input("ATBRD23\r", ms(10));
    h.drain(ms(10));
    // 4 MHz / 0x23 = 114 285 baud (115200 within 0.8 %).
    let new = BRD_CLOCK / 0x23;
    assert_eq!(h.i.baud(), new);
    assert_eq!(h.segments, vec![(DEFAULT_BAUD, "OK\r".to_string())]);
    // The BRT wait (75 ms by default) before the ID string.
    assert_eq!(h.i.poll_at(), Some(ms(85)));
    h.run_to(ms(84));
    assert_eq!(h.segments.len(), 1);
    h.run_to(ms(85));
    assert_eq!(h.segments[1], (new, format!("{IDENTITY}\r")));
    assert_eq!(h.i.poll_at(), Some(ms(160)));
    h.input("\r", ms(90));
    h.drain(ms(90));
    assert_eq!(h.segments[1], (new, format!("{IDENTITY}\rOK\r\r>")));
    assert!(h.i.is_idle());
    // Later commands are answered at the new rate.
    h.input("ATI\r", ms(100));
    h.drain(ms(100));
    assert_eq!(h.segments.len(), 2);
    assert_eq!(h.i.baud(), new);
}

#[test]
fn silence_goes_back_to_the_old_rate() {
    let mut h = Host::new();
    assert!(h.i.poll_at().is_none());
    h.input("ATBRT02\r", ms(0));
    h.drain(ms(0));
    h.input("ATBRD08\r", ms(0));
    h.drain(ms(0));
    assert_eq!(h.i.baud(), 500_000);
    // BRT 02: 10 ms to settle, 10 ms for the CR; other characters do not count.
    h.run_to(ms(10));
    h.input("x", ms(12));
    h.run_to(ms(20));
    assert_eq!(h.i.baud(), DEFAULT_BAUD);
    assert_eq!(
        h.segments,
        vec![
            (DEFAULT_BAUD, "OK\r\r>OK\r".to_string()),
            (500_000, format!("{IDENTITY}\r")),
            (DEFAULT_BAUD, "\r>".to_string()),
        ]
    );
    assert!(h.i.is_idle());
}

#[test]
fn a_reset_returns_to_the_power_on_rate_before_the_banner() {
    let mut h = Host::new();
    h.input("ATBRD45\r", ms(0));
    h.drain(ms(0));
    h.run_to(ms(80));
    h.input("\r", ms(80));
    h.drain(ms(80));
    assert_eq!(h.i.baud(), BRD_CLOCK / 0x45);
    h.input("ATZ\r", ms(200));
    h.drain(ms(200));
    assert_eq!(h.i.baud(), DEFAULT_BAUD, "{:?}", h.segments);
    let last = h.segments.last().expect("banner");
    assert_eq!(last.0, DEFAULT_BAUD);
    assert!(last.1.contains(IDENTITY), "{last:?}");
}

#[test]
fn brd_00_is_refused_and_brt_00_is_the_longest_window() {
    let mut h = Host::new();
    h.input("ATBRD00\r", ms(0));
    h.drain(ms(0));
    assert_eq!(h.segments, vec![(DEFAULT_BAUD, "?\r\r>".to_string())]);
    h.input("ATBRT00\r", ms(0));
    h.input("ATBRD10\r", ms(0));
    h.drain(ms(0));
    assert_eq!(
        h.i.poll_at(),
        Some(Instant::ZERO + Duration::from_millis(1_280))
    );
}
