//! The interpreter's bounded output queue and the ELM327 print format: lines end in CR (CR
//! LF with `AT L1`), bytes are two hex digits separated by spaces with `AT S1`, and every
//! reply ends with an empty line and the `>` prompt (ELM327 data sheet, "Communicating
//! with the ELM327").

use heapless::Deque;

use crate::hex::{byte_digits, nibble};

/// Bytes the output queue holds before lines are dropped.
pub const OUTPUT_CAPACITY: usize = 2048;

/// The bounded output queue.
#[derive(Debug)]
pub struct Output {
    queue: Deque<u8, OUTPUT_CAPACITY>,
    /// A write did not fit.
    pub overflowed: bool,
    /// Line feeds after CR (`AT L1`).
    pub linefeeds: bool,
    /// Spaces between bytes (`AT S1`).
    pub spaces: bool,
    first_on_line: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            queue: Deque::new(),
            overflowed: false,
            linefeeds: false,
            spaces: true,
            first_on_line: true,
        }
    }
}

impl Output {
    /// Free space in bytes.
    pub fn free(&self) -> usize {
        OUTPUT_CAPACITY - self.queue.len()
    }

    /// Bytes waiting.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// True when nothing waits.
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// Move up to `buf.len()` bytes out.
    pub fn drain_into(&mut self, buf: &mut [u8]) -> usize {
        let mut n = 0;
        while n < buf.len() {
            match self.queue.pop_front() {
                Some(b) => {
                    buf[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        n
    }

    /// Append raw bytes (a failed write sets `overflowed`).
    pub fn raw(&mut self, bytes: &[u8]) {
        for b in bytes {
            if self.queue.push_back(*b).is_err() {
                self.overflowed = true;
                return;
            }
        }
        if let Some(last) = bytes.last() {
            self.first_on_line = matches!(last, b'\r' | b'\n' | b'>');
        }
    }

    /// End the line: CR, or CR LF with `AT L1`.
    pub fn eol(&mut self) {
        self.raw(b"\r");
        if self.linefeeds {
            self.raw(b"\n");
        }
        self.first_on_line = true;
    }

    /// A whole text line.
    pub fn line(&mut self, text: &[u8]) {
        self.raw(text);
        self.eol();
    }

    /// The end of a reply: an empty line and the prompt.
    pub fn prompt(&mut self) {
        self.eol();
        self.raw(b">");
    }

    /// One token of hex digits, preceded by a space with `AT S1` unless first on the line.
    pub fn token(&mut self, digits: &[u8]) {
        if self.spaces && !self.first_on_line {
            self.raw(b" ");
        }
        self.raw(digits);
    }

    /// One byte as a two-digit token.
    pub fn byte(&mut self, b: u8) {
        self.token(&byte_digits(b));
    }

    /// Bytes as tokens.
    pub fn bytes(&mut self, bs: &[u8]) {
        bs.iter().for_each(|b| self.byte(*b));
    }

    /// `n` low hex digits of `v` as one token (`7E8`, a DLC digit, a `014` length).
    pub fn digits(&mut self, v: u32, n: u8) {
        let mut buf = [0u8; 8];
        let n = (n as usize).min(8);
        for (k, slot) in buf[..n].iter_mut().enumerate() {
            *slot = nibble((v >> (4 * (n - 1 - k))) as u8);
        }
        self.token(&buf[..n]);
    }
}
