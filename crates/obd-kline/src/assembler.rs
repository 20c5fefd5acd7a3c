//! Cuts the received byte stream into frames: by the length the header declares
//! (ISO 14230-2 §4.1) or, for ISO 9141-2 §6 headers, by a gap longer than P1 max
//! (ISO 9141-2 §5.3.2).

use crate::frame::{FrameLength, MAX_FRAME, frame_length};
use crate::timing::P1_MAX;
use obd_wire::{Duration, Instant};

/// What pushing a byte or polling did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Assembled {
    /// The frame is not complete yet.
    Pending,
    /// [`FrameAssembler::bytes`] holds one complete frame (by length or by gap).
    Complete,
    /// The line went quiet before the declared length arrived (ISO 14230-2 §4.1 with the
    /// P1 max gap of §5); [`FrameAssembler::bytes`] holds what arrived.
    Truncated,
}

/// Bounded frame reassembly buffer, one per receiver.
#[derive(Clone, Debug, Default)]
pub struct FrameAssembler {
    buf: heapless::Vec<u8, MAX_FRAME>,
    last: Instant,
}

impl FrameAssembler {
    /// An empty assembler.
    pub const fn new() -> Self {
        FrameAssembler {
            buf: heapless::Vec::new(),
            last: Instant::ZERO,
        }
    }

    /// True if no frame is in progress.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// The bytes received so far.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Arrival time of the last byte.
    pub fn last_byte(&self) -> Instant {
        self.last
    }

    /// Drops the frame in progress.
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// A byte arrived at `now`.
    pub fn push(&mut self, now: Instant, byte: u8) -> Assembled {
        self.last = now;
        if self.buf.push(byte).is_err() {
            return Assembled::Complete;
        }
        match frame_length(&self.buf) {
            FrameLength::Known(n) if self.buf.len() >= n => Assembled::Complete,
            FrameLength::UntilGap { max } if self.buf.len() >= max => Assembled::Complete,
            _ => Assembled::Pending,
        }
    }

    /// When the gap after the last byte exceeds P1 max and ends the frame in progress
    /// (1 µs past P1 max).
    pub fn deadline(&self) -> Option<Instant> {
        (!self.buf.is_empty()).then(|| self.last + P1_MAX + Duration::from_micros(1))
    }

    /// Time passed: a gap longer than P1 max ends the frame.
    pub fn poll(&mut self, now: Instant) -> Assembled {
        match self.deadline() {
            Some(d) if now >= d => match frame_length(&self.buf) {
                FrameLength::UntilGap { .. } => Assembled::Complete,
                _ => Assembled::Truncated,
            },
            _ => Assembled::Pending,
        }
    }
}
