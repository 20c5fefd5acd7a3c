//! One command and its reply, synchronised on the `>` prompt (ELM327 data sheet,
//! "Communicating with the ELM327": the prompt means "ready for the next command").
//!
//! Bytes that arrive while no command is outstanding (a late `OK`, a late `>`) are dropped,
//! so they are never taken as the next reply; an echo of the command (on with `AT E1`, and
//! sent anyway by some clones after `AT E0`) is recognised and removed, together with
//! anything that arrived before it.
//!
//! A reply the host finds is not its command's (the empty reply of a stray prompt, the
//! late reply to an earlier command) is dropped with [`Exchange::read_on`]: the exchange
//! waits for the next prompt within the same deadline, the bytes that followed the first
//! prompt kept.

use heapless::Vec;
use obd_wire::{Duration, Instant};

use crate::reply::{PROMPT, lines};

/// The longest reply kept (a 4095-byte ISO-TP message printed with spaces would not fit;
/// J1979 replies do).
pub const MAX_REPLY: usize = 4096;
/// The longest command line.
pub const MAX_COMMAND: usize = 48;
/// The most bytes kept after a prompt for [`Exchange::read_on`] (one read of the host).
pub const MAX_CARRY: usize = 512;

/// Why an exchange failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExchangeError {
    /// No prompt before the deadline (a reply that never ends, a pulled cable).
    Timeout,
    /// More than [`MAX_REPLY`] bytes before the prompt.
    Overflow,
    /// The command does not fit [`MAX_COMMAND`].
    CommandTooLong,
}

impl core::fmt::Display for ExchangeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ExchangeError::Timeout => "no prompt from the adapter in time",
            ExchangeError::Overflow => "the adapter's reply grew past 4096 bytes without a prompt",
            ExchangeError::CommandTooLong => "the command line is too long for the adapter",
        })
    }
}

/// The state of an exchange after bytes or time were fed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Still waiting for the prompt.
    Pending,
    /// The prompt arrived: the reply is in [`Exchange::reply`].
    Done,
    /// The exchange failed; the link may be out of step ([`Exchange::desynced`]).
    Failed(ExchangeError),
}

/// The prompt-synchronised exchange.
#[derive(Debug, Default)]
pub struct Exchange {
    command: Vec<u8, MAX_COMMAND>,
    buf: Vec<u8, MAX_REPLY>,
    deadline: Instant,
    waiting: bool,
    overflowed: bool,
    desynced: bool,
    echo_seen: bool,
    stale: usize,
    reply_start: usize,
    /// What arrived after the prompt in the same chunk (the start of a next reply).
    carry: Vec<u8, MAX_CARRY>,
}

impl Exchange {
    /// A new, idle exchange.
    pub fn new() -> Self {
        Self::default()
    }

    /// Start `command` (without CR); returns the bytes to write (command and CR).
    pub fn start(
        &mut self,
        command: &[u8],
        now: Instant,
        timeout: Duration,
    ) -> Result<Vec<u8, { MAX_COMMAND + 1 }>, ExchangeError> {
        self.command.clear();
        self.command
            .extend_from_slice(command)
            .map_err(|_| ExchangeError::CommandTooLong)?;
        let mut out: Vec<u8, { MAX_COMMAND + 1 }> = Vec::new();
        out.extend_from_slice(command)
            .map_err(|_| ExchangeError::CommandTooLong)?;
        out.push(b'\r').map_err(|_| ExchangeError::CommandTooLong)?;
        self.buf.clear();
        self.stale += self.carry.len();
        self.carry.clear();
        self.deadline = now + timeout;
        self.waiting = true;
        self.overflowed = false;
        self.echo_seen = false;
        self.reply_start = 0;
        Ok(out)
    }

    /// Feed received bytes. Bytes after the prompt are kept for [`Self::read_on`] and
    /// dropped by the next [`Self::start`] (nothing may follow a prompt).
    pub fn receive(&mut self, bytes: &[u8]) -> Progress {
        if !self.waiting {
            self.stale += bytes.len();
            return Progress::Pending;
        }
        for (i, &b) in bytes.iter().enumerate() {
            if b == PROMPT {
                self.waiting = false;
                let rest = &bytes[i + 1..];
                let keep = rest.len().min(MAX_CARRY - self.carry.len());
                // Within capacity by `keep`.
                let _ = self.carry.extend_from_slice(&rest[..keep]);
                self.stale += rest.len() - keep;
                if self.overflowed {
                    self.desynced = true;
                    return Progress::Failed(ExchangeError::Overflow);
                }
                self.strip_echo();
                self.desynced = false;
                return Progress::Done;
            }
            if b == 0 {
                continue;
            }
            if self.buf.push(b).is_err() {
                self.overflowed = true;
            }
        }
        Progress::Pending
    }

    /// Drop the reply just completed (it was not this command's) and wait for the next
    /// prompt within the same deadline, first feeding in what followed the prompt.
    pub fn read_on(&mut self) -> Progress {
        if self.waiting {
            return Progress::Pending;
        }
        self.stale += self.buf.len();
        self.buf.clear();
        self.waiting = true;
        self.overflowed = false;
        self.echo_seen = false;
        self.reply_start = 0;
        let carry = core::mem::take(&mut self.carry);
        self.receive(&carry)
    }

    /// Bytes received for the outstanding command so far (echo included).
    pub fn received(&self) -> usize {
        self.buf.len()
    }

    /// Time passed: fails the exchange when the deadline is reached.
    pub fn poll(&mut self, now: Instant) -> Progress {
        if self.waiting && now >= self.deadline {
            self.waiting = false;
            self.desynced = true;
            return Progress::Failed(ExchangeError::Timeout);
        }
        Progress::Pending
    }

    /// Waits for the prompt until `until` at least (an ECU answered "response pending":
    /// the adapter may hold the reply for P2*max).
    pub fn extend_deadline(&mut self, until: Instant) {
        if self.waiting {
            self.deadline = self.deadline.max(until);
        }
    }

    /// The deadline of the outstanding command.
    pub fn deadline(&self) -> Option<Instant> {
        self.waiting.then_some(self.deadline)
    }

    /// True while a command is outstanding.
    pub fn is_waiting(&self) -> bool {
        self.waiting
    }

    /// True after a timeout or overflow: the adapter may still send the old reply, so the
    /// link should be drained and resynchronised before the next command.
    pub fn desynced(&self) -> bool {
        self.desynced
    }

    /// Mark the link resynchronised (after draining it).
    pub fn mark_synced(&mut self) {
        self.desynced = false;
    }

    /// True when the last reply carried an echo of its command.
    pub fn echo_seen(&self) -> bool {
        self.echo_seen
    }

    /// Bytes dropped so far because they arrived outside an exchange or after a prompt.
    pub fn stale_bytes(&self) -> usize {
        self.stale
    }

    /// The reply of the last completed exchange, echo and what preceded it removed.
    pub fn reply(&self) -> &[u8] {
        &self.buf[self.reply_start..]
    }

    fn strip_echo(&mut self) {
        if self.command.is_empty() {
            return;
        }
        let mut offset = 0;
        for raw in self.buf.split(|c| *c == b'\r' || *c == b'\n') {
            let end = offset + raw.len();
            if same_command(raw, &self.command) {
                self.reply_start = (end + 1).min(self.buf.len());
                self.echo_seen = true;
                return;
            }
            offset = end + 1;
        }
    }
}

/// Command text equality as the ELM327 reads commands: spaces and case ignored.
pub fn same_command(line: &[u8], command: &[u8]) -> bool {
    let mut a = line.iter().filter(|c| **c != b' ' && **c > b' ');
    let mut b = command.iter().filter(|c| **c != b' ');
    loop {
        match (a.next(), b.next()) {
            (None, None) => return true,
            (Some(x), Some(y)) if x.eq_ignore_ascii_case(y) => {}
            _ => return false,
        }
    }
}

/// True when a reply's only content is `OK`.
pub fn is_ok(reply: &[u8]) -> bool {
    let mut it = lines(reply);
    it.next() == Some(b"OK") && it.next().is_none()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn late_prompt_before_start_is_dropped_and_echo_stripped() {
        let mut x = Exchange::new();
        assert_eq!(x.receive(b"OK\r\r>"), Progress::Pending);
        let out = x
            .start(b"0100", Instant(0), Duration::from_secs(1))
            .unwrap();
        assert_eq!(&out[..], b"0100\r");
        assert_eq!(x.receive(b"0100\r41 00 BE 3F A8 13\r"), Progress::Pending);
        assert_eq!(x.receive(b"\r>junk"), Progress::Done);
        assert_eq!(x.reply(), b"41 00 BE 3F A8 13\r\r");
        assert!(x.echo_seen());
        // What followed the prompt is dropped by the next command.
        assert_eq!(x.stale_bytes(), 5);
        x.start(b"010C", Instant(0), Duration::from_secs(1))
            .unwrap();
        assert_eq!(x.stale_bytes(), 5 + 4);
    }

    #[test]
    fn read_on_drops_a_stray_prompts_empty_reply_and_keeps_what_followed() {
        let mut x = Exchange::new();
        x.start(b"010C", Instant(0), Duration::from_secs(1))
            .unwrap();
        // A stray prompt and the real reply in one chunk (a coalesced notification).
        assert_eq!(x.receive(b">41 0C 1A F8\r\r>"), Progress::Done);
        assert_eq!(x.reply(), b"");
        assert_eq!(x.read_on(), Progress::Done);
        assert_eq!(x.reply(), b"41 0C 1A F8\r\r");
        // The reply arriving after the stray prompt in later chunks.
        x.start(b"010D", Instant(0), Duration::from_secs(1))
            .unwrap();
        assert_eq!(x.receive(b"\r>"), Progress::Done);
        assert_eq!(x.read_on(), Progress::Pending);
        assert_eq!(x.receive(b"41 0D 32\r\r>"), Progress::Done);
        assert_eq!(x.reply(), b"41 0D 32\r\r");
        // The deadline stays the first one.
        x.start(b"0100", Instant(0), Duration::from_millis(10))
            .unwrap();
        assert_eq!(x.receive(b">"), Progress::Done);
        assert_eq!(x.read_on(), Progress::Pending);
        assert_eq!(
            x.poll(Instant(10_000)),
            Progress::Failed(ExchangeError::Timeout)
        );
    }

    #[test]
    fn never_ending_reply_times_out() {
        let mut x = Exchange::new();
        x.start(b"0100", Instant(0), Duration::from_millis(100))
            .unwrap();
        assert_eq!(x.receive(b"41 00 41 00 41 00"), Progress::Pending);
        assert_eq!(x.poll(Instant(99_999)), Progress::Pending);
        assert_eq!(
            x.poll(Instant(100_000)),
            Progress::Failed(ExchangeError::Timeout)
        );
        assert!(x.desynced());
    }

    #[test]
    fn overflow_is_typed() {
        let mut x = Exchange::new();
        x.start(b"0100", Instant(0), Duration::from_secs(1))
            .unwrap();
        for _ in 0..MAX_REPLY {
            x.receive(b"4");
        }
        assert_eq!(x.receive(b"1>"), Progress::Failed(ExchangeError::Overflow));
    }
}
