//! The blocking ELM327 driver: commands, init, requests, re-init after an adapter reset.

use std::collections::BTreeMap;
use std::io::{ErrorKind, Read, Write};
use std::vec::Vec;

use obd_wire::Duration;

use obd_service::EcuId;

pub use super::replies::answers;
use super::replies::{answers_some, shows_response_pending};
use super::transport::ecu_id;
use super::{Clock, RealClock};
use crate::host::exchange::{Exchange, ExchangeError, Progress, same_command};
use crate::host::init::{Attempt, Config, Init, InitError, Reply, Step};
use crate::host::request::{RequestError, command_for};
use crate::host::session::Session;
use crate::reply::values::find_identity;
use crate::reply::{
    AdapterError, Interim, Line, Message, ReplyError, Response, classify, fits_command, interim,
    lines, parse_response,
};

/// Why a driver call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriverError {
    /// The link reported an I/O error.
    Io(ErrorKind),
    /// The link is closed (end of file: TCP peer gone, pseudo-terminal closed).
    Disconnected,
    /// No prompt in time, or a reply too long.
    Exchange(ExchangeError),
    /// Init failed.
    Init(InitError),
    /// The reply was an error message or could not be read.
    Reply(ReplyError),
    /// The request cannot be sent.
    Request(RequestError),
}

impl core::fmt::Display for DriverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DriverError::Io(k) => write!(f, "I/O error on the adapter link: {k}"),
            DriverError::Disconnected => f.write_str("the adapter link closed"),
            DriverError::Exchange(e) => write!(f, "{e}"),
            DriverError::Init(e) => write!(f, "{e}"),
            DriverError::Reply(e) => write!(f, "{e}"),
            DriverError::Request(RequestError::BadLength) => {
                f.write_str("the request is empty or longer than 7 bytes")
            }
        }
    }
}

impl std::error::Error for DriverError {}

/// Where init reports what it is trying (one line each, e.g. for stderr).
pub struct ProgressSink(pub std::boxed::Box<dyn FnMut(&str) + Send>);

impl core::fmt::Debug for ProgressSink {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("ProgressSink")
    }
}

/// Counters for benchmarks and diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Command lines written.
    pub commands: u64,
    /// Bytes written.
    pub bytes_written: u64,
    /// Bytes read.
    pub bytes_read: u64,
    /// Re-inits after an adapter reset.
    pub reinits: u32,
    /// Drains after a timeout or an out-of-step reply.
    pub resyncs: u32,
    /// Messages dropped because they answered an earlier request.
    pub stale_messages: u32,
    /// Requests repeated for an ECU that answered "busy" or "response pending".
    pub interim_rounds: u32,
    /// Replies dropped because they were not the command's (the empty reply of a stray
    /// prompt, a reply to an earlier command or for another PID), the next prompt then
    /// waited for within the same deadline.
    pub foreign_replies: u32,
}

/// How long the link must be quiet for a drain to end, and the most a drain takes.
const QUIET: Duration = Duration::from_millis(50);
const DRAIN_MAX: Duration = Duration::from_secs(1);
const POLL_WAIT: Duration = Duration::from_millis(1);

/// An ELM327 adapter on a link.
#[derive(Debug)]
pub struct Elm327<L, C = RealClock> {
    pub(super) link: L,
    pub(super) clock: C,
    x: Exchange,
    pub(super) cfg: Config,
    session: Option<Session>,
    /// The last request line sent (what a bare CR repeats).
    pub(super) last_request: Option<Vec<u8>>,
    /// The ECU the adapter's headers are set to (`AT SH` / `AT CRA` / `AT FC`), if not the
    /// functional OBD set-up ([`super::physical`]).
    pub(super) physical: Option<obd_service::PhysicalTarget>,
    learned: BTreeMap<Vec<u8>, u8>,
    /// Who answers which service 01 request, from the supported-PID answers.
    responders: obd_service::Responders,
    stats: Stats,
    preferred: Option<(std::string::String, crate::Protocol)>,
    progress: Option<ProgressSink>,
    /// The service of the OBD request being exchanged (for "response pending" lines).
    awaiting: Option<u8>,
    /// The command line sent before the current one (its echo marks its late reply).
    previous: Vec<u8>,
    /// The command line being exchanged.
    current: Vec<u8>,
}

/// Requests whose responder count is remembered.
const MAX_LEARNED: usize = 256;
/// The most times a request is repeated for an ECU that answered "busy" or "response
/// pending" without its answer.
pub const MAX_INTERIM_ROUNDS: u32 = 3;
/// The pause before repeating a request an ECU answered "busy, repeat request" (P3min of
/// ISO 14230-2 is 55 ms; the ECU needs time to finish what kept it busy).
const BUSY_REPEAT_GAP: Duration = Duration::from_millis(100);
/// How much longer the host waits for the prompt in a round after "response pending":
/// P2*max (ISO 15765-4 Table 4).
const PENDING_WAIT: Duration = Duration::from_secs(5);
/// The ELM327's `AT ST` after reset (0x32 × 4 ms = 200 ms, data sheet "AT ST hh").
const DEFAULT_ST: u8 = 0x32;

fn reset_seen(reply: &[u8]) -> bool {
    lines(reply).any(|l| classify(l) == Line::Error(AdapterError::LvReset))
        || find_identity(reply).is_some()
}

impl<L: Read + Write> Elm327<L, RealClock> {
    /// A driver on `link` with real time.
    pub fn new(link: L, cfg: Config) -> Self {
        Self::with_clock(link, cfg, RealClock::default())
    }
}

impl<L: Read + Write, C: Clock> Elm327<L, C> {
    /// A driver on `link` with `clock`.
    pub fn with_clock(link: L, cfg: Config, clock: C) -> Self {
        Elm327 {
            link,
            clock,
            x: Exchange::new(),
            cfg,
            session: None,
            last_request: None,
            physical: None,
            learned: BTreeMap::new(),
            responders: obd_service::Responders::new(),
            stats: Stats::default(),
            preferred: None,
            progress: None,
            awaiting: None,
            previous: Vec::new(),
            current: Vec::new(),
        }
    }

    /// Try `protocol` first on the next inits when the adapter's identity line reads
    /// `identity` (the protocol this adapter found last time); the automatic search and
    /// the protocol-by-protocol fallback follow when it does not answer.
    pub fn prefer_protocol(&mut self, identity: &str, protocol: crate::Protocol) {
        self.preferred = Some((identity.into(), protocol));
    }

    /// Report what init is trying to `sink`, one line per step (resetting, the automatic
    /// search, each protocol of the fallback, connected).
    pub fn set_progress(&mut self, sink: ProgressSink) {
        self.progress = Some(sink);
    }

    /// The session, once initialised.
    pub fn session(&self) -> Option<&Session> {
        self.session.as_ref()
    }

    /// Counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Stop sending several PIDs per request (the fallback when an adapter refuses them).
    pub fn disable_multi_pid(&mut self) {
        if let Some(s) = self.session.as_mut() {
            s.caps.multi_pid = false;
        }
    }

    /// The link back.
    pub fn into_inner(self) -> L {
        self.link
    }

    /// The link.
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// Read and drop everything until the link is quiet for 50 ms (at most 1 s).
    pub fn drain(&mut self) -> Result<(), DriverError> {
        self.drain_until(false)
    }

    /// [`Self::drain`]; with `prompt`, the quiet only counts once a prompt came (the
    /// adapter's answer to the character that stopped it), still at most 1 s.
    fn drain_until(&mut self, prompt: bool) -> Result<(), DriverError> {
        let start = self.clock.now();
        let mut last = start;
        let mut prompted = !prompt;
        let mut buf = [0u8; 256];
        loop {
            let now = self.clock.now();
            if (prompted && now - last >= QUIET) || now - start >= DRAIN_MAX {
                self.x.mark_synced();
                return Ok(());
            }
            match self.link.read(&mut buf) {
                Ok(0) => return Err(DriverError::Disconnected),
                Ok(n) => {
                    self.stats.bytes_read += n as u64;
                    prompted |= buf[..n].contains(&crate::reply::PROMPT);
                    self.x.receive(&buf[..n]);
                    last = self.clock.now();
                }
                Err(e) if is_idle(e.kind()) => self.clock.wait(POLL_WAIT),
                Err(e) => return Err(DriverError::Io(e.kind())),
            }
        }
    }

    /// After a timeout the adapter may still be busy and answer late: stop it with one
    /// space (any character stops an ELM327 operation: `STOPPED`; an idle ELM327 ignores
    /// spaces) and drop everything until a prompt came and the link is quiet (at most 1 s:
    /// an adapter that says nothing is not waited for longer). A reply later still is
    /// recognised as not the next command's and dropped then ([`Self::exchange`]).
    fn resync(&mut self) -> Result<(), DriverError> {
        self.stats.resyncs += 1;
        self.link
            .write_all(b" ")
            .and_then(|_| self.link.flush())
            .map_err(|e| DriverError::Io(e.kind()))?;
        self.stats.bytes_written += 1;
        self.drain_until(true)
    }

    /// Send one command line (no CR; empty = bare CR) and read its reply up to the prompt.
    /// Returns the reply with the echo removed. After a timeout the next call drains first.
    pub fn command(&mut self, cmd: &[u8], timeout: Duration) -> Result<Vec<u8>, DriverError> {
        // The adapter's "last command" changes: a bare CR would no longer repeat a request.
        self.last_request = None;
        self.exchange(cmd, timeout, &|r| fits_command(cmd, r))
            .map(|(r, _)| r)
    }

    /// The supply voltage at the OBD connector (pin 16) by `AT RV` (ELM327 data sheet,
    /// "Reading the battery voltage"), in millivolts; `None` when no line of the reply is a
    /// voltage (a clone that answers `?`).
    pub fn read_voltage(&mut self, timeout: Duration) -> Result<Option<u32>, DriverError> {
        let reply = self.command(
            crate::at::AtCommand::ReadVoltage.encode().as_bytes(),
            timeout,
        )?;
        Ok(crate::reply::lines(&reply).find_map(crate::reply::values::parse_voltage))
    }

    /// Send `cmd` and read its reply up to the prompt, within `timeout`. A reply that is not
    /// the command's (`fits` says no: the empty reply of a stray prompt, a late reply to an
    /// earlier request; or it starts with the echo of the previous command) is dropped and
    /// the next prompt waited for, within the same deadline; when nothing more comes, the
    /// dropped reply is returned (the adapter is idle: it may have been the answer after
    /// all).
    fn exchange(
        &mut self,
        cmd: &[u8],
        timeout: Duration,
        fits: &dyn Fn(&[u8]) -> bool,
    ) -> Result<(Vec<u8>, bool), DriverError> {
        if self.x.desynced() {
            self.resync()?;
        }
        let out = self
            .x
            .start(cmd, self.clock.now(), timeout)
            .map_err(DriverError::Exchange)?;
        self.previous = core::mem::replace(&mut self.current, cmd.to_vec());
        self.link
            .write_all(&out)
            .and_then(|_| self.link.flush())
            .map_err(|e| DriverError::Io(e.kind()))?;
        self.stats.commands += 1;
        self.stats.bytes_written += out.len() as u64;
        let mut buf = [0u8; 512];
        let mut scanned = 0;
        let mut dropped: Option<(Vec<u8>, bool)> = None;
        loop {
            if let Progress::Failed(e) = self.x.poll(self.clock.now()) {
                if let Some(d) = dropped.take().filter(|_| self.x.received() == 0) {
                    // Nothing after the dropped reply: the adapter is idle, in step.
                    self.x.mark_synced();
                    return Ok(d);
                }
                return Err(DriverError::Exchange(e));
            }
            match self.link.read(&mut buf) {
                Ok(0) => return Err(DriverError::Disconnected),
                Ok(n) => {
                    self.stats.bytes_read += n as u64;
                    let mut p = self.x.receive(&buf[..n]);
                    while p == Progress::Done {
                        let reply = self.x.reply();
                        if fits(reply) && !self.echoes_previous(reply) {
                            return Ok((reply.to_vec(), self.x.echo_seen()));
                        }
                        self.stats.foreign_replies += 1;
                        dropped = Some((reply.to_vec(), self.x.echo_seen()));
                        scanned = 0;
                        p = self.x.read_on();
                    }
                    if let Progress::Failed(e) = p {
                        return Err(DriverError::Exchange(e));
                    }
                    if let Some(sid) = self.awaiting {
                        let text = self.x.reply();
                        if let Some(end) = text.iter().rposition(|b| *b == b'\r') {
                            if shows_response_pending(&text[scanned.min(end)..end], sid) {
                                // The adapter holds the reply for P2*max from that frame.
                                self.x
                                    .extend_deadline(self.clock.now() + PENDING_WAIT + timeout);
                            }
                            scanned = end;
                        }
                    }
                }
                Err(e) if is_idle(e.kind()) => self.clock.wait(POLL_WAIT),
                Err(e) => return Err(DriverError::Io(e.kind())),
            }
        }
    }

    /// True when `reply` (no echo of the current command found in it) starts with the echo
    /// of the previous, different command: that command's late reply (echo on, `AT E1` or a
    /// clone that echoes anyway).
    fn echoes_previous(&self, reply: &[u8]) -> bool {
        if self.x.echo_seen() || self.previous.is_empty() || self.previous == self.current {
            return false;
        }
        lines(reply)
            .next()
            .is_some_and(|first| same_command(first, &self.previous))
    }

    /// Reads for up to `limit` or until `done(bytes so far)`; returns what came.
    fn read_until(
        &mut self,
        limit: Duration,
        mut done: impl FnMut(&[u8]) -> bool,
    ) -> Result<Vec<u8>, DriverError> {
        let end = self.clock.now() + limit;
        let mut got = Vec::new();
        let mut buf = [0u8; 128];
        while self.clock.now() < end && !done(&got) {
            match self.link.read(&mut buf) {
                Ok(0) => return Err(DriverError::Disconnected),
                Ok(n) => {
                    self.stats.bytes_read += n as u64;
                    got.extend_from_slice(&buf[..n]);
                }
                Err(e) if is_idle(e.kind()) => self.clock.wait(POLL_WAIT),
                Err(e) => return Err(DriverError::Io(e.kind())),
            }
        }
        Ok(got)
    }

    fn write_raw(&mut self, bytes: &[u8]) -> Result<(), DriverError> {
        self.link
            .write_all(bytes)
            .and_then(|_| self.link.flush())
            .map_err(|e| DriverError::Io(e.kind()))?;
        self.stats.bytes_written += bytes.len() as u64;
        Ok(())
    }

    /// Tries the host link at 4 MHz / `divisor` with the `AT BRD` handshake (ELM327 data
    /// sheet, "Using Higher RS232 Baud Rates"): `OK` at the old rate, then `switch(link,
    /// rate)` sets the host's port to `rate` (the standard rate nearest 4 MHz / divisor:
    /// the caller's choice), the ID string must arrive at the new rate, a CR answers it
    /// and `OK` confirms. `Ok(Some(rate))` when the new rate holds; `Ok(None)` when the
    /// adapter does not know the command (`?`, an old or cloned ELM327) or the handshake
    /// failed, the port then set back to `current` (the adapter falls back by itself after
    /// its `AT BRT` window). `timeout` bounds each step (the adapter's `BRT` wait is 75 ms by
    /// default).
    pub fn try_baud_divisor(
        &mut self,
        divisor: u8,
        rate: u32,
        current: u32,
        timeout: Duration,
        mut switch: impl FnMut(&mut L, u32) -> std::io::Result<()>,
    ) -> Result<Option<u32>, DriverError> {
        if self.x.desynced() {
            self.resync()?;
        }
        self.last_request = None;
        self.stats.commands += 1;
        let cmd = std::format!("ATBRD{divisor:02X}\r");
        self.write_raw(cmd.as_bytes())?;
        // `OK` + CR (no prompt), or `?` and the prompt.
        let first = self.read_until(timeout, |b| {
            b.contains(&b'>') || b.windows(3).any(|w| w == b"OK\r")
        })?;
        if !first.windows(3).any(|w| w == b"OK\r") {
            self.x.mark_synced();
            return Ok(None);
        }
        switch(&mut self.link, rate).map_err(|e| DriverError::Io(e.kind()))?;
        // The adapter waits its BRT time, then sends the ID string at the new rate.
        let id = self.read_until(timeout + timeout, |b| {
            find_identity(b).is_some() && (b.ends_with(b"\r") || b.ends_with(b"\n"))
        })?;
        if find_identity(&id).is_some() {
            self.write_raw(b"\r")?;
            let ok = self.read_until(timeout + timeout, |b| b.contains(&b'>'))?;
            if lines(&ok).any(|l| classify(l) == Line::Ok) {
                self.x.mark_synced();
                return Ok(Some(rate));
            }
        }
        // Not understood at the new rate: back to the old one, where the adapter returns
        // after its window and prints a prompt.
        switch(&mut self.link, current).map_err(|e| DriverError::Io(e.kind()))?;
        self.drain()?;
        Ok(None)
    }

    /// Reset and initialise the adapter, detect the protocol and the speed-ups.
    pub fn init(&mut self) -> Result<&Session, DriverError> {
        self.physical = None;
        self.session = None;
        self.last_request = None;
        self.learned.clear();
        self.responders.clear();
        let mut init = Init::new(self.cfg);
        if let Some((id, p)) = &self.preferred {
            init.prefer(id, *p);
        }
        let mut step = init.step(None, self.clock.now());
        let mut shown: Option<Attempt> = None;
        loop {
            let now_trying = init.attempt();
            if shown != Some(now_trying) && !matches!(step, Step::Done(_)) {
                shown = Some(now_trying);
                if let Some(p) = self.progress.as_mut() {
                    (p.0)(&std::format!("{now_trying}"));
                }
            }
            match step {
                Step::Done(Ok(s)) => {
                    self.session = Some(s);
                    return self
                        .session
                        .as_ref()
                        .ok_or(DriverError::Init(InitError::NoAdapter));
                }
                Step::Done(Err(e)) => return Err(DriverError::Init(e)),
                Step::Send {
                    command,
                    timeout,
                    resync,
                } => {
                    if resync {
                        self.resync()?;
                    }
                    let r = match self.exchange(&command, timeout, &|r| fits_command(&command, r)) {
                        Ok(r) => Ok(r),
                        Err(DriverError::Exchange(e)) => Err(e),
                        Err(e) => return Err(e),
                    };
                    let now = self.clock.now();
                    step = match &r {
                        Ok((text, echoed)) => init.step(
                            Some(Ok(Reply {
                                text,
                                echoed: *echoed,
                            })),
                            now,
                        ),
                        Err(e) => init.step(Some(Err(*e)), now),
                    };
                }
            }
        }
    }

    fn reinit(&mut self) -> Result<(), DriverError> {
        self.stats.reinits += 1;
        self.drain()?;
        self.init().map(|_| ())
    }

    /// Send one OBD request (up to 7 bytes) and assemble its reply. Initialises first if
    /// needed; after an adapter reset (`LV RESET`, a banner mid-session) re-initialises and
    /// retries once; a speed-up the adapter refuses is switched off and the request retried.
    ///
    /// An ECU whose last message is an interim negative response (ISO 14229-1 NRC 0x78
    /// "response pending" with its answer missing, NRC 0x21 "busy, repeat request") is
    /// asked again, at most [`MAX_INTERIM_ROUNDS`] times, without the response-count
    /// digit; after a "response pending" the adapter's timer is held at its longest
    /// (`AT AT0`, `AT ST FF`) for that round, so an adapter that does not wait P2* by itself
    /// still sees the answer. The answers of the other ECUs are kept from the first round.
    /// An ECU still busy or pending after the last round is returned with that negative
    /// response.
    pub fn request(&mut self, req: &[u8]) -> Result<Response, DriverError> {
        let sid = req.first().copied().unwrap_or(0);
        let mut kept = Response::default();
        let mut slow = false;
        let mut round = 0;
        loop {
            let r = if slow {
                self.request_holding_the_timer(req)
            } else {
                self.request_once(req, round > 0)
            };
            let r = match r {
                Ok(r) => r,
                // The ECUs that answered before are not lost with the one that did not.
                Err(_) if !kept.messages.is_empty() => break,
                Err(e) => return Err(e),
            };
            let mut unfinished: Vec<(Message, Interim)> = Vec::new();
            // An ECU is known by its source address (a K-line header's format byte changes
            // with the message length).
            let answered_before: Vec<EcuId> =
                kept.messages.iter().map(|m| ecu_id(m.source)).collect();
            let finished: Vec<EcuId> = r
                .messages
                .iter()
                .filter(|m| interim(sid, &m.data).is_none())
                .map(|m| ecu_id(m.source))
                .collect();
            for m in r.messages {
                let ecu = ecu_id(m.source);
                if answered_before.contains(&ecu) {
                    continue;
                }
                match interim(sid, &m.data) {
                    // The same ECU's same answer twice (a late answer to the round before):
                    // once. Without headers two ECUs may well answer the same bytes.
                    None if ecu != EcuId::Unknown
                        && kept
                            .messages
                            .iter()
                            .any(|k| ecu_id(k.source) == ecu && k.data == m.data) => {}
                    None => {
                        let _ = kept.messages.push(m);
                    }
                    Some(_) if finished.contains(&ecu) => {}
                    Some(i) => {
                        unfinished.retain(|(u, _)| ecu_id(u.source) != ecu);
                        unfinished.push((m, i));
                    }
                }
            }
            if unfinished.is_empty() {
                break;
            }
            if round == MAX_INTERIM_ROUNDS {
                for (m, _) in unfinished {
                    let _ = kept.messages.push(m);
                }
                break;
            }
            round += 1;
            self.stats.interim_rounds += 1;
            slow = unfinished.iter().any(|(_, i)| *i == Interim::Pending);
            if !slow {
                self.clock.wait(BUSY_REPEAT_GAP);
            }
        }
        self.learn_responders(req, &kept);
        Ok(kept)
    }

    /// How many ECUs answered `req` (service 01): the next count digit waits for exactly
    /// them, and the supported-PID answers tell who answers which PID.
    fn learn_responders(&mut self, req: &[u8], r: &Response) {
        if req.first() != Some(&0x01) || r.messages.is_empty() {
            return;
        }
        if self.learned.len() < MAX_LEARNED || self.learned.contains_key(req) {
            // A PID only the engine ECU has returns at once.
            self.learned
                .insert(req.to_vec(), r.messages.len().min(15) as u8);
        }
        let seen: Vec<obd_service::EcuReply> = r
            .messages
            .iter()
            .map(|m| obd_service::EcuReply {
                ecu: ecu_id(m.source),
                data: m.data.to_vec(),
            })
            .collect();
        self.responders.observe(req, &seen);
    }

    /// One round of [`Self::request`] after a "response pending" whose answer the adapter
    /// did not wait for: adaptive timing off and `AT ST FF` (1020 ms per silence, the
    /// longest the ELM327 has) for this request only, restored afterwards.
    fn request_holding_the_timer(&mut self, req: &[u8]) -> Result<Response, DriverError> {
        let caps = self
            .session
            .as_ref()
            .map(|s| s.caps)
            .ok_or(DriverError::Init(InitError::NoAdapter))?;
        let t = self.cfg.command_timeout;
        let accepted = |r: Result<Vec<u8>, DriverError>| {
            r.is_ok_and(|r| lines(&r).any(|l| classify(l) == Line::Ok))
        };
        let adaptive_off = caps.adaptive != 0 && accepted(self.command(b"ATAT0", t));
        let longest = accepted(self.command(b"ATSTFF", t));
        let saved = self.cfg.command_timeout;
        self.cfg.command_timeout = saved + PENDING_WAIT;
        let r = self.request_once(req, true);
        self.cfg.command_timeout = saved;
        if longest {
            let st = caps.timeout.unwrap_or(DEFAULT_ST);
            self.command(std::format!("ATST{st:02X}").as_bytes(), t)?;
        }
        if adaptive_off {
            self.command(std::format!("ATAT{}", caps.adaptive).as_bytes(), t)?;
        }
        r
    }

    /// One request line and its assembled reply; `plain`: without the response-count digit
    /// or the bare-CR repeat (a repeated request must wait for every ECU).
    fn request_once(&mut self, req: &[u8], plain: bool) -> Result<Response, DriverError> {
        if self.session.is_none() {
            self.init()?;
        }
        let mut retried = false;
        loop {
            let mut session = self
                .session
                .clone()
                .ok_or(DriverError::Init(InitError::NoAdapter))?;
            if plain {
                session.caps.count_suffix = false;
                session.caps.repeat = false;
            }
            let session = &session;
            // The response count: the ECUs whose supported-PID answers name a PID of the
            // request, else how many answered it last time.
            let learned = self
                .responders
                .expected_count(req)
                .map(|n| n.min(15) as u8)
                .or_else(|| self.learned.get(req).copied());
            let line = command_for(session, req, None, learned).map_err(DriverError::Request)?;
            let cmd = command_for(session, req, self.last_request.as_deref(), learned)
                .map_err(DriverError::Request)?;
            let fmt = session.reply_format();
            let used_repeat = cmd.is_empty();
            let used_suffix = crate::host::request::expected_count(session, req, learned).is_some();
            self.awaiting = req.first().copied();
            let fits = |r: &[u8]| fits_command(&cmd, r) && answers_some(req, r, &fmt);
            let reply = self.exchange(&cmd, self.cfg.command_timeout, &fits);
            self.awaiting = None;
            let reply = match reply {
                Ok((r, _)) => r,
                Err(e) => {
                    self.last_request = None;
                    return Err(e);
                }
            };
            if reset_seen(&reply) {
                if retried {
                    return Err(DriverError::Reply(ReplyError::Adapter(
                        AdapterError::LvReset,
                    )));
                }
                retried = true;
                self.reinit()?;
                continue;
            }
            match parse_response(&reply, &fmt) {
                Ok(mut r) => {
                    let before = r.messages.len();
                    r.messages.retain(|m| answers(req, &m.data));
                    self.stats.stale_messages += (before - r.messages.len()) as u32;
                    if r.messages.is_empty() {
                        // Only a late answer to an earlier request came (a slow ECU): ask
                        // again once; then it is gone.
                        self.last_request = None;
                        if retried {
                            return Err(DriverError::Reply(ReplyError::Adapter(
                                AdapterError::NoData,
                            )));
                        }
                        retried = true;
                        continue;
                    }
                    self.last_request = Some(line.to_vec());
                    return Ok(r);
                }
                Err(ReplyError::Adapter(AdapterError::Unknown))
                    if !retried && (used_repeat || used_suffix) =>
                {
                    // Fallback: the adapter refused a speed-up; stop using it.
                    if let Some(s) = self.session.as_mut() {
                        if used_repeat {
                            s.caps.repeat = false;
                        } else if req.len() > 2 && s.caps.count_suffix_multi {
                            // Refused after several PIDs only: keep it for single PIDs.
                            s.caps.count_suffix_multi = false;
                        } else {
                            s.caps.count_suffix = false;
                        }
                    }
                    self.last_request = None;
                    retried = true;
                }
                Err(e) => {
                    self.last_request = None;
                    return Err(DriverError::Reply(e));
                }
            }
        }
    }
}

/// An I/O error that only says the link had nothing for now (a read timeout, a
/// non-blocking socket with no data, a signal): read again.
pub fn is_idle(kind: ErrorKind) -> bool {
    matches!(
        kind,
        ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
    )
}
