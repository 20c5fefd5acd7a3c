//! A K-line that answers with arbitrary bytes, for the property tests and the fuzz target
//! of the K-line bus (every byte from a bus can be garbage: the bus must return, with a
//! result, in bounded steps and virtual time, and never panic).
//!
//! The script is read two bytes at a time, `(code, byte)`: the low 7 bits `c` of `code`
//! give the gap before the byte, `50 c²` µs (50 µs to 0.8 s, fine steps for byte gaps and
//! long ones for the initialisation's W windows); with the top bit set the port echoes the last
//! byte the tester sent instead of `byte` (so a script can get past the echo checks into
//! the key bytes and responses).

use heapless::Deque;
use obd_kline::LineLevel;
use obd_wire::{Duration, Instant};

use crate::kline_port::KLinePort;

/// A scripted K-line on a virtual clock.
#[derive(Debug)]
pub struct ReplayLine<'a> {
    script: &'a [u8],
    now: Instant,
    next_at: Instant,
    last_sent: u8,
    rx: Deque<(Instant, u8), 4>,
}

impl<'a> ReplayLine<'a> {
    /// The line playing `script` from virtual time zero.
    pub fn new(script: &'a [u8]) -> Self {
        let mut l = ReplayLine {
            script,
            now: Instant(0),
            next_at: Instant(0),
            last_sent: 0,
            rx: Deque::new(),
        };
        l.schedule();
        l
    }

    fn schedule(&mut self) {
        if let Some(&code) = self.script.first() {
            self.next_at = self.now + Duration::from_micros(50 * u64::from(code & 0x7F).pow(2) + 1);
        }
    }

    /// True once the whole script has been played.
    pub fn finished(&self) -> bool {
        self.script.len() < 2
    }
}

impl KLinePort for ReplayLine<'_> {
    fn now(&mut self) -> Instant {
        self.now
    }
    fn set_baud(&mut self, _baud: u32) {}
    fn drive(&mut self, _level: LineLevel, _hold: Duration) {}
    fn release(&mut self) {}
    fn send(&mut self, byte: u8) {
        self.last_sent = byte;
    }
    fn receive(&mut self) -> Option<(Instant, u8)> {
        self.rx.pop_front()
    }
    fn wait_until(&mut self, deadline: Instant) {
        if let [code, byte, rest @ ..] = self.script {
            if self.next_at <= deadline {
                self.now = self.now.max(self.next_at);
                let b = if code & 0x80 != 0 {
                    self.last_sent
                } else {
                    *byte
                };
                let _ = self.rx.push_back((self.now, b));
                self.script = rest;
                self.schedule();
                return;
            }
        }
        self.now = self.now.max(deadline);
    }
}

/// Runs the K-line bus against `script` for each of ELM327 protocols 3, 4 and 5: an
/// initialisation, then (if it succeeded) a `01 00` request run to the end of its exchange
/// (within its bound, whatever the line does). Returns how
/// many frames the interpreter would have been handed. The fuzz target's entry point.
pub fn exercise(script: &[u8]) -> usize {
    use elm327::Protocol;
    use elm327::dongle::ObdBus;
    let mut frames = 0;
    for (p, header) in [
        (Protocol::Iso9141, [0x68, 0x6A, 0xF1]),
        (Protocol::Kwp5Baud, [0xC2, 0x33, 0xF1]),
        (Protocol::KwpFast, [0xC2, 0x33, 0xF1]),
    ] {
        let mut bus = crate::KLineObdBus::new(ReplayLine::new(script));
        let ready = super::kline_drive::run_init(&mut bus, p).is_ok();
        // Whatever the line did, the initialisation ended within its bound.
        assert!(!bus.initialising(), "a K-line init did not end");
        if ready {
            let req = [header[0], header[1], header[2], 0x01, 0x00];
            let _ = super::kline_drive::run_request(&mut bus, p, &req);
            assert!(!bus.exchanging(), "a K-line request did not end");
        }
        while bus.next_frame().is_some() {
            frames += 1;
        }
        bus.close();
    }
    frames
}
