//! The 5-baud address byte of ISO 9141-2 §5.2.2 / ISO 14230-2 §5.2.4.1: one start bit
//! (low), eight data bits least significant first, one stop bit (high), 200 ms each.

use crate::action::LineLevel;
use crate::timing::FIVE_BAUD_BIT;
use obd_wire::{Duration, Instant};

/// Bits in the 5-baud character: start, 8 data, stop.
pub const FIVE_BAUD_BITS: u8 = 10;

/// Total time of the 5-baud address byte: 10 bits of 200 ms = 2 s.
pub const FIVE_BAUD_TIME: Duration = Duration::from_micros(FIVE_BAUD_BITS as u64 * 200_000);

/// The address as runs of equal level, `(level, bit count)`, start bit first and the
/// stop bit merged into the trailing high run (ISO 9141-2 §5.2.2).
pub fn runs(address: u8) -> heapless::Vec<(LineLevel, u8), 10> {
    let mut out: heapless::Vec<(LineLevel, u8), 10> = heapless::Vec::new();
    for i in 0..FIVE_BAUD_BITS {
        let level = match i {
            0 => LineLevel::Low,
            9 => LineLevel::High,
            _ if address >> (i - 1) & 1 == 1 => LineLevel::High,
            _ => LineLevel::Low,
        };
        match out.last_mut() {
            Some((l, n)) if *l == level => *n += 1,
            // At most 10 runs of 10 bits, so the push cannot fail.
            _ => {
                let _ = out.push((level, 1));
            }
        }
    }
    out
}

/// Why a level pattern was not a 5-baud address byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FiveBaudError {
    /// A level lasted a time that is not a whole number of 200 ms bits (±10 %).
    BadBitTime(Duration),
    /// The stop bit was low (framing error).
    NoStopBit,
}

/// Decodes a 5-baud address from line level changes (the ECU side of ISO 9141-2 §5.2.2).
/// Feed it the falling edge of the start bit, then every edge; poll it at
/// [`FiveBaudDecoder::end`] to get the address.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FiveBaudDecoder {
    start: Instant,
    last_edge: Instant,
    level: LineLevel,
    bits: u16,
    count: u8,
}

impl FiveBaudDecoder {
    /// Starts decoding at the falling edge of the start bit.
    pub fn new(start: Instant) -> Self {
        FiveBaudDecoder {
            start,
            last_edge: start,
            level: LineLevel::Low,
            bits: 0,
            count: 0,
        }
    }

    /// Bits decoded so far (0 until the first rising edge).
    pub fn bits_seen(&self) -> u8 {
        self.count
    }

    /// The time the stop bit ends, when the address is complete.
    pub fn end(&self) -> Instant {
        self.start + FIVE_BAUD_TIME
    }

    fn push_run(&mut self, len: Duration) -> Result<(), FiveBaudError> {
        let bit = FIVE_BAUD_BIT.as_micros();
        let n = (len.as_micros() + bit / 2) / bit;
        let err = len.as_micros().abs_diff(n * bit);
        if n == 0 || err > bit / 10 || self.count as u64 + n > FIVE_BAUD_BITS as u64 {
            return Err(FiveBaudError::BadBitTime(len));
        }
        for _ in 0..n {
            if self.level == LineLevel::High {
                self.bits |= 1 << self.count;
            }
            self.count += 1;
        }
        Ok(())
    }

    /// The line changed to `level` at `now`.
    pub fn on_edge(&mut self, now: Instant, level: LineLevel) -> Result<(), FiveBaudError> {
        if level == self.level {
            return Ok(());
        }
        self.push_run(now - self.last_edge)?;
        self.last_edge = now;
        self.level = level;
        Ok(())
    }

    /// At [`FiveBaudDecoder::end`]: the address byte, checking start and stop bits.
    pub fn finish(mut self) -> Result<u8, FiveBaudError> {
        let rest = FIVE_BAUD_BITS - self.count;
        if rest == 0 || self.level == LineLevel::Low {
            return Err(FiveBaudError::NoStopBit);
        }
        self.push_run(Duration::from_micros(
            FIVE_BAUD_BIT.as_micros() * rest as u64,
        ))?;
        if self.bits & 1 != 0 {
            return Err(FiveBaudError::BadBitTime(FIVE_BAUD_BIT));
        }
        Ok((self.bits >> 1) as u8)
    }
}
