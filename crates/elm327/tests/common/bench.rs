//! The dongle interpreter on a test bus, driven by hand on a virtual time line: input at
//! given instants, every poll it asks for run, its output drained.

use elm327::dongle::{Interpreter, ObdBus};
use elm327::tap::TapSource;
use obd_wire::Instant;

/// `n` milliseconds after the start.
pub fn ms(n: u64) -> Instant {
    Instant(n * 1_000)
}

/// `bytes` with the ISO 9141-2 / ISO 14230-2 sum check byte appended.
pub fn with_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let sum = bytes.iter().fold(0u8, |s, b| s.wrapping_add(*b));
    bytes.push(sum);
    bytes
}

/// The interpreter and the bus it drives.
pub struct Bench<B> {
    /// The interpreter under test.
    pub i: Interpreter,
    /// The bus, for the test to inspect and to answer on.
    pub bus: B,
}

impl<B: ObdBus + TapSource> Bench<B> {
    /// The interpreter on `bus` with echo off and protocol `protocol` (`AT SP`), those two
    /// answers taken.
    pub fn new(bus: B, protocol: &str) -> Self {
        let mut b = Bench {
            i: Interpreter::new(),
            bus,
        };
        b.input("ATE0\r", ms(0));
        b.input(&format!("ATSP{protocol}\r"), ms(0));
        b.take();
        b
    }

    /// The host sends `s` at `t`.
    pub fn input(&mut self, s: &str, t: Instant) {
        self.i.receive(s.as_bytes(), t, &mut self.bus);
    }

    /// All the output so far.
    pub fn take(&mut self) -> String {
        let mut out = Vec::new();
        let mut buf = [0u8; 64];
        loop {
            let n = self.i.read_output(&mut buf);
            if n == 0 {
                return String::from_utf8_lossy(&out).into_owned();
            }
            out.extend_from_slice(&buf[..n]);
        }
    }

    /// Polls at every time the interpreter asks for, up to `until`.
    pub fn run_until(&mut self, until: Instant) {
        while let Some(t) = self.i.poll_at().filter(|t| *t <= until) {
            self.i.poll(t, &mut self.bus);
        }
    }
}
