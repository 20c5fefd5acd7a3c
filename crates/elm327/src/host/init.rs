//! Reset, init, protocol detection and speed-up detection as a sans-IO state machine.
//!
//! The sequence (ELM327 data sheet, "Using the ELM327", "Selecting protocols"):
//! `AT WS` (warm start: the identity without the power-on LED test; `AT Z` where a clone
//! refuses it), `AT E0`, `AT L0`, `AT S0`, `AT H1`, `AT SP 0` (or the chosen protocol, or
//! `AT TP n` for the protocol this adapter found last time, [`Init::prefer`]), `AT AT1`,
//! `01 00` (the search), `AT DPN` (or `AT DP`). A remembered protocol that no longer
//! answers is followed by `AT SP 0` and the automatic search. If the search finds nothing
//! (an error line, no data line at all, or `AT DPN` answering `A0`), `AT TP n` + `01 00`
//! for each protocol of [`FALLBACK_ORDER`], cheapest first. The whole connect has one
//! bound ([`Config::connect_timeout`]): every command's timeout is cut to what is left, so
//! an adapter that stays in `SEARCHING...` costs that bound, not one search per protocol.
//! Then each speed-up is tried and kept only if its reply reads the same as without it: the
//! response count (`01 00 n`), a tuned `AT ST`, several PIDs in one request (`01 00 20`,
//! CAN only, when PID 0x20 is supported) and the bare-CR repeat. Commands a clone answers
//! `?` fall back to the behaviour without them.

use heapless::{String, Vec};
use obd_wire::{Duration, Instant};

use super::exchange::{ExchangeError, MAX_COMMAND, MAX_REPLY, is_ok};
use super::request::command_for;
use super::session::{Capabilities, Quirks, Session};
use crate::at::AtCommand;
use crate::protocol::{FALLBACK_ORDER, Protocol};
use crate::reply::values::{find_identity, parse_dp, parse_dpn};
use crate::reply::{AdapterError, Line, ReplyError, Response, classify, lines, parse_response};

mod config;
pub use config::{Attempt, Config, InitError};

/// A completed exchange as the state machine sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reply<'a> {
    /// The reply text (echo removed).
    pub text: &'a [u8],
    /// The reply carried an echo of the command.
    pub echoed: bool,
}

/// What the shell does next.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Step {
    /// Send this command (no CR; empty = bare CR) and feed its reply to [`Init::step`].
    Send {
        /// The command line.
        command: Vec<u8, MAX_COMMAND>,
        /// Time to wait for its prompt.
        timeout: Duration,
        /// Stop whatever the adapter is doing and drain the link first (the previous reply
        /// was out of step, e.g. the adapter was busy when `AT Z` was sent).
        resync: bool,
    },
    /// Init is over.
    Done(Result<Session, InitError>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    WarmStart,
    Reset,
    Echo,
    Linefeeds,
    Spaces,
    Headers,
    SetProtocol,
    Adaptive,
    Probe,
    AutoAgain,
    TryProtocol(usize),
    TryProbe(usize),
    Dpn,
    Dp,
    CountSuffix,
    Timeout,
    MultiPid,
    /// The multi-PID line again without the count digit (some clones and emulators refuse
    /// the digit after several PIDs but take it after one).
    MultiPidPlain,
    Repeat1,
    Repeat2,
    Done,
}

/// The init state machine. Call [`step`](Self::step) with `None` first, then with each
/// reply, until it returns [`Step::Done`].
#[derive(Debug)]
pub struct Init {
    cfg: Config,
    stage: Stage,
    resets: u8,
    session: Session,
    probe: Vec<u8, MAX_REPLY>,
    /// Two supported PIDs with their SAE J1979 data lengths, to try in one request.
    pid_pair: Option<[(u8, usize); 2]>,
    sent_at: Instant,
    last_error: Option<AdapterError>,
    after_e0: bool,
    /// The protocol this adapter (by identity) found last time: tried first.
    preferred: Option<(String<32>, Protocol)>,
    using_preferred: bool,
    deadline: Option<Instant>,
    /// The warm start's reply was out of step (the adapter was busy): drain before `AT Z`.
    warm_start_dirty: bool,
}

/// What a `01 00` reply says about the connection: `Ok` when it carries at least one data
/// line, else the adapter error it printed (`None`: only status lines such as
/// `SEARCHING...`, or nothing at all, the empty answer some adapters give when their search
/// found nothing).
fn probe_outcome(text: &[u8]) -> Result<(), Option<AdapterError>> {
    if let Some(e) = crate::reply::status::wrapped_error(text) {
        return Err(Some(e));
    }
    let mut data = false;
    for l in lines(text) {
        match classify(l) {
            Line::Error(e) => return Err(Some(e)),
            Line::Other(_) => data = true,
            _ => {}
        }
    }
    if data { Ok(()) } else { Err(None) }
}

/// The adapter error worth reporting after several attempts: one that says what went wrong
/// (`BUS INIT: ...ERROR`, `CAN ERROR`) over `UNABLE TO CONNECT`, and that over `NO DATA`
/// (what a protocol the car does not speak answers).
fn most_telling(old: Option<AdapterError>, new: Option<AdapterError>) -> Option<AdapterError> {
    let rank = |e: &Option<AdapterError>| match e {
        None => 0,
        Some(AdapterError::NoData) => 1,
        Some(AdapterError::UnableToConnect) => 2,
        Some(_) => 3,
    };
    if rank(&new) > rank(&old) { new } else { old }
}

fn first_error(text: &[u8]) -> Option<AdapterError> {
    lines(text).find_map(|l| match classify(l) {
        Line::Error(e) => Some(e),
        _ => None,
    })
}

/// SAE J1979 PIDs of fixed length the multi-PID test may use: (PID, data bytes).
const KNOWN_PIDS: [(u8, usize); 8] = [
    (0x0C, 2),
    (0x0D, 1),
    (0x05, 1),
    (0x04, 1),
    (0x0B, 1),
    (0x0F, 1),
    (0x11, 1),
    (0x01, 4),
];

/// Two PIDs to try in one request from a PID 00 bitmap (SAE J1979 PID 00: bit 7 of byte A is
/// PID 01, ..., bit 0 of byte D is PID 20): PIDs 00 and 20 when 20 is supported, else two
/// supported PIDs of known length.
fn pid_pair(bitmap: &[u8]) -> Option<[(u8, usize); 2]> {
    let supported = |pid: u8| {
        let bit = (pid - 1) as usize;
        bitmap
            .get(bit / 8)
            .is_some_and(|b| b & (0x80 >> (bit % 8)) != 0)
    };
    if supported(0x20) {
        return Some([(0x00, 4), (0x20, 4)]);
    }
    let mut it = KNOWN_PIDS.iter().copied().filter(|(p, _)| supported(*p));
    Some([it.next()?, it.next()?])
}

fn essential(r: Result<&[u8], ExchangeError>) -> Result<&[u8], InitError> {
    r.map_err(InitError::Link)
}

fn refused(text: &[u8]) -> bool {
    first_error(text) == Some(AdapterError::Unknown)
}

fn at(cmd: AtCommand) -> Vec<u8, MAX_COMMAND> {
    let mut v = Vec::new();
    let _ = v.extend_from_slice(cmd.encode().as_bytes());
    v
}

impl Init {
    /// A new init run.
    pub fn new(cfg: Config) -> Self {
        Init {
            cfg,
            stage: if cfg.warm_start {
                Stage::WarmStart
            } else {
                Stage::Reset
            },
            resets: 0,
            session: Session {
                identity: String::new(),
                protocol: Protocol::Can11_500,
                headers: false,
                ecus: 0,
                latency: None,
                caps: Capabilities::default(),
                quirks: Quirks::default(),
            },
            probe: Vec::new(),
            pid_pair: None,
            sent_at: Instant::ZERO,
            last_error: None,
            after_e0: false,
            preferred: None,
            using_preferred: false,
            deadline: None,
            warm_start_dirty: false,
        }
    }

    /// Try `protocol` first (`AT TP n`, no search) when the adapter's identity line is
    /// `identity`: the protocol this adapter found last time. Ignored when
    /// [`Config::protocol`] is set or the identity differs.
    pub fn prefer(&mut self, identity: &str, protocol: Protocol) {
        let mut id = String::new();
        if id.push_str(identity).is_ok() {
            self.preferred = Some((id, protocol));
        }
    }

    /// What init is doing now.
    pub fn attempt(&self) -> Attempt {
        match self.stage {
            Stage::WarmStart
            | Stage::Reset
            | Stage::Echo
            | Stage::Linefeeds
            | Stage::Spaces
            | Stage::Headers => Attempt::Reset,
            Stage::SetProtocol | Stage::Adaptive | Stage::Probe => {
                match (self.cfg.protocol, self.using_preferred) {
                    (Some(p), _) => Attempt::Given(p),
                    (None, true) => self
                        .preferred
                        .as_ref()
                        .map_or(Attempt::Search, |(_, p)| Attempt::Remembered(*p)),
                    (None, false) => Attempt::Search,
                }
            }
            Stage::AutoAgain | Stage::Dpn | Stage::Dp => Attempt::Search,
            Stage::TryProtocol(i) | Stage::TryProbe(i) => Attempt::Protocol {
                protocol: FALLBACK_ORDER[i],
                index: i as u8 + 1,
                of: FALLBACK_ORDER.len() as u8,
            },
            _ => Attempt::SpeedUps(self.session.protocol),
        }
    }

    fn after_probe_stage(&self) -> bool {
        matches!(
            self.stage,
            Stage::CountSuffix
                | Stage::Timeout
                | Stage::MultiPid
                | Stage::MultiPidPlain
                | Stage::Repeat1
                | Stage::Repeat2
        )
    }

    /// Advance with the reply to the last command (`None` on the first call).
    pub fn step(&mut self, reply: Option<Result<Reply<'_>, ExchangeError>>, now: Instant) -> Step {
        if let Some(r) = reply {
            if let Ok(r) = &r {
                if r.echoed && self.after_e0 {
                    self.session.quirks.echo_despite_e0 = true;
                }
            }
            if let Err(e) = self.handle(r.map(|r| r.text), now) {
                self.stage = Stage::Done;
                return Step::Done(Err(e));
            }
        }
        if self.stage == Stage::Done {
            return Step::Done(Ok(self.session.clone()));
        }
        let deadline = *self.deadline.get_or_insert(now + self.cfg.connect_timeout);
        if now >= deadline {
            self.stage = Stage::Done;
            if self.after_probe_stage() {
                // A protocol answered; the speed-ups not yet tested stay off.
                return Step::Done(Ok(self.session.clone()));
            }
            return Step::Done(Err(InitError::OutOfTime(self.last_error)));
        }
        self.sent_at = now;
        let (command, timeout) = self.command();
        let left = deadline - now;
        let timeout = if timeout > left { left } else { timeout };
        Step::Send {
            command,
            timeout,
            resync: self.stage == Stage::Reset && (self.resets > 0 || self.warm_start_dirty),
        }
    }

    fn command(&self) -> (Vec<u8, MAX_COMMAND>, Duration) {
        use AtCommand as C;
        let c = &self.cfg;
        let t = c.command_timeout;
        let probe = || {
            let mut v = Vec::new();
            let _ = v.extend_from_slice(b"0100");
            v
        };
        match self.stage {
            Stage::WarmStart => (at(C::WarmStart), c.reset_timeout),
            Stage::Reset => (at(C::Reset), c.reset_timeout),
            Stage::Echo => (at(C::Echo(false)), t),
            Stage::Linefeeds => (at(C::Linefeeds(false)), t),
            Stage::Spaces => (at(C::Spaces(false)), t),
            Stage::Headers => (at(C::Headers(true)), t),
            Stage::SetProtocol => match (c.protocol, self.using_preferred, &self.preferred) {
                (None, true, Some((_, p))) => (
                    at(C::TryProtocol {
                        auto: false,
                        protocol: *p,
                    }),
                    t,
                ),
                _ => (
                    at(C::SetProtocol {
                        auto: c.protocol.is_none(),
                        protocol: c.protocol,
                    }),
                    t,
                ),
            },
            Stage::AutoAgain => (
                at(C::SetProtocol {
                    auto: true,
                    protocol: None,
                }),
                t,
            ),
            Stage::Adaptive => (at(C::AdaptiveTiming(c.adaptive.unwrap_or(1).min(2))), t),
            Stage::Probe if self.using_preferred || c.protocol.is_some() => {
                (probe(), c.try_timeout)
            }
            Stage::Probe => (probe(), c.search_timeout),
            Stage::TryProbe(_) => (probe(), c.try_timeout),
            Stage::TryProtocol(i) => (
                at(C::TryProtocol {
                    auto: false,
                    protocol: FALLBACK_ORDER[i],
                }),
                t,
            ),
            Stage::Dpn => (at(C::DescribeProtocolNumber), t),
            Stage::Dp => (at(C::DescribeProtocol), t),
            Stage::CountSuffix => {
                let mut v = probe();
                let _ = v.push(crate::hex::nibble(self.session.ecus));
                (v, t)
            }
            Stage::Timeout => (at(C::SetTimeout(self.tuned_timeout())), t),
            Stage::MultiPid | Stage::MultiPidPlain => {
                let mut v: Vec<u8, MAX_COMMAND> = Vec::new();
                let _ = v.extend_from_slice(b"01");
                for (pid, _) in self.pid_pair.unwrap_or([(0, 4), (0x20, 4)]) {
                    let _ = v.extend_from_slice(&crate::hex::byte_digits(pid));
                }
                if self.session.caps.count_suffix && self.stage == Stage::MultiPid {
                    let _ = v.push(crate::hex::nibble(self.session.ecus));
                }
                (v, t)
            }
            Stage::Repeat1 => {
                let mut s = self.session.clone();
                s.caps.repeat = false;
                (
                    command_for(&s, &[0x01, 0x00], None, None).unwrap_or_default(),
                    t,
                )
            }
            Stage::Repeat2 => (Vec::new(), t),
            Stage::Done => (Vec::new(), t),
        }
    }

    /// `AT ST` from the measured latency: four times it plus 20 ms, within 100-200 ms
    /// (ISO 15765-4 gives ECUs P2 = 50 ms; the floor keeps slow gateways answered).
    fn tuned_timeout(&self) -> u8 {
        let lat = self.session.latency.map_or(200, |l| l.as_millis());
        let ms = 4 * lat + 20;
        (ms.div_ceil(4)).clamp(0x19, 0x32) as u8
    }

    fn parse(&self, text: &[u8]) -> Result<Response, ReplyError> {
        parse_response(text, &self.session.reply_format())
    }

    fn same_as_probe(&self, r: &Response) -> bool {
        let mut r = r.clone();
        r.drop_repeats();
        r.messages.len() == self.session.ecus as usize
            && r.messages.iter().all(|m| m.data.starts_with(&[0x41, 0x00]))
    }

    fn after_probe(&mut self) -> Result<(), InitError> {
        let mut r = parse_response(&self.probe, &self.session.reply_format())
            .map_err(InitError::BadProbe)?;
        r.drop_repeats();
        self.session.ecus = r.messages.len().min(15) as u8;
        self.pid_pair = r
            .messages
            .iter()
            .find(|m| m.data.len() >= 6 && m.data[..2] == [0x41, 0x00])
            .and_then(|m| pid_pair(&m.data[2..6]));
        self.stage = if self.cfg.count_suffix && self.session.ecus > 0 {
            Stage::CountSuffix
        } else {
            self.after_timing()
        };
        Ok(())
    }

    fn after_timing(&self) -> Stage {
        if self.cfg.multi_pid && self.pid_pair.is_some() && self.session.protocol.is_can() {
            Stage::MultiPid
        } else {
            self.after_multi()
        }
    }

    fn after_multi(&self) -> Stage {
        if self.cfg.repeat {
            Stage::Repeat1
        } else {
            Stage::Done
        }
    }

    fn handle(
        &mut self,
        reply: Result<&[u8], ExchangeError>,
        now: Instant,
    ) -> Result<(), InitError> {
        let q = &mut self.session.quirks;
        let caps = &mut self.session.caps;
        match self.stage {
            Stage::WarmStart | Stage::Reset => match reply.ok().and_then(find_identity) {
                Some(id) => {
                    self.session.identity.clear();
                    for &c in id.chip.iter().chain(b" v").chain(id.version) {
                        let _ = self.session.identity.push(c as char);
                    }
                    self.using_preferred = self.cfg.protocol.is_none()
                        && self
                            .preferred
                            .as_ref()
                            .is_some_and(|(id, _)| *id == self.session.identity);
                    self.stage = Stage::Echo;
                }
                None if self.stage == Stage::WarmStart => {
                    // Refused (`?` on some clones): the full reset. Any other answer (a
                    // search interrupted: `STOPPED`, late bytes, nothing) leaves the link
                    // out of step: drain it first.
                    let refused_cleanly = reply.is_ok_and(|t| {
                        let mut it = lines(t);
                        it.next() == Some(b"?") && it.next().is_none()
                    });
                    q.no_warm_start = refused_cleanly;
                    self.warm_start_dirty = !refused_cleanly;
                    self.stage = Stage::Reset;
                }
                None => {
                    self.resets += 1;
                    if self.resets >= 3 {
                        return Err(InitError::NoAdapter);
                    }
                }
            },
            Stage::Echo => {
                let t = essential(reply)?;
                if refused(t) {
                    q.refused += 1;
                }
                self.after_e0 = true;
                self.stage = Stage::Linefeeds;
            }
            Stage::Linefeeds => {
                let t = essential(reply)?;
                if refused(t) {
                    q.refused += 1;
                }
                self.stage = if self.cfg.spaces_off {
                    Stage::Spaces
                } else {
                    Stage::Headers
                };
            }
            Stage::Spaces => {
                let t = essential(reply)?;
                if !is_ok(t) {
                    q.spaces_forced = true;
                    q.refused += 1;
                }
                self.stage = Stage::Headers;
            }
            Stage::Headers => {
                let t = essential(reply)?;
                self.session.headers = is_ok(t);
                if !self.session.headers {
                    q.no_headers = true;
                    q.refused += 1;
                }
                self.stage = Stage::SetProtocol;
            }
            Stage::SetProtocol => {
                if !is_ok(essential(reply)?) {
                    return Err(InitError::Refused);
                }
                self.stage = if self.cfg.adaptive.is_some() {
                    Stage::Adaptive
                } else {
                    Stage::Probe
                };
            }
            Stage::Adaptive => {
                if reply.is_ok_and(is_ok) {
                    caps.adaptive = self.cfg.adaptive.unwrap_or(1).min(2);
                } else {
                    q.refused += 1;
                }
                self.stage = Stage::Probe;
            }
            Stage::Probe | Stage::TryProbe(_) => {
                let ok_text = match reply {
                    Ok(t) => match probe_outcome(t) {
                        Ok(()) => Some(t),
                        Err(e) => {
                            self.last_error = most_telling(self.last_error, e);
                            None
                        }
                    },
                    Err(_) => None,
                };
                match (ok_text, self.stage) {
                    (Some(t), Stage::Probe) => {
                        self.probe.clear();
                        let _ = self.probe.extend_from_slice(t);
                        match (self.using_preferred, &self.preferred) {
                            (true, Some((_, p))) => {
                                self.session.protocol = *p;
                                return self.after_probe();
                            }
                            _ => self.stage = Stage::Dpn,
                        }
                    }
                    (Some(t), Stage::TryProbe(i)) => {
                        self.probe.clear();
                        let _ = self.probe.extend_from_slice(t);
                        self.session.protocol = FALLBACK_ORDER[i];
                        return self.after_probe();
                    }
                    (None, Stage::Probe) if self.using_preferred => {
                        self.using_preferred = false;
                        self.stage = Stage::AutoAgain;
                    }
                    (None, Stage::Probe) if self.cfg.protocol.is_none() => {
                        self.stage = Stage::TryProtocol(0)
                    }
                    (None, Stage::TryProbe(i)) if i + 1 < FALLBACK_ORDER.len() => {
                        self.stage = Stage::TryProtocol(i + 1)
                    }
                    _ => return Err(InitError::NoVehicle(self.last_error)),
                }
            }
            Stage::AutoAgain => {
                if !is_ok(essential(reply)?) {
                    return Err(InitError::Refused);
                }
                self.stage = Stage::Probe;
            }
            Stage::TryProtocol(i) => {
                essential(reply)?;
                self.stage = Stage::TryProbe(i);
            }
            Stage::Dpn | Stage::Dp => {
                let stage = self.stage;
                let report = reply.ok().and_then(|t| {
                    let line = lines(t).next()?;
                    if stage == Stage::Dpn {
                        parse_dpn(line)
                    } else {
                        parse_dp(line)
                    }
                });
                match report.map(|r| r.protocol) {
                    Some(Some(p)) => {
                        self.session.protocol = p;
                        return self.after_probe();
                    }
                    // `A0`: searching, nothing found, although 01 00 printed something.
                    Some(None) if self.cfg.protocol.is_none() => {
                        self.stage = Stage::TryProtocol(0);
                    }
                    _ if stage == Stage::Dpn => {
                        q.no_dpn = true;
                        self.stage = Stage::Dp;
                    }
                    _ => return Err(InitError::UnknownProtocol),
                }
            }
            Stage::CountSuffix => {
                if let Ok(r) = reply.map(|t| self.parse(t)) {
                    if r.as_ref().is_ok_and(|r| self.same_as_probe(r)) {
                        self.session.caps.count_suffix = true;
                        self.session.latency = Some(now - self.sent_at);
                    }
                }
                self.stage = if self.session.caps.count_suffix && self.cfg.tune_timeout {
                    Stage::Timeout
                } else {
                    self.after_timing()
                };
            }
            Stage::Timeout => {
                if reply.is_ok_and(is_ok) {
                    self.session.caps.timeout = Some(self.tuned_timeout());
                }
                self.stage = self.after_timing();
            }
            Stage::MultiPid | Stage::MultiPidPlain => {
                let parsed = reply.map(|t| self.parse(t));
                if let Ok(Ok(r)) = &parsed {
                    if let Some([(p1, l1), (p2, l2)]) = self.pid_pair {
                        self.session.caps.multi_pid = r.messages.iter().any(|m| {
                            m.data.len() == 3 + l1 + l2
                                && m.data[..2] == [0x41, p1]
                                && m.data[2 + l1] == p2
                        });
                    }
                }
                let with_digit = self.session.caps.count_suffix && self.stage == Stage::MultiPid;
                self.session.caps.count_suffix_multi = with_digit && self.session.caps.multi_pid;
                let refused = matches!(parsed, Ok(Err(ReplyError::Adapter(AdapterError::Unknown))));
                self.stage = if with_digit && refused {
                    Stage::MultiPidPlain
                } else {
                    self.after_multi()
                };
            }
            Stage::Repeat1 => {
                essential(reply)?;
                self.stage = Stage::Repeat2;
            }
            Stage::Repeat2 => {
                if let Ok(Ok(r)) = reply.map(|t| self.parse(t)) {
                    self.session.caps.repeat = r
                        .messages
                        .first()
                        .is_some_and(|m| m.data.starts_with(&[0x41, 0x00]));
                }
                self.stage = Stage::Done;
            }
            Stage::Done => {}
        }
        Ok(())
    }
}
