//! SAE J1939 through an ELM327 (ELM327 data sheet, "Using J1939"): the blocking shell over
//! [`crate::host::j1939`]. [`J1939Session::start`] selects protocol A with headers on;
//! then PGN requests (`00FECA` with `AT SH EA dd F9`, the adapter answering RTS/CTS
//! itself), `AT MP hhhh 1` for one broadcast, `AT DM1` and `AT MA` for a time window, and
//! the DM3 / DM11 clears only with a [`ClearConfirmation`] (SAE J1939-73 §5.7.3, §5.7.11).
//!
//! Every wait is bounded: a request by the exchange's timeout, a monitor by its window (then
//! one character stops the adapter, data sheet "MA": any character stops monitoring, and the
//! prompt is waited for at most [`STOP_WAIT`]). Every line may be garbage: a line that is not
//! a J1939 frame is a [`J1939DriverError::Line`] when no answer came, never a panic.

use std::io::{Read, Write};
use std::string::String;
use std::vec::Vec;

use obd_j1939::address_claim::Name;
use obd_j1939::request::{self, AckControl, Acknowledgement};
use obd_j1939::tp::RxEvent;
use obd_j1939::{Address, ClearConfirmation, GLOBAL, Pgn};
use obd_wire::Duration;

use super::driver::{DriverError, Elm327, is_idle};
use super::{Clock, RealClock};
use crate::at::AtCommand;
use crate::host::exchange::ExchangeError;
use crate::host::j1939::commands::{self, TOOL_ADDRESS};
use crate::host::j1939::{Assembler, Event, LineError, ReplyLineError};
use crate::reply::{AdapterError, lines};

/// Time allowed for a setup command.
pub const SETUP_TIMEOUT: Duration = Duration::from_secs(2);
/// Time allowed for a PGN request's whole reply: the answer within Tr (200 ms) and a
/// 1785-byte BAM at its slowest (255 packets 200 ms apart would be 51 s; obdkit's trucks send
/// DM1 in tens of packets at 50 ms, so 5 s covers 90 BAM packets) (SAE J1939-21 §5.10.3.5).
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(5);
/// How long the prompt may take after a monitor was stopped.
pub const STOP_WAIT: Duration = Duration::from_secs(1);
/// A read of an empty link waits this long before trying again.
const POLL_WAIT: Duration = Duration::from_millis(1);

/// Why a J1939 operation through the ELM327 gave no data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum J1939DriverError {
    /// The link or the exchange failed (I/O, closed, no prompt in time).
    Driver(DriverError),
    /// The adapter refused a setup command (an adapter without protocol A or `AT MP`).
    Setup {
        /// The command.
        command: String,
        /// What it answered.
        reply: String,
    },
    /// Nobody answered (`NO DATA`, or no such message within the window).
    NoAnswer {
        /// What was asked for.
        pgn: Pgn,
        /// Of whom.
        address: Address,
    },
    /// The node answered with a negative acknowledgement (SAE J1939-21 §5.4.4).
    Refused {
        /// What was asked for.
        pgn: Pgn,
        /// Who refused.
        address: Address,
        /// NACK, access denied or cannot respond.
        control: AckControl,
    },
    /// The adapter printed an error message (`CAN ERROR`, `BUS BUSY`, `?`...).
    Adapter(AdapterError),
    /// A line of the reply was not a J1939 frame (and no answer came).
    Line(LineError),
    /// A multi-packet answer failed (a packet out of sequence, an abort).
    Transport(RxEvent),
}

impl core::fmt::Display for J1939DriverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            J1939DriverError::Driver(e) => write!(f, "{e}"),
            J1939DriverError::Setup { command, reply } => write!(
                f,
                "the adapter refused {command} ({reply:?}): no SAE J1939 support"
            ),
            J1939DriverError::NoAnswer { pgn, address } => write!(
                f,
                "no answer for PGN {} from {address:02X} through the ELM327",
                pgn.raw()
            ),
            J1939DriverError::Refused {
                pgn,
                address,
                control,
            } => write!(f, "{address:02X} refused PGN {} ({control:?})", pgn.raw()),
            J1939DriverError::Adapter(e) => write!(f, "the adapter answered {}", e.text()),
            J1939DriverError::Line(e) => write!(f, "{e}"),
            J1939DriverError::Transport(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for J1939DriverError {}

impl From<DriverError> for J1939DriverError {
    fn from(e: DriverError) -> Self {
        J1939DriverError::Driver(e)
    }
}

/// One J1939 message read through the adapter, owned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct J1939Message {
    /// Its PGN.
    pub pgn: Pgn,
    /// The sender.
    pub source: Address,
    /// The destination (global for broadcasts).
    pub destination: Address,
    /// The data (reassembled when it came by the transport protocol).
    pub data: Vec<u8>,
}

/// What the lines of one reply or monitor held.
#[derive(Debug, Default)]
pub struct Parsed {
    /// The messages, in order.
    pub messages: Vec<J1939Message>,
    /// The first line that was not a frame.
    pub bad_line: Option<LineError>,
    /// The first adapter error message (other than `STOPPED`).
    pub adapter: Option<AdapterError>,
    /// Transfers that failed.
    pub failures: Vec<RxEvent>,
}

/// Reads the lines of `reply` (headers on) into messages ([`Assembler`]).
pub fn parse_reply(reply: &[u8]) -> Parsed {
    let mut a = Assembler::new(TOOL_ADDRESS);
    let mut p = Parsed::default();
    for line in lines(reply) {
        match a.on_line(line) {
            Ok(Event::Message(m)) => p.messages.push(J1939Message {
                pgn: m.pgn,
                source: m.source,
                destination: m.destination,
                data: m.data.to_vec(),
            }),
            Ok(Event::Nothing) => {}
            Err(ReplyLineError::Adapter(AdapterError::Stopped)) => {}
            Err(ReplyLineError::Adapter(e)) => {
                p.adapter.get_or_insert(e);
            }
            Err(ReplyLineError::Line(e)) => {
                p.bad_line.get_or_insert(e);
            }
        }
        while let Some(e) = a.next_failure() {
            p.failures.push(e);
        }
    }
    p
}

/// The answer to a request for `pgn` of `address` in a parsed reply, or why there is none.
fn answer(p: Parsed, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939DriverError> {
    let from = |s: Address| address == GLOBAL || s == address;
    for m in &p.messages {
        if m.pgn == pgn && from(m.source) {
            return Ok(m.data.clone());
        }
        if m.pgn == Pgn::ACKNOWLEDGEMENT
            && from(m.source)
            && let Ok(a) = Acknowledgement::parse(&m.data)
            && a.pgn == pgn
            && a.control != AckControl::Ack
        {
            return Err(J1939DriverError::Refused {
                pgn,
                address: m.source,
                control: a.control,
            });
        }
    }
    if let Some(e) = p.failures.iter().find(|e| e.pgn == pgn) {
        return Err(J1939DriverError::Transport(*e));
    }
    if let Some(e) = p.bad_line {
        return Err(J1939DriverError::Line(e));
    }
    match p.adapter {
        None | Some(AdapterError::NoData) => Err(J1939DriverError::NoAnswer { pgn, address }),
        Some(e) => Err(J1939DriverError::Adapter(e)),
    }
}

fn has_ok(reply: &[u8]) -> bool {
    lines(reply).any(|l| l == b"OK")
}

/// An ELM327 switched to protocol A (SAE J1939).
#[derive(Debug)]
pub struct J1939Session<L, C = RealClock> {
    driver: Elm327<L, C>,
    /// The destination `AT SH EA dd F9` is set to.
    header: Option<Address>,
}

impl<L: Read + Write, C: Clock> J1939Session<L, C> {
    /// Puts the adapter on protocol A with headers on ([`commands::setup`]); an adapter that
    /// refuses any of it is a [`J1939DriverError::Setup`].
    pub fn start(driver: Elm327<L, C>) -> Result<Self, J1939DriverError> {
        Self::start_keeping(driver).map_err(|(e, _)| e)
    }

    /// [`J1939Session::start`], the driver handed back with the error.
    pub fn start_keeping(
        mut driver: Elm327<L, C>,
    ) -> Result<Self, (J1939DriverError, std::boxed::Box<Elm327<L, C>>)> {
        let first = [AtCommand::Echo(false), AtCommand::Linefeeds(false)];
        for cmd in first.iter().chain(commands::setup().iter()) {
            let text = cmd.encode();
            let reply = match driver.command(text.as_bytes(), SETUP_TIMEOUT) {
                Ok(r) => r,
                Err(e) => return Err((e.into(), std::boxed::Box::new(driver))),
            };
            if !has_ok(&reply) {
                let e = J1939DriverError::Setup {
                    command: text.as_str().into(),
                    reply: String::from_utf8_lossy(&reply).into_owned(),
                };
                return Err((e, std::boxed::Box::new(driver)));
            }
        }
        Ok(J1939Session {
            driver,
            header: None,
        })
    }

    /// The driver back (its adapter still on protocol A: run its init to leave it).
    pub fn into_driver(self) -> Elm327<L, C> {
        self.driver
    }

    /// The adapter's identity line (`AT I`, e.g. `ELM327 v1.5`), if it gives one.
    pub fn identity(&mut self) -> Option<String> {
        let reply = self.driver.command(b"ATI", SETUP_TIMEOUT).ok()?;
        lines(&reply)
            .find(|l| crate::reply::values::parse_identity(l).is_some())
            .map(|l| String::from_utf8_lossy(l).into_owned())
    }

    /// The driver underneath.
    pub fn driver_mut(&mut self) -> &mut Elm327<L, C> {
        &mut self.driver
    }

    /// The time on the driver's clock.
    pub fn now(&self) -> obd_wire::Instant {
        self.driver.clock.now()
    }

    fn set_header(&mut self, destination: Address) -> Result<(), J1939DriverError> {
        if self.header == Some(destination) {
            return Ok(());
        }
        let cmd = commands::request_header(destination).encode();
        let reply = self.driver.command(cmd.as_bytes(), SETUP_TIMEOUT)?;
        if !has_ok(&reply) {
            return Err(J1939DriverError::Setup {
                command: cmd.as_str().into(),
                reply: String::from_utf8_lossy(&reply).into_owned(),
            });
        }
        self.header = Some(destination);
        Ok(())
    }

    /// Sends the request in `frame` (PGN 59904, its three data bytes the PGN least
    /// significant first) to `destination` and returns the reply's text: up to the first
    /// whole answer, or every answer until the adapter's timeout (`every_answer`).
    fn send_request(
        &mut self,
        frame: &obd_wire::CanFrame,
        destination: Address,
        every_answer: bool,
    ) -> Result<Vec<u8>, J1939DriverError> {
        self.set_header(destination)?;
        let d = frame.data();
        let pgn = match d {
            [a, b, c] => Pgn::from_le_bytes([*a, *b, *c]),
            _ => None,
        }
        .ok_or(J1939DriverError::Line(LineError::Empty))?;
        let line = if every_answer {
            commands::request_all(pgn)
        } else {
            commands::request_line(pgn)
        };
        match self.driver.command(line.as_bytes(), REQUEST_TIMEOUT) {
            Ok(r) => Ok(r),
            Err(DriverError::Exchange(ExchangeError::Timeout)) => Err(J1939DriverError::NoAnswer {
                pgn,
                address: destination,
            }),
            Err(e) => Err(e.into()),
        }
    }

    /// Requests `pgn` from `address` ([`GLOBAL`]: any node) and returns its data (SAE
    /// J1939-21 §5.4.2). DM3 and DM11 are refused here: use [`J1939Session::clear`].
    pub fn request(&mut self, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939DriverError> {
        let frame = request::request(pgn, TOOL_ADDRESS, address).map_err(|_| {
            J1939DriverError::Refused {
                pgn,
                address,
                control: AckControl::AccessDenied,
            }
        })?;
        // Once more when nobody answered: the answer may wait behind the node's running
        // BAM (SAE J1939-21 §5.10.3.5) for longer than the adapter's timeout.
        let mut result = Err(J1939DriverError::NoAnswer { pgn, address });
        for _ in 0..2 {
            let reply = self.send_request(&frame, address, false)?;
            result = answer(parse_reply(&reply), pgn, address);
            if !matches!(result, Err(J1939DriverError::NoAnswer { .. })) {
                break;
            }
        }
        result
    }

    /// Clears the active (DM11, `active`) or previously active (DM3) codes of `address`,
    /// with the user's confirmation, and reads its acknowledgement.
    pub fn clear(
        &mut self,
        active: bool,
        confirm: ClearConfirmation,
        address: Address,
    ) -> Result<(), J1939DriverError> {
        let (frame, pgn) = if active {
            (
                request::clear_active(confirm, TOOL_ADDRESS, address),
                Pgn::DM11,
            )
        } else {
            (
                request::clear_previously_active(confirm, TOOL_ADDRESS, address),
                Pgn::DM3,
            )
        };
        let reply = self.send_request(&frame, address, false)?;
        let p = parse_reply(&reply);
        let ack = p.messages.iter().find_map(|m| {
            let a = Acknowledgement::parse(&m.data).ok()?;
            (m.pgn == Pgn::ACKNOWLEDGEMENT && m.source == address && a.pgn == pgn)
                .then_some(a.control)
        });
        match ack {
            Some(AckControl::Ack) => Ok(()),
            Some(control) => Err(J1939DriverError::Refused {
                pgn,
                address,
                control,
            }),
            None => answer(p, pgn, address).map(|_| ()),
        }
    }

    /// The next broadcast of `pgn` from `source` by `AT MP hhhh 1`, waiting `timeout` at
    /// most (a broadcast of another node is skipped, three times at most).
    pub fn broadcast(
        &mut self,
        pgn: Pgn,
        source: Address,
        timeout: Duration,
    ) -> Result<Vec<u8>, J1939DriverError> {
        let end = self.now() + timeout;
        for _ in 0..3 {
            let left = end - self.now();
            if left == Duration::ZERO {
                break;
            }
            let cmd = commands::monitor(pgn, Some(1)).encode();
            let reply = match self.driver.command(cmd.as_bytes(), left) {
                Ok(r) => r,
                Err(DriverError::Exchange(ExchangeError::Timeout)) => break,
                Err(e) => return Err(e.into()),
            };
            match answer(parse_reply(&reply), pgn, source) {
                Err(J1939DriverError::NoAnswer { .. }) => continue,
                r => return r,
            }
        }
        Err(J1939DriverError::NoAnswer {
            pgn,
            address: source,
        })
    }

    /// Sends `cmd` (a monitor: `AT DM1`, `AT MA`, `AT MP hhhh`), reads for `window`, stops
    /// the adapter with one character and reads up to its prompt; the text. A monitor that
    /// ended by itself (its count reached, `BUFFER FULL`, `?`) ends the read at its prompt.
    pub fn monitor_for(
        &mut self,
        cmd: &AtCommand,
        window: Duration,
    ) -> Result<Vec<u8>, J1939DriverError> {
        let mut line = cmd.encode().as_bytes().to_vec();
        line.push(b'\r');
        self.write(&line)?;
        let mut got = Vec::new();
        let end = self.now() + window;
        if !self.read_to(&mut got, end)? {
            self.write(b" ")?;
            let end = self.now() + STOP_WAIT;
            if !self.read_to(&mut got, end)? {
                // No prompt after the stop: whatever comes later is dropped.
                self.driver.drain()?;
            }
        }
        Ok(got)
    }

    /// The DM1 broadcasts heard within `window` by `AT DM1` (multi-packet ones reassembled).
    pub fn dm1_broadcasts(
        &mut self,
        window: Duration,
    ) -> Result<Vec<J1939Message>, J1939DriverError> {
        let text = self.monitor_for(&AtCommand::MonitorDm1, window)?;
        let p = parse_reply(&text);
        if p.messages.is_empty() {
            if let Some(e) = p.adapter {
                return Err(J1939DriverError::Adapter(e));
            }
            if let Some(e) = p.bad_line {
                return Err(J1939DriverError::Line(e));
            }
        }
        Ok(p.messages
            .into_iter()
            .filter(|m| m.pgn == Pgn::DM1)
            .collect())
    }

    /// The nodes on the bus: those that claim an address when asked (PGN 60928 requested
    /// from all, SAE J1939-81 §4.4.1) and those heard by `AT MA` within `window`.
    pub fn discover(
        &mut self,
        window: Duration,
    ) -> Result<Vec<(Address, Option<Name>)>, J1939DriverError> {
        let mut out: Vec<(Address, Option<Name>)> = Vec::new();
        if let Ok(f) = request::request(Pgn::ADDRESS_CLAIMED, TOOL_ADDRESS, GLOBAL)
            && let Ok(reply) = self.send_request(&f, GLOBAL, true)
        {
            for m in parse_reply(&reply).messages {
                if m.pgn == Pgn::ADDRESS_CLAIMED
                    && let Some(b) = m.data.first_chunk::<8>()
                {
                    out.push((m.source, Some(Name::from_bytes(*b))));
                }
            }
        }
        let text = self.monitor_for(&AtCommand::MonitorAll, window)?;
        for m in parse_reply(&text).messages {
            if !out.iter().any(|(a, _)| *a == m.source) {
                out.push((m.source, None));
            }
        }
        out.sort_by_key(|(a, _)| *a);
        Ok(out)
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), J1939DriverError> {
        let link = &mut self.driver.link;
        link.write_all(bytes)
            .and_then(|_| link.flush())
            .map_err(|e| J1939DriverError::Driver(DriverError::Io(e.kind())))
    }

    /// Reads into `got` until a prompt ends it (true) or `end` (false).
    fn read_to(
        &mut self,
        got: &mut Vec<u8>,
        end: obd_wire::Instant,
    ) -> Result<bool, J1939DriverError> {
        let mut buf = [0u8; 256];
        while self.now() < end {
            match self.driver.link.read(&mut buf) {
                Ok(0) => return Err(DriverError::Disconnected.into()),
                Ok(n) => {
                    got.extend_from_slice(&buf[..n]);
                    if got.ends_with(b">") {
                        return Ok(true);
                    }
                }
                Err(e) if is_idle(e.kind()) => self.driver.clock.wait(POLL_WAIT),
                Err(e) => return Err(DriverError::Io(e.kind()).into()),
            }
        }
        Ok(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_refusals_and_garbage() {
        let dm1 = b"6 0FECA 00 44 FF 64 00 01 05 FF FF\r\r>";
        let p = parse_reply(dm1);
        assert_eq!(answer(p, Pgn::DM1, 0).unwrap().len(), 8);
        let nack = b"6 0E8FF 00 01 FF FF FF F9 CA FE 00\r\r>";
        assert!(matches!(
            answer(parse_reply(nack), Pgn::DM1, 0),
            Err(J1939DriverError::Refused {
                control: AckControl::Nack,
                ..
            })
        ));
        assert_eq!(
            answer(parse_reply(b"NO DATA\r\r>"), Pgn::DM1, 0),
            Err(J1939DriverError::NoAnswer {
                pgn: Pgn::DM1,
                address: 0
            })
        );
        assert_eq!(
            answer(parse_reply(b"CAN ERROR\r\r>"), Pgn::DM1, 0),
            Err(J1939DriverError::Adapter(AdapterError::CanError))
        );
        // A BAM whose last packet was cut mid-line: a typed error, no message.
        let cut = b"7 0ECFF 00 20 0E 00 02 FF CA FE 00\r7 0EBFF 00 01 44 FF 64 00 01 05 6E\r7 0EBFF 00 02 00 0\r\r>";
        assert_eq!(
            answer(parse_reply(cut), Pgn::DM1, 0),
            Err(J1939DriverError::Line(LineError::OddData))
        );
        // Another node's answer is not the engine's.
        assert!(matches!(
            answer(parse_reply(dm1), Pgn::DM1, 0x17),
            Err(J1939DriverError::NoAnswer { .. })
        ));
    }
}
