//! The ELM327 command interpreter: line buffer, AT commands, OBD requests with protocol
//! search, reply formatting, timeouts (ELM327 data sheet, "Communicating with the ELM327",
//! "AT commands", "OBD commands", "Setting timeouts", "Multiline responses").

use heapless::Vec;
use obd_wire::{CanFrame, CanId, Duration, Instant};

use super::bus::{BusFault, InitStart, ObdBus, RxFrame, TxFrame, TxStatus};
use super::output::Output;
use super::settings::Settings;
use crate::at::{AtCommand, HeaderBytes};
use crate::hex::{digit_value, nibble};
use crate::protocol::{Family, Protocol, SEARCH_ORDER};
use crate::reply::assemble::{j1850_crc, sum_check};
use crate::reply::status::AdapterError;
use crate::tap::{TAP_IDENTITY, TapCommand, TapSource, write_cylinder, write_edge, write_verdict};

mod at;
mod baud;
mod can_format;
pub mod j1939;
mod request;

/// Whether this build's interpreter speaks protocol A (SAE J1939; cargo feature `j1939`).
/// Without it `AT SP A`, `AT TP A`, `AT DM1` and `AT MP` answer `?`, and the protocol-A
/// paths below are never taken (the compiler drops them).
pub const J1939: bool = cfg!(feature = "j1939");

/// The version line `AT Z`, `AT WS` and `AT I` print: the string apps look for.
pub const IDENTITY: &str = "ELM327 v1.5";
/// The device description `AT @1` prints.
pub const DESCRIPTION: &str = "OBDKIT MISFIRE TAP";
/// The longest command line kept (spaces are not stored, as on the ELM327); longer → `?`.
pub const MAX_LINE: usize = 64;
/// Streams stop with `BUFFER FULL` when less output space than this is left.
const STREAM_RESERVE: usize = 64;
/// How often a tap stream wants to be polled.
const STREAM_PERIOD: Duration = Duration::from_millis(5);
/// Multi-frame messages tracked at once for the response count.
const MAX_OPEN: usize = 8;
/// The interpreter's own bound on a bus initialisation it waits for
/// ([`Interpreter::on_bus_init`]): the ISO 9141-2 §5.3.1 5-baud init (W5 0.3 s, 2 s of
/// address, W1..W4 under 0.4 s) is under 3 s, the ISO 14230-2 fast init under 0.5 s; a bus
/// that has not answered by then failed (`BUS INIT: ...ERROR`).
pub const INIT_TIMEOUT: Duration = Duration::from_secs(5);
/// `BUS INIT: ...` prints its three dots one at a time while the bus initialises, this far
/// apart (the last one at the latest when the result comes).
pub const INIT_DOT_PERIOD: Duration = Duration::from_millis(800);
/// The interpreter's own bound on a request the bus holds ([`TxStatus::Queued`]) before it
/// reports it on the line ([`Interpreter::on_request_sent`]): a K-line bus waits for P3
/// (55 ms, ISO 14230-4 §6) and for a keep-alive exchange in progress (its request bytes,
/// P2 50 ms per answering ECU, the P2 silence), well under a second. A request still held
/// then is `NO DATA`.
pub const QUEUE_TIMEOUT: Duration = Duration::from_secs(1);

/// How long an ECU that answered "response pending" (`7F sid 78`) may take for its answer:
/// P2*max of ISO 14230-2 §7.2 / SAE J1979 (5 s).
pub const RESPONSE_PENDING_TIMEOUT: Duration = Duration::from_secs(5);
/// The host link's rate at power-on and after `AT Z` (ELM327 data sheet: 38400 baud with
/// pin 6 high; `AT PP 0C` is not implemented).
pub const DEFAULT_BAUD: u32 = 38_400;
/// `AT BRD hh` sets the host link to this clock divided by hh (data sheet: "4000 divided by
/// the divisor" kbps).
pub const BRD_CLOCK: u32 = 4_000_000;
/// Dots of `BUS INIT: ...`.
const INIT_DOTS: u8 = 3;

/// A bus initialisation the interpreter waits for.
#[derive(Debug, Clone, Copy)]
struct InitWait {
    /// Give up at this time.
    deadline: Instant,
    /// Print the next dot at this time.
    next_dot: Instant,
    /// Dots printed so far (only when not searching).
    dots: u8,
}

#[derive(Debug)]
struct Request {
    data: Vec<u8, 8>,
    expected: Option<u8>,
    candidates: Vec<Protocol, 12>,
    searching: bool,
    protocol: Protocol,
    sent_at: Instant,
    deadline: Instant,
    messages: u8,
    frames: u16,
    open: Vec<(u32, i16), MAX_OPEN>,
    /// Waiting for [`Interpreter::on_bus_init`] on `protocol`.
    init: Option<InitWait>,
    /// The bus holds the request ([`TxStatus::Queued`]): the response timeout has not
    /// started; `deadline` is the [`QUEUE_TIMEOUT`] bound.
    queued: bool,
    /// Senders whose last frame was "response pending" (`7F sid 78`).
    waiting: Vec<u32, MAX_OPEN>,
    /// P2*max after the last "response pending" frame.
    pending_until: Instant,
    /// The latency learned before this request: adaptive timing shortens the wait only
    /// with what earlier requests measured, so the first request after a reset waits
    /// `AT ST` for every ECU.
    learned_latency: Option<Duration>,
    /// Protocol A: the PGN requested and its transport ([`j1939::Watch`]).
    watch: Option<j1939::Watch>,
}

/// Where an `AT BRD` handshake is (data sheet, "Using Higher RS232 Baud Rates").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BaudStage {
    /// `OK` sent at the old rate; the switch waits for it to go out.
    Switching,
    /// Switched: the host gets the `BRT` time to switch too (`until`).
    Settling,
    /// The ID string went out at the new rate: a CR must come by `until`.
    AwaitCr,
}

#[derive(Debug, Clone, Copy)]
struct BaudTry {
    stage: BaudStage,
    /// The rate to go back to when the host does not answer.
    old: u32,
    until: Instant,
}

// The core allocates nothing (it runs on the dongle's microcontroller): the request's
// fixed-size state lives inline in the one `Mode` the interpreter holds.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum Mode {
    Idle,
    Baud(BaudTry),
    Request(Request),
    Monitor,
    /// `AT MP` / `AT DM1`: one PGN, `Some(n)` more whole messages before the prompt.
    J1939Monitor(j1939::Watch, Option<u8>),
    TapTeeth(Instant),
    TapMonitor(Instant),
}

/// The dongle's ELM327 interpreter: feed it serial bytes ([`receive`](Self::receive)), bus
/// frames ([`on_frame`](Self::on_frame)) and the time ([`poll`](Self::poll) at
/// [`poll_at`](Self::poll_at)); take its serial output with [`read_output`](Self::read_output).
#[derive(Debug)]
pub struct Interpreter {
    settings: Settings,
    out: Output,
    line: Vec<u8, MAX_LINE>,
    line_overflow: bool,
    last: Vec<u8, MAX_LINE>,
    mode: Mode,
    active: Option<Protocol>,
    latency: Option<Duration>,
    low_power: bool,
    /// The host link's rate now.
    baud: u32,
    /// A rate change placed in the output: after this many more output bytes, the caller
    /// switches its UART to the rate.
    switch: Option<(u32, usize)>,
}

impl Default for Interpreter {
    fn default() -> Self {
        Self::new()
    }
}

fn fault_error(f: BusFault) -> AdapterError {
    match f {
        BusFault::Unsupported => AdapterError::UnableToConnect,
        BusFault::InitFailed => AdapterError::BusInitError,
        BusFault::CanError => AdapterError::CanError,
        BusFault::Busy => AdapterError::BusBusy,
        BusFault::Wiring => AdapterError::BusError,
        BusFault::Feedback => AdapterError::FbError,
    }
}

impl Interpreter {
    /// An interpreter with the power-on settings; nothing printed yet.
    pub fn new() -> Self {
        Interpreter {
            settings: Settings::default(),
            out: Output::default(),
            line: Vec::new(),
            line_overflow: false,
            last: Vec::new(),
            mode: Mode::Idle,
            active: None,
            latency: None,
            low_power: false,
            baud: DEFAULT_BAUD,
            switch: None,
        }
    }

    /// Print the power-on banner (`\r\rELM327 v1.5\r\r>`), as the chip does at reset.
    pub fn power_on(&mut self) {
        self.out.eol();
        self.out.eol();
        self.out.line(IDENTITY.as_bytes());
        self.out.prompt();
    }

    /// A supply brown-out reset (the firmware's low-voltage detector fired): print
    /// `LV RESET`, lose every setting and print the banner, as the ELM327 does.
    pub fn brown_out(&mut self, env: &mut impl ObdBus) {
        self.mode = Mode::Idle;
        self.line.clear();
        self.out.line(AdapterError::LvReset.text().as_bytes());
        self.reset(env, true);
    }

    /// The current settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The protocol found by the last search or set and answered, if any.
    pub fn active_protocol(&self) -> Option<Protocol> {
        self.active
    }

    /// True (once) after `AT LP`: the caller may enter its low-power mode.
    pub fn take_low_power_request(&mut self) -> bool {
        core::mem::take(&mut self.low_power)
    }

    /// True when output waits to be sent (before a pending rate change: that output only).
    pub fn has_output(&self) -> bool {
        match self.switch {
            Some((_, left)) => left > 0,
            None => !self.out.is_empty(),
        }
    }

    /// Move output bytes into `buf`; returns how many. Stops at a host link rate change
    /// ([`take_baud_change`](Self::take_baud_change)) until the caller has made it.
    pub fn read_output(&mut self, buf: &mut [u8]) -> usize {
        match &mut self.switch {
            Some((_, left)) => {
                let m = (*left).min(buf.len());
                let n = self.out.drain_into(&mut buf[..m]);
                *left -= n;
                n
            }
            None => self.out.drain_into(buf),
        }
    }

    /// True while no request, monitor or stream is running.
    pub fn is_idle(&self) -> bool {
        matches!(self.mode, Mode::Idle)
    }

    /// When [`poll`](Self::poll) must be called next (a response timeout or a stream tick).
    pub fn poll_at(&self) -> Option<Instant> {
        match &self.mode {
            Mode::Request(Request {
                init: Some(w),
                searching,
                ..
            }) => Some(if *searching || w.dots >= INIT_DOTS {
                w.deadline
            } else {
                w.deadline.min(w.next_dot)
            }),
            Mode::Request(r) => Some(r.deadline),
            Mode::TapTeeth(t) | Mode::TapMonitor(t) => Some(*t),
            Mode::Baud(t) if t.stage != BaudStage::Switching => Some(t.until),
            Mode::Idle | Mode::Monitor | Mode::J1939Monitor(..) | Mode::Baud(_) => None,
        }
    }

    /// Bytes received on the serial link.
    pub fn receive<E: ObdBus + TapSource>(&mut self, input: &[u8], now: Instant, env: &mut E) {
        for &b in input {
            if let Mode::Baud(t) = self.mode {
                // The handshake only listens for the host's CR at the new rate.
                if t.stage == BaudStage::AwaitCr && b == b'\r' {
                    self.out.line(b"OK");
                    self.finish();
                }
                continue;
            }
            if !self.is_idle() {
                // Any character stops a running operation (data sheet: "STOPPED"), a bus
                // initialisation included (the bus abandons it).
                if let Mode::Request(r) = &self.mode {
                    if let Some(w) = r.init {
                        env.close();
                        if !r.searching {
                            self.print_dots(w.dots);
                        }
                    }
                    self.out.line(AdapterError::Stopped.text().as_bytes());
                }
                self.mode = Mode::Idle;
                self.out.prompt();
                continue;
            }
            if self.settings.echo {
                self.out.raw(&[b]);
            }
            match b {
                b'\r' => self.execute(now, env),
                b' ' | b'\n' | 0 => {}
                _ => {
                    if self.line.push(b.to_ascii_uppercase()).is_err() {
                        self.line_overflow = true;
                    }
                }
            }
        }
    }

    fn sync_output_format(&mut self) {
        self.out.linefeeds = self.settings.linefeeds;
        self.out.spaces = self.settings.spaces;
    }

    fn finish(&mut self) {
        self.mode = Mode::Idle;
        self.out.prompt();
    }

    fn error(&mut self, e: AdapterError) {
        self.out.line(e.text().as_bytes());
        self.finish();
    }

    fn execute<E: ObdBus + TapSource>(&mut self, now: Instant, env: &mut E) {
        let overflow = core::mem::take(&mut self.line_overflow);
        let mut line = core::mem::take(&mut self.line);
        if overflow {
            return self.error(AdapterError::Unknown);
        }
        if line.is_empty() {
            // A bare CR repeats the last command (data sheet, "OBD commands").
            if self.last.is_empty() {
                return self.finish();
            }
            line = self.last.clone();
        } else {
            self.last = line.clone();
        }
        if line.starts_with(b"AT") {
            match AtCommand::parse(&line) {
                Ok(cmd) => self.at_command(cmd, now, env),
                Err(_) => self.error(AdapterError::Unknown),
            }
        } else if let Some(tap) = TapCommand::parse(&line) {
            match tap {
                Ok(cmd) => self.tap_command(cmd, now, env),
                Err(()) => self.error(AdapterError::Unknown),
            }
        } else {
            self.obd_request(&line, now, env);
        }
    }

    /// Time passed: a response timeout or a stream tick.
    pub fn poll<E: ObdBus + TapSource>(&mut self, now: Instant, env: &mut E) {
        match &mut self.mode {
            Mode::Request(r) if r.init.is_some() => {
                let Some(w) = r.init.as_mut() else { return };
                if now >= w.deadline {
                    // The bus never reported: the initialisation failed; the bus abandons it.
                    let dots = w.dots;
                    let searching = r.searching;
                    r.init = None;
                    env.close();
                    if !searching {
                        self.print_dots(dots);
                    }
                    return self.after_init(Err(BusFault::InitFailed), searching, now, env);
                }
                if !r.searching && w.dots < INIT_DOTS && now >= w.next_dot {
                    w.dots += 1;
                    w.next_dot = now + INIT_DOT_PERIOD;
                    self.out.raw(b".");
                }
            }
            Mode::Request(r) if now >= r.deadline => {
                if r.frames > 0 {
                    self.finish();
                } else if r.searching && !r.candidates.is_empty() {
                    self.try_next(now, env);
                } else if r.searching {
                    self.error(AdapterError::UnableToConnect);
                } else {
                    self.error(AdapterError::NoData);
                }
            }
            Mode::TapTeeth(next) if now >= *next => {
                *next = now + STREAM_PERIOD;
                // The host has not taken what the last tick left in a full buffer: it does
                // not keep up, the stream stops. (Edges that did not fit wait in the source,
                // whose own bounded backlog counts what it has to drop.)
                if self.out.free() < STREAM_RESERVE {
                    return self.error(AdapterError::BufferFull);
                }
                while self.out.free() >= STREAM_RESERVE {
                    let Some(e) = env.next_edge() else { return };
                    write_edge(&mut self.out, &e);
                    self.out.eol();
                }
            }
            Mode::Baud(t) if t.stage != BaudStage::Switching && now >= t.until => {
                let t = *t;
                if t.stage == BaudStage::Settling {
                    // The ID string at the new rate; the host answers with a CR if it read it.
                    self.out.line(IDENTITY.as_bytes());
                    self.mode = Mode::Baud(BaudTry {
                        stage: BaudStage::AwaitCr,
                        until: now + self.settings.baud_timeout(),
                        ..t
                    });
                } else {
                    // No CR in the window: back to the old rate, the prompt there.
                    self.schedule_switch(t.old);
                    self.finish();
                }
            }
            Mode::TapMonitor(next) if now >= *next => {
                *next = now + STREAM_PERIOD;
                while self.out.free() >= STREAM_RESERVE {
                    let Some(c) = env.next_cylinder() else { return };
                    write_cylinder(&mut self.out, &c);
                    self.out.eol();
                }
                self.error(AdapterError::BufferFull);
            }
            _ => {}
        }
    }
}
