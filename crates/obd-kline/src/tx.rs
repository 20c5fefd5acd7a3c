//! Paced transmission with half-duplex echo removal (ISO 9141-2 §5.1): each byte is sent,
//! its echo must come back unchanged, and the next byte starts a fixed gap after the echo
//! (P4 for the tester, P1 for an ECU, ISO 9141-2 §5.3.2).

use crate::frame::MAX_FRAME;
use crate::timing::ECHO_TIMEOUT;
use obd_wire::{Duration, Instant};

/// Outcome of an echo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Echo {
    /// The echo matched; more bytes follow.
    More,
    /// The echo of the last byte matched: the message is on the line.
    Done,
    /// A different byte came back (collision or line fault).
    Mismatch {
        /// The byte sent.
        sent: u8,
        /// The byte received instead.
        got: u8,
    },
    /// A byte arrived while nothing was in flight.
    Unexpected(u8),
}

/// A message being transmitted byte by byte.
#[derive(Clone, Debug)]
pub struct Transmitter {
    buf: heapless::Vec<u8, MAX_FRAME>,
    idx: usize,
    gap: Duration,
    next: Instant,
    in_flight: Option<Instant>,
}

impl Transmitter {
    /// Sends `bytes` (truncated to [`MAX_FRAME`]), the first at `start`, each next one
    /// `gap` after the previous echo.
    pub fn new(bytes: &[u8], start: Instant, gap: Duration) -> Self {
        let mut buf = heapless::Vec::new();
        let _ = buf.extend_from_slice(&bytes[..bytes.len().min(MAX_FRAME)]);
        Transmitter {
            buf,
            idx: 0,
            gap,
            next: start,
            in_flight: None,
        }
    }

    /// The bytes being sent.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// The next time something is due: a byte to send or an echo timeout.
    pub fn deadline(&self) -> Instant {
        match self.in_flight {
            Some(sent) => sent + ECHO_TIMEOUT + Duration::from_micros(1),
            None => self.next,
        }
    }

    /// The byte to send at `now`, if one is due.
    pub fn poll(&mut self, now: Instant) -> Option<u8> {
        if self.in_flight.is_some() || now < self.next || self.idx >= self.buf.len() {
            return None;
        }
        self.in_flight = Some(now);
        Some(self.buf[self.idx])
    }

    /// True if an echo has been awaited for longer than [`ECHO_TIMEOUT`].
    pub fn echo_timed_out(&self, now: Instant) -> bool {
        matches!(self.in_flight, Some(sent) if now >= sent + ECHO_TIMEOUT + Duration::from_micros(1))
    }

    /// A byte came back at `now`.
    pub fn on_byte(&mut self, now: Instant, byte: u8) -> Echo {
        if self.in_flight.is_none() {
            return Echo::Unexpected(byte);
        }
        let sent = self.buf[self.idx];
        if byte != sent {
            return Echo::Mismatch { sent, got: byte };
        }
        self.in_flight = None;
        self.idx += 1;
        self.next = now + self.gap;
        if self.idx >= self.buf.len() {
            Echo::Done
        } else {
            Echo::More
        }
    }
}
