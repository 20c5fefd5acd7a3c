//! The ECU side of the K-line data link, for the simulated vehicle: recognises the 5-baud
//! address (ISO 9141-2 §5.2.2) and answers sync, key bytes and inverted address with its W
//! timing; recognises the fast-init wake-up and answers StartCommunication
//! (ISO 14230-2 §5.2.4.2); frames answers to requests after P2 with P1 inter-byte spacing
//! (ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3); drops the session after P3 max.

use crate::action::{LineAction, LineLevel};
use crate::assembler::{Assembled, FrameAssembler};
use crate::five_baud::{FiveBaudDecoder, FiveBaudError};
use crate::frame::{
    Frame, FrameError, Header, ISO9141_REQUEST_PRIORITY, ISO9141_REQUEST_TARGET, KwpAddressing,
    MAX_DATA, MAX_FRAME, OBD_FUNCTIONAL_ADDRESS, TESTER_ADDRESS, decode,
};
use crate::protocol::Protocol;
use crate::tester::{NEGATIVE_RESPONSE, START_COMMUNICATION, START_COMMUNICATION_OK};
use crate::timing::{BYTE_TIME, EcuTiming, P3_MAX, T_INIL, T_INIL_TOLERANCE, W4_MAX};
use crate::tx::{Echo, Transmitter};
use obd_wire::{Duration, Instant};

const TICK: Duration = Duration::from_micros(1);
const QUEUE: usize = 4;

/// What one simulated ECU is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EcuConfig {
    /// The protocol (and so the initialisation) it answers.
    pub protocol: Protocol,
    /// Key bytes 1 and 2 (`08 08` / `94 94` for ISO 9141-2, `xx 8F` for ISO 14230-4).
    pub key_bytes: [u8; 2],
    /// Its source address in response headers (e.g. `0x10` engine, `0x18` transmission).
    pub address: u8,
    /// Whether it is the one that answers the 5-baud initialisation (ISO 9141-2 §5.2.3:
    /// only one ECU sends sync and key bytes; the others listen and open their session
    /// on the inverted address). Every fast-init ECU answers StartCommunication.
    pub answers_init: bool,
    /// Its timing choices.
    pub timing: EcuTiming,
    /// Fault injection: answer StartCommunication with `7F 81 code` instead of the key
    /// bytes (ISO 14230-2 §5.2.4.2), and stay without a session.
    pub refuse_start_communication: Option<u8>,
    /// A module that is not an OBD ECU: it opens its session when it hears the functional
    /// StartCommunication (fast init) without answering it, and then answers only what is
    /// addressed to it (ISO 14230-2 physical headers).
    pub joins_silently: bool,
}

impl EcuConfig {
    /// An ECU at `address` on `protocol` with typical key bytes and default timing.
    pub fn new(protocol: Protocol, address: u8) -> Self {
        EcuConfig {
            protocol,
            key_bytes: match protocol {
                Protocol::Iso9141 => [0x08, 0x08],
                Protocol::Kwp5Baud | Protocol::KwpFast => [0xE9, 0x8F],
            },
            address,
            answers_init: true,
            timing: EcuTiming::default(),
            refuse_start_communication: None,
            joins_silently: false,
        }
    }
}

/// Errors the ECU side reports (it never answers a bad frame, ISO 14230-2 §4.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EcuError {
    /// A received frame was malformed.
    Frame(FrameError),
    /// A level pattern that started like a 5-baud address was not one.
    FiveBaud(FiveBaudError),
    /// Its own byte came back different (another node drove the line).
    Collision {
        /// The byte sent.
        sent: u8,
        /// The byte read back.
        got: u8,
    },
    /// The echo of its own byte did not come back.
    EchoTimeout,
    /// The tester's inverted key byte was wrong or missing (ISO 9141-2 §5.2.3).
    BadInvertedKeyByte(Option<u8>),
    /// `respond` while no session is open.
    NotInSession,
    /// The response queue is full.
    QueueFull,
}

/// What the ECU reports to the simulator.
// no_std without allocation: the response data lives inline (bounded by MAX_DATA).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EcuEvent {
    /// A session is open (inverted address sent, or StartCommunication answered).
    Connected,
    /// A request addressed to this ECU; answer with [`EcuResponder::respond`] (or not).
    Request {
        /// The data field, service identifier first.
        data: heapless::Vec<u8, MAX_DATA>,
    },
    /// P3 max passed without a request: the session is closed.
    SessionEnded,
    /// Something was wrong on the line.
    Error(EcuError),
}

enum State {
    Asleep,
    Pattern { dec: FiveBaudDecoder, fell: Instant },
    Sync { tx: Transmitter },
    Keys { tx: Transmitter },
    AwaitInvKb2 { deadline: Instant },
    InvAddr { tx: Transmitter },
    Listen { deadline: Instant },
    AwaitStartComm,
    Session,
}

/// How long an ECU that does not answer the 5-baud init (ISO 9141-2 §5.2.3) listens for the
/// inverted address that opens the session: W1 + W2 + W3 + 2 W4 maxima and five bytes,
/// rounded up.
const LISTEN_TIMEOUT: Duration = Duration::from_millis(500);

/// One ECU on the simulated K-line. Feed it the tester's line levels
/// ([`EcuResponder::on_line_level`]) and every byte on the line
/// ([`EcuResponder::on_byte`], its own echoes included); perform what
/// [`EcuResponder::poll`] returns.
pub struct EcuResponder {
    config: EcuConfig,
    state: State,
    asm: FrameAssembler,
    queue: heapless::Deque<(heapless::Vec<u8, MAX_FRAME>, Duration), QUEUE>,
    tx: Option<Transmitter>,
    last_activity: Instant,
    events: heapless::Deque<EcuEvent, 8>,
    silent: bool,
    last_physical: bool,
}

impl EcuResponder {
    /// An ECU waiting for an initialisation.
    pub fn new(config: EcuConfig) -> Self {
        EcuResponder {
            config,
            state: State::Asleep,
            asm: FrameAssembler::new(),
            queue: heapless::Deque::new(),
            tx: None,
            last_activity: Instant::ZERO,
            events: heapless::Deque::new(),
            silent: false,
            last_physical: false,
        }
    }

    /// True if the last [`EcuEvent::Request`] came with a physical header to this ECU
    /// (ISO 14230-2 §4.1, address mode `10`); false for the functional OBD headers.
    pub fn last_request_physical(&self) -> bool {
        self.last_physical
    }

    /// Its configuration.
    pub fn config(&self) -> &EcuConfig {
        &self.config
    }

    /// True while a session is open.
    pub fn in_session(&self) -> bool {
        matches!(self.state, State::Session)
    }

    /// Fault injection: a silent ECU ignores everything (an ECU that stopped answering).
    pub fn set_silent(&mut self, silent: bool) {
        self.silent = silent;
        if silent {
            self.reset();
        }
    }

    fn reset(&mut self) {
        self.state = State::Asleep;
        self.asm.clear();
        self.queue.clear();
        self.tx = None;
    }

    /// The next event, if any.
    pub fn poll_event(&mut self) -> Option<EcuEvent> {
        self.events.pop_front()
    }

    fn push_event(&mut self, e: EcuEvent) {
        // A full queue drops the event; the simulator drains it after every call.
        let _ = self.events.push_back(e);
    }

    /// Queues an answer (data field, service identifier first), sent P2 after the bus
    /// goes idle (ISO 9141-2 §5.3.2), framed with `48 6B addr` or `8x F1 addr`.
    pub fn respond(&mut self, data: &[u8]) -> Result<(), EcuError> {
        self.respond_after(data, self.config.timing.p2)
    }

    /// Queues an answer sent `delay` after the bus goes idle (the request end, another
    /// ECU's response, or this ECU's previous frame). With `7F sid 78` first and a delay
    /// up to P2* max this is the response-pending sequence of ISO 14230-4 §6.4.
    pub fn respond_after(&mut self, data: &[u8], delay: Duration) -> Result<(), EcuError> {
        if !matches!(self.state, State::Session | State::AwaitStartComm) {
            return Err(EcuError::NotInSession);
        }
        let header = if self.config.protocol.is_kwp() {
            Header::kwp_response(self.config.address)
        } else {
            Header::iso9141_response(self.config.address)
        };
        let bytes = Frame { header, data }.to_vec().map_err(EcuError::Frame)?;
        self.queue
            .push_back((bytes, delay))
            .map_err(|_| EcuError::QueueFull)
    }

    /// Queues the negative response `7F sid code` (ISO 14230-3 §4.4), e.g. `0x21` busy,
    /// `0x78` response pending.
    pub fn respond_negative(&mut self, service: u8, code: u8) -> Result<(), EcuError> {
        self.respond(&[NEGATIVE_RESPONSE, service, code])
    }

    /// When the ECU wants to be polled next.
    pub fn next_deadline(&self) -> Option<Instant> {
        let mut d: Option<Instant> = None;
        let mut consider = |t: Instant| d = Some(d.map_or(t, |x: Instant| x.min(t)));
        match &self.state {
            State::Asleep => return None,
            State::Pattern { dec, .. } => consider(dec.end()),
            State::Sync { tx } | State::Keys { tx } | State::InvAddr { tx } => {
                consider(tx.deadline())
            }
            State::AwaitInvKb2 { deadline } | State::Listen { deadline } => consider(*deadline),
            State::AwaitStartComm | State::Session => {
                if let Some(t) = self.asm.deadline() {
                    consider(t);
                }
                if let Some(tx) = &self.tx {
                    consider(tx.deadline());
                } else if let (true, Some((_, delay))) = (self.asm.is_empty(), self.queue.front()) {
                    consider(self.last_activity + *delay);
                }
                consider(self.last_activity + P3_MAX);
            }
        }
        d
    }

    /// Advances the timers to `now`; returns a byte to send, if one is due.
    pub fn poll(&mut self, now: Instant) -> Option<LineAction> {
        if self.silent {
            return None;
        }
        let t = self.config.timing;
        let state = core::mem::replace(&mut self.state, State::Asleep);
        self.state = match state {
            State::Pattern { dec, .. } if now >= dec.end() => match dec.finish() {
                Ok(OBD_FUNCTIONAL_ADDRESS)
                    if self.config.answers_init && self.config.protocol != Protocol::KwpFast =>
                {
                    State::Sync {
                        tx: Transmitter::new(&[0x55], dec.end() + t.w1, t.p1),
                    }
                }
                Ok(OBD_FUNCTIONAL_ADDRESS) if self.config.protocol != Protocol::KwpFast => {
                    State::Listen {
                        deadline: dec.end() + LISTEN_TIMEOUT,
                    }
                }
                Ok(_) => State::Asleep,
                Err(e) => {
                    self.push_event(EcuEvent::Error(EcuError::FiveBaud(e)));
                    State::Asleep
                }
            },
            State::Sync { mut tx } | State::Keys { mut tx } | State::InvAddr { mut tx }
                if tx.echo_timed_out(now) =>
            {
                let _ = &mut tx;
                self.push_event(EcuEvent::Error(EcuError::EchoTimeout));
                State::Asleep
            }
            State::Sync { mut tx } => {
                let a = tx.poll(now).map(LineAction::Send);
                self.state = State::Sync { tx };
                return a;
            }
            State::Keys { mut tx } => {
                let a = tx.poll(now).map(LineAction::Send);
                self.state = State::Keys { tx };
                return a;
            }
            State::InvAddr { mut tx } => {
                let a = tx.poll(now).map(LineAction::Send);
                self.state = State::InvAddr { tx };
                return a;
            }
            State::Listen { deadline } if now >= deadline => State::Asleep,
            State::AwaitInvKb2 { deadline } if now >= deadline => {
                self.push_event(EcuEvent::Error(EcuError::BadInvertedKeyByte(None)));
                State::Asleep
            }
            s @ (State::AwaitStartComm | State::Session) => {
                self.state = s;
                return self.poll_session(now);
            }
            other => other,
        };
        None
    }

    fn poll_session(&mut self, now: Instant) -> Option<LineAction> {
        match self.asm.poll(now) {
            Assembled::Complete => self.handle_frame(),
            Assembled::Truncated => {
                let e = decode(self.asm.bytes()).err().unwrap_or(FrameError::Empty);
                self.asm.clear();
                self.push_event(EcuEvent::Error(EcuError::Frame(e)));
            }
            Assembled::Pending => {}
        }
        if let Some(tx) = &mut self.tx {
            if tx.echo_timed_out(now) {
                self.tx = None;
                self.queue.clear();
                self.push_event(EcuEvent::Error(EcuError::EchoTimeout));
                return None;
            }
            return tx.poll(now).map(LineAction::Send);
        }
        if self.asm.is_empty() {
            if let Some((_, delay)) = self.queue.front() {
                if now >= self.last_activity + *delay {
                    if let Some((bytes, _)) = self.queue.pop_front() {
                        let mut tx = Transmitter::new(&bytes, now, self.config.timing.p1);
                        let a = tx.poll(now).map(LineAction::Send);
                        self.tx = Some(tx);
                        return a;
                    }
                }
                return None;
            }
        }
        if self.asm.is_empty() && now >= self.last_activity + P3_MAX {
            self.reset();
            self.push_event(EcuEvent::SessionEnded);
        }
        None
    }

    fn handle_frame(&mut self) {
        let result = decode(self.asm.bytes()).map(|f| (f.header, f.data));
        match result {
            Err(e) => self.push_event(EcuEvent::Error(EcuError::Frame(e))),
            Ok((header, data)) if self.is_request_to_me(&header) => {
                let mut d: heapless::Vec<u8, MAX_DATA> = heapless::Vec::new();
                let _ = d.extend_from_slice(data);
                self.queue.clear();
                self.last_physical = matches!(
                    header,
                    Header::Kwp {
                        addressing: KwpAddressing::Physical { .. },
                        ..
                    }
                );
                if matches!(self.state, State::AwaitStartComm) {
                    if d.as_slice() == [START_COMMUNICATION] && self.config.joins_silently {
                        self.state = State::Session;
                        self.push_event(EcuEvent::Connected);
                    } else if d.as_slice() == [START_COMMUNICATION] {
                        if let Some(code) = self.config.refuse_start_communication {
                            let _ = self.respond_negative(START_COMMUNICATION, code);
                            self.asm.clear();
                            return;
                        }
                        let kb = self.config.key_bytes;
                        let _ = self.respond(&[START_COMMUNICATION_OK, kb[0], kb[1]]);
                        self.state = State::Session;
                        self.push_event(EcuEvent::Connected);
                    }
                } else {
                    self.push_event(EcuEvent::Request { data: d });
                }
            }
            Ok(_) => {}
        }
        self.asm.clear();
    }

    fn is_request_to_me(&self, h: &Header) -> bool {
        match (*h, self.config.protocol.is_kwp()) {
            (
                Header::Iso9141 {
                    priority: ISO9141_REQUEST_PRIORITY,
                    target: ISO9141_REQUEST_TARGET,
                    source: TESTER_ADDRESS,
                },
                false,
            ) => true,
            (
                Header::Kwp {
                    addressing:
                        KwpAddressing::Functional {
                            target: OBD_FUNCTIONAL_ADDRESS,
                            source: TESTER_ADDRESS,
                        },
                    ..
                },
                true,
            ) => true,
            (
                Header::Kwp {
                    addressing: KwpAddressing::Physical { target, source },
                    ..
                },
                true,
            ) => target == self.config.address && source == TESTER_ADDRESS,
            _ => false,
        }
    }

    /// The tester changed the line level at `now` (5-baud bits, fast-init wake-up).
    pub fn on_line_level(&mut self, now: Instant, level: LineLevel) {
        if self.silent {
            return;
        }
        let state = core::mem::replace(&mut self.state, State::Asleep);
        self.state = match (state, level) {
            (State::Pattern { mut dec, fell }, LineLevel::High) => {
                let low = now - fell;
                if dec.bits_seen() == 0
                    && low.as_micros().abs_diff(T_INIL.as_micros()) <= T_INIL_TOLERANCE.as_micros()
                {
                    self.asm.clear();
                    self.queue.clear();
                    self.tx = None;
                    self.last_activity = now;
                    if self.config.protocol == Protocol::KwpFast {
                        State::AwaitStartComm
                    } else {
                        State::Asleep
                    }
                } else {
                    match dec.on_edge(now, LineLevel::High) {
                        Ok(()) => State::Pattern { dec, fell },
                        Err(e) => {
                            self.push_event(EcuEvent::Error(EcuError::FiveBaud(e)));
                            State::Asleep
                        }
                    }
                }
            }
            (State::Pattern { mut dec, fell }, LineLevel::Low) => {
                match dec.on_edge(now, LineLevel::Low) {
                    Ok(()) => State::Pattern { dec, fell },
                    Err(e) => {
                        self.push_event(EcuEvent::Error(EcuError::FiveBaud(e)));
                        State::Asleep
                    }
                }
            }
            (_, LineLevel::Low) => {
                self.asm.clear();
                self.queue.clear();
                self.tx = None;
                State::Pattern {
                    dec: FiveBaudDecoder::new(now),
                    fell: now,
                }
            }
            (s, LineLevel::High) => s,
        };
    }

    /// A byte was on the line at `now` (from the tester, another ECU, or its own echo).
    pub fn on_byte(&mut self, now: Instant, byte: u8) {
        if self.silent {
            return;
        }
        self.last_activity = now;
        let t = self.config.timing;
        let state = core::mem::replace(&mut self.state, State::Asleep);
        self.state = match state {
            State::Sync { mut tx } => match tx.on_byte(now, byte) {
                Echo::Done => State::Keys {
                    tx: Transmitter::new(&self.config.key_bytes, now + t.w2, t.w3),
                },
                Echo::More => State::Sync { tx },
                e => self.collision(e),
            },
            State::Keys { mut tx } => match tx.on_byte(now, byte) {
                Echo::Done => State::AwaitInvKb2 {
                    deadline: now + W4_MAX + BYTE_TIME + TICK,
                },
                Echo::More => State::Keys { tx },
                e => self.collision(e),
            },
            State::AwaitInvKb2 { .. } if byte == !self.config.key_bytes[1] => State::InvAddr {
                tx: Transmitter::new(&[!OBD_FUNCTIONAL_ADDRESS], now + t.w4, t.p1),
            },
            State::AwaitInvKb2 { .. } => {
                self.push_event(EcuEvent::Error(EcuError::BadInvertedKeyByte(Some(byte))));
                State::Asleep
            }
            State::Listen { .. } if byte == !OBD_FUNCTIONAL_ADDRESS => {
                self.push_event(EcuEvent::Connected);
                State::Session
            }
            State::InvAddr { mut tx } => match tx.on_byte(now, byte) {
                Echo::Done => {
                    self.push_event(EcuEvent::Connected);
                    State::Session
                }
                Echo::More => State::InvAddr { tx },
                e => self.collision(e),
            },
            s @ (State::AwaitStartComm | State::Session) => {
                self.state = s;
                self.session_byte(now, byte);
                return;
            }
            other => other,
        };
    }

    fn collision(&mut self, e: Echo) -> State {
        let err = match e {
            Echo::Mismatch { sent, got } => EcuError::Collision { sent, got },
            Echo::Unexpected(b) => EcuError::Collision { sent: 0, got: b },
            Echo::More | Echo::Done => EcuError::EchoTimeout,
        };
        self.push_event(EcuEvent::Error(err));
        State::Asleep
    }

    fn session_byte(&mut self, now: Instant, byte: u8) {
        if let Some(tx) = &mut self.tx {
            match tx.on_byte(now, byte) {
                Echo::More => {}
                Echo::Done => self.tx = None,
                Echo::Mismatch { sent, got } => {
                    self.tx = None;
                    self.queue.clear();
                    self.push_event(EcuEvent::Error(EcuError::Collision { sent, got }));
                }
                Echo::Unexpected(got) => {
                    self.tx = None;
                    self.queue.clear();
                    self.push_event(EcuEvent::Error(EcuError::Collision { sent: 0, got }));
                }
            }
            return;
        }
        if self.asm.push(now, byte) == Assembled::Complete {
            self.handle_frame();
        }
    }
}
