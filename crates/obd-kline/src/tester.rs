//! The tester (scan tool) side of the K-line data link: 5-baud and fast initialisation,
//! paced requests with echo removal, response collection from several ECUs, negative
//! response handling and the keep-alive (ISO 9141-2 §5, ISO 14230-2 §5, ISO 14230-4 §5-6,
//! SAE J1979 §5.2 / §6).

use crate::action::{LineAction, LineLevel};
use crate::assembler::{Assembled, FrameAssembler};
use crate::five_baud::runs;
use crate::frame::{FrameError, Header, MAX_FRAME, OBD_FUNCTIONAL_ADDRESS, decode};
use crate::protocol::{InitMode, KWP_KEY_BYTE_2, Protocol, classify_key_bytes};
use crate::timing::*;
use crate::tx::{Echo, Transmitter};
use obd_wire::{Duration, Instant};

pub use crate::tester_event::{
    Event, KEEP_ALIVE_REQUEST, LinkError, NEGATIVE_RESPONSE, NRC_BUSY_REPEAT, NRC_RESPONSE_PENDING,
    RequestError, START_COMMUNICATION, START_COMMUNICATION_OK,
};

const TICK: Duration = Duration::from_micros(1);

enum State {
    Idle,
    WaitIdle {
        mode: InitMode,
        until: Instant,
    },
    Address {
        runs: heapless::Vec<(LineLevel, u8), 10>,
        idx: usize,
        next: Instant,
    },
    AwaitSync {
        deadline: Instant,
    },
    AwaitKb1 {
        deadline: Instant,
    },
    AwaitKb2 {
        kb1: u8,
        deadline: Instant,
    },
    InvKb2 {
        kb: [u8; 2],
        protocol: Protocol,
        tx: Transmitter,
    },
    AwaitInvAddr {
        kb: [u8; 2],
        protocol: Protocol,
        deadline: Instant,
    },
    WakeLow {
        until: Instant,
    },
    WakeHigh {
        until: Instant,
    },
    StartComm {
        tx: Transmitter,
    },
    StartCommResp {
        deadline: Instant,
    },
    Ready {
        since: Instant,
    },
    Sending {
        tx: Transmitter,
        keep_alive: bool,
    },
    Collecting {
        deadline: Instant,
        responses: u8,
        busy: Option<u8>,
        keep_alive: bool,
        waiting: PendingWait,
    },
}

/// ECUs that answered "response pending" (`7F sid 78`) and have not answered since: the
/// request collects until P2*max after the last such frame (ISO 14230-4 §6.4), not P2 after
/// another ECU's answer.
#[derive(Clone, Debug, Default)]
struct PendingWait {
    sources: heapless::Vec<u8, 8>,
    until: Instant,
}

/// The tester state machine. Drive it with [`Tester::poll`] (until it returns `None`),
/// [`Tester::on_byte`] for every received byte (echoes included), and read
/// [`Tester::poll_event`]; call `poll` again at [`Tester::next_deadline`].
pub struct Tester {
    state: State,
    timing: TesterTiming,
    protocol: Option<Protocol>,
    actions: heapless::Deque<LineAction, 8>,
    events: heapless::Deque<Event, 8>,
    asm: FrameAssembler,
    request: heapless::Vec<u8, MAX_FRAME>,
    request_pending: bool,
    retries_left: u8,
    dropped_events: u32,
    last_rx: Instant,
}

impl Default for Tester {
    fn default() -> Self {
        Self::new(TesterTiming::default())
    }
}

impl Tester {
    /// An idle tester with the given timing choices.
    pub fn new(timing: TesterTiming) -> Self {
        Tester {
            state: State::Idle,
            timing,
            protocol: None,
            actions: heapless::Deque::new(),
            events: heapless::Deque::new(),
            asm: FrameAssembler::new(),
            request: heapless::Vec::new(),
            request_pending: false,
            retries_left: 0,
            dropped_events: 0,
            last_rx: Instant::ZERO,
        }
    }

    /// The timing choices.
    pub fn timing(&self) -> &TesterTiming {
        &self.timing
    }

    /// The protocol in use, once connected.
    pub fn protocol(&self) -> Option<Protocol> {
        self.protocol
    }

    /// True once initialised and until the session is lost.
    pub fn is_connected(&self) -> bool {
        self.protocol.is_some()
    }

    /// True if connected and no request of the caller's is queued or in progress (a
    /// keep-alive in progress does not count: a request waits for it).
    pub fn is_ready(&self) -> bool {
        let busy = matches!(
            self.state,
            State::Sending {
                keep_alive: false,
                ..
            } | State::Collecting {
                keep_alive: false,
                ..
            }
        );
        self.is_connected()
            && !self.request_pending
            && !busy
            && matches!(
                self.state,
                State::Ready { .. } | State::Sending { .. } | State::Collecting { .. }
            )
    }

    /// Events dropped because the caller did not drain [`Tester::poll_event`].
    pub fn dropped_events(&self) -> u32 {
        self.dropped_events
    }

    /// Starts an initialisation at `now`: W5 of bus idle (ISO 9141-2 §5.3.1), then the
    /// 5-baud address `0x33` or the fast-init wake-up pattern. Drops any session.
    pub fn connect(&mut self, now: Instant, mode: InitMode) {
        self.protocol = None;
        self.request_pending = false;
        self.asm.clear();
        self.actions.clear();
        self.push_action(LineAction::Release);
        self.push_action(LineAction::SetBaud(BAUD));
        self.state = State::WaitIdle {
            mode,
            until: now + W5,
        };
    }

    /// Ends the session (the ECUs will time out after P3 max).
    pub fn disconnect(&mut self) {
        self.protocol = None;
        self.request_pending = false;
        self.asm.clear();
        self.state = State::Idle;
    }

    /// Queues one request (data field, service identifier first). It is framed with the
    /// protocol's functional request header (`68 6A F1` for ISO 9141-2, `Cx 33 F1` for
    /// ISO 14230-4) and sent once P3 has passed since the last response.
    pub fn request(&mut self, data: &[u8]) -> Result<(), RequestError> {
        let protocol = self.protocol.ok_or(RequestError::NotConnected)?;
        if !self.is_ready() {
            return Err(RequestError::Busy);
        }
        self.request = frame_request(protocol, data).map_err(RequestError::Frame)?;
        self.request_pending = true;
        self.retries_left = self.timing.busy_retries;
        Ok(())
    }

    /// Queues one request to one ECU with the ISO 14230-2 §4.1 physical header
    /// `8x target F1` (KWP2000 sessions only; every ECU of the session hears it, only
    /// `target` answers). Sent once P3 has passed since the last response.
    pub fn request_to(&mut self, target: u8, data: &[u8]) -> Result<(), RequestError> {
        let protocol = self.protocol.ok_or(RequestError::NotConnected)?;
        if !protocol.is_kwp() {
            return Err(RequestError::NoPhysicalAddressing);
        }
        if !self.is_ready() {
            return Err(RequestError::Busy);
        }
        let header = crate::frame::Header::Kwp {
            addressing: crate::frame::KwpAddressing::Physical {
                target,
                source: crate::frame::TESTER_ADDRESS,
            },
            length_byte: false,
        };
        self.request = crate::frame::Frame { header, data }
            .to_vec()
            .map_err(RequestError::Frame)?;
        self.request_pending = true;
        self.retries_left = self.timing.busy_retries;
        Ok(())
    }

    /// The next event, if any.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// The byte of `tx` due by `now`, if any, handed to the line; whether there was one.
    fn send_due(&mut self, tx: &mut Transmitter, now: Instant) -> bool {
        let sent = tx.poll(now);
        if let Some(b) = sent {
            self.push_action(LineAction::Send(b));
        }
        sent.is_some()
    }

    fn push_action(&mut self, a: LineAction) {
        // The queue holds at most two actions between polls, so it never overflows.
        let _ = self.actions.push_back(a);
    }

    fn push_event(&mut self, e: Event) {
        if self.events.push_back(e).is_err() {
            self.dropped_events = self.dropped_events.saturating_add(1);
        }
    }

    fn fail_init(&mut self, e: LinkError) {
        self.push_event(Event::Error(e));
        self.protocol = None;
        self.request_pending = false;
        self.asm.clear();
        self.state = State::Idle;
    }

    /// When the core wants to be polled next (`Instant::ZERO`: at once).
    pub fn next_deadline(&self) -> Option<Instant> {
        if !self.actions.is_empty() {
            return Some(Instant::ZERO);
        }
        match &self.state {
            State::Idle => None,
            State::WaitIdle { until, .. } => Some(*until),
            State::Address { next, .. } => Some(*next),
            State::AwaitSync { deadline }
            | State::AwaitKb1 { deadline }
            | State::AwaitKb2 { deadline, .. }
            | State::AwaitInvAddr { deadline, .. } => Some(*deadline),
            State::WakeLow { until } | State::WakeHigh { until } => Some(*until),
            State::InvKb2 { tx, .. } | State::StartComm { tx } | State::Sending { tx, .. } => {
                Some(tx.deadline())
            }
            State::StartCommResp { deadline } | State::Collecting { deadline, .. } => {
                Some(self.asm.deadline().unwrap_or(*deadline))
            }
            State::Ready { since } => {
                let due = if self.request_pending {
                    *since + self.timing.p3
                } else {
                    *since + self.timing.keep_alive
                };
                Some(due.min(*since + P3_MAX))
            }
        }
    }

    /// Advances the timers to `now` and returns the next line action to perform, if any.
    /// Call repeatedly until it returns `None`.
    pub fn poll(&mut self, now: Instant) -> Option<LineAction> {
        if let Some(a) = self.actions.pop_front() {
            return Some(a);
        }
        for _ in 0..4 {
            if !self.step(now) || !self.actions.is_empty() {
                break;
            }
        }
        self.actions.pop_front()
    }

    /// One timer-driven transition; true if the state changed.
    fn step(&mut self, now: Instant) -> bool {
        let state = core::mem::replace(&mut self.state, State::Idle);
        let (next, changed) = match state {
            State::Idle => (State::Idle, false),
            State::WaitIdle { mode, until } if now >= until => match mode {
                InitMode::FiveBaud => (
                    State::Address {
                        runs: runs(OBD_FUNCTIONAL_ADDRESS),
                        idx: 0,
                        next: until,
                    },
                    true,
                ),
                InitMode::Fast => {
                    self.push_action(LineAction::Drive {
                        level: LineLevel::Low,
                        duration: T_INIL,
                    });
                    (
                        State::WakeLow {
                            until: until + T_INIL,
                        },
                        true,
                    )
                }
            },
            State::Address { runs, idx, next } if now >= next => {
                if let Some(&(level, bits)) = runs.get(idx) {
                    let duration = Duration::from_micros(FIVE_BAUD_BIT.as_micros() * bits as u64);
                    self.push_action(LineAction::Drive { level, duration });
                    (
                        State::Address {
                            runs,
                            idx: idx + 1,
                            next: next + duration,
                        },
                        true,
                    )
                } else {
                    self.push_action(LineAction::Release);
                    (
                        State::AwaitSync {
                            deadline: next + W1_MAX + BYTE_TIME + TICK,
                        },
                        true,
                    )
                }
            }
            State::AwaitSync { deadline } if now >= deadline => {
                self.fail_init(LinkError::NoSync);
                return true;
            }
            State::AwaitKb1 { deadline } | State::AwaitKb2 { deadline, .. } if now >= deadline => {
                self.fail_init(LinkError::NoKeyBytes);
                return true;
            }
            State::AwaitInvAddr { deadline, .. } if now >= deadline => {
                self.fail_init(LinkError::NoInvertedAddress);
                return true;
            }
            State::WakeLow { until } if now >= until => {
                let duration = Duration::from_micros(T_WUP.as_micros() - T_INIL.as_micros());
                self.push_action(LineAction::Drive {
                    level: LineLevel::High,
                    duration,
                });
                (
                    State::WakeHigh {
                        until: until + duration,
                    },
                    true,
                )
            }
            State::WakeHigh { until } if now >= until => {
                self.push_action(LineAction::Release);
                let req = start_communication_request();
                (
                    State::StartComm {
                        tx: Transmitter::new(&req, until, self.timing.p4),
                    },
                    true,
                )
            }
            State::InvKb2 {
                kb,
                protocol,
                mut tx,
            } => {
                if tx.echo_timed_out(now) {
                    self.fail_init(LinkError::EchoTimeout);
                    return true;
                }
                let sent = self.send_due(&mut tx, now);
                (State::InvKb2 { kb, protocol, tx }, sent)
            }
            State::StartComm { mut tx } => {
                if tx.echo_timed_out(now) {
                    self.fail_init(LinkError::EchoTimeout);
                    return true;
                }
                let sent = self.send_due(&mut tx, now);
                (State::StartComm { tx }, sent)
            }
            State::StartCommResp { deadline } => match self.asm.poll(now) {
                Assembled::Complete => {
                    self.finish_start_comm();
                    return true;
                }
                Assembled::Truncated => {
                    let e = decode(self.asm.bytes()).err().unwrap_or(FrameError::Empty);
                    self.fail_init(LinkError::Frame(e));
                    return true;
                }
                Assembled::Pending if self.asm.is_empty() && now >= deadline => {
                    self.fail_init(LinkError::NoResponse);
                    return true;
                }
                Assembled::Pending => (State::StartCommResp { deadline }, false),
            },
            State::Ready { since } => {
                if now >= since + P3_MAX {
                    self.fail_init(LinkError::SessionExpired);
                    return true;
                }
                if self.request_pending && now >= since + self.timing.p3 {
                    self.request_pending = false;
                    let tx = Transmitter::new(&self.request, now, self.timing.p4);
                    (
                        State::Sending {
                            tx,
                            keep_alive: false,
                        },
                        true,
                    )
                } else if !self.request_pending && now >= since + self.timing.keep_alive {
                    let proto = self.protocol.unwrap_or(Protocol::Iso9141);
                    let req = frame_request(proto, &KEEP_ALIVE_REQUEST).unwrap_or_default();
                    let tx = Transmitter::new(&req, now, self.timing.p4);
                    (
                        State::Sending {
                            tx,
                            keep_alive: true,
                        },
                        true,
                    )
                } else {
                    (State::Ready { since }, false)
                }
            }
            State::Sending { mut tx, keep_alive } => {
                if tx.echo_timed_out(now) {
                    self.push_event(Event::Error(LinkError::EchoTimeout));
                    (State::Ready { since: now }, true)
                } else {
                    let sent = self.send_due(&mut tx, now);
                    (State::Sending { tx, keep_alive }, sent)
                }
            }
            State::Collecting {
                deadline,
                responses,
                busy,
                keep_alive,
                waiting,
            } => {
                let mut st = State::Collecting {
                    deadline,
                    responses,
                    busy,
                    keep_alive,
                    waiting,
                };
                match self.asm.poll(now) {
                    Assembled::Complete => {
                        self.collect_frame(&mut st);
                        self.state = st;
                        return true;
                    }
                    Assembled::Truncated => {
                        let e = decode(self.asm.bytes()).err().unwrap_or(FrameError::Empty);
                        self.asm.clear();
                        self.push_event(Event::Error(LinkError::Frame(e)));
                        self.state = st;
                        return true;
                    }
                    Assembled::Pending if self.asm.is_empty() && now >= deadline => {
                        self.finish_collecting(now, responses, busy, keep_alive);
                        return true;
                    }
                    Assembled::Pending => (st, false),
                }
            }
            other => (other, false),
        };
        self.state = next;
        changed
    }

    fn finish_start_comm(&mut self) {
        let result = match decode(self.asm.bytes()) {
            Err(e) => Err(LinkError::Frame(e)),
            Ok(f) => match *f.data {
                [START_COMMUNICATION_OK, kb1, KWP_KEY_BYTE_2, ..] => Ok([kb1, KWP_KEY_BYTE_2]),
                [START_COMMUNICATION_OK, kb1, kb2, ..] => {
                    Err(LinkError::UnsupportedKeyBytes([kb1, kb2]))
                }
                [NEGATIVE_RESPONSE, START_COMMUNICATION, code, ..] => {
                    Err(LinkError::StartCommunicationRejected(code))
                }
                _ => Err(LinkError::BadStartCommunicationResponse),
            },
        };
        let end = self.asm.last_byte();
        self.asm.clear();
        match result {
            Ok(key_bytes) => {
                self.protocol = Some(Protocol::KwpFast);
                self.push_event(Event::Connected {
                    protocol: Protocol::KwpFast,
                    key_bytes,
                });
                // Other ECUs may answer the functional StartCommunication too
                // (ISO 14230-4 §5.2.2): collect them silently until P2 silence.
                self.state = State::Collecting {
                    deadline: end + P2_MAX + BYTE_TIME + TICK,
                    responses: 1,
                    busy: None,
                    keep_alive: true,
                    waiting: PendingWait::default(),
                };
            }
            Err(e) => self.fail_init(e),
        }
    }

    fn collect_frame(&mut self, st: &mut State) {
        let State::Collecting {
            deadline,
            responses,
            busy,
            keep_alive,
            waiting,
        } = st
        else {
            return;
        };
        let end = self.asm.last_byte();
        *deadline = end + P2_MAX + BYTE_TIME + TICK;
        match decode(self.asm.bytes()) {
            Err(e) => {
                if !*keep_alive {
                    let mut bytes = heapless::Vec::new();
                    let _ = bytes.extend_from_slice(self.asm.bytes());
                    self.push_event(Event::BadFrame { bytes });
                }
                self.push_event(Event::Error(LinkError::Frame(e)));
            }
            Ok(f) => match *f.data {
                [NEGATIVE_RESPONSE, sid, NRC_BUSY_REPEAT] => {
                    *busy = Some(sid);
                    if !*keep_alive {
                        let source = f.header.source().unwrap_or(0);
                        self.push_event(Event::BusyRepeat { source, sid });
                    }
                }
                [NEGATIVE_RESPONSE, sid, NRC_RESPONSE_PENDING] => {
                    let source = f.header.source().unwrap_or(0);
                    if !waiting.sources.contains(&source) {
                        let _ = waiting.sources.push(source);
                    }
                    waiting.until = end + P2_STAR_MAX + BYTE_TIME + TICK;
                    if !*keep_alive {
                        self.push_event(Event::ResponsePending { source, sid });
                    }
                }
                _ => {
                    let source = f.header.source().unwrap_or(0);
                    waiting.sources.retain(|s| *s != source);
                    *responses = responses.saturating_add(1);
                    if !*keep_alive {
                        let mut data = heapless::Vec::new();
                        let _ = data.extend_from_slice(f.data);
                        self.push_event(Event::Response { source, data });
                    }
                }
            },
        }
        if !waiting.sources.is_empty() {
            *deadline = (*deadline).max(waiting.until);
        }
        self.asm.clear();
    }

    fn finish_collecting(&mut self, now: Instant, responses: u8, busy: Option<u8>, ka: bool) {
        let since = if self.last_rx > Instant::ZERO {
            self.last_rx
        } else {
            now
        };
        self.state = State::Ready { since };
        if let Some(service) = busy {
            if self.retries_left > 0 && !ka {
                self.retries_left -= 1;
                self.request_pending = true;
                return;
            }
            if !ka {
                self.push_event(Event::Error(LinkError::BusyRepeatExhausted { service }));
                return;
            }
        }
        if ka {
            if responses == 0 && busy.is_none() {
                self.fail_init(LinkError::KeepAliveUnanswered);
            }
            return;
        }
        if responses == 0 {
            self.push_event(Event::Error(LinkError::NoResponse));
        }
        self.push_event(Event::RequestDone { responses });
    }

    /// A byte arrived from the line at `now` (the echo of our own bytes included).
    pub fn on_byte(&mut self, now: Instant, byte: u8) {
        self.last_rx = now;
        let state = core::mem::replace(&mut self.state, State::Idle);
        self.state = match state {
            State::Idle => State::Idle,
            State::WaitIdle { mode, .. } => State::WaitIdle {
                mode,
                until: now + W5,
            },
            // The tester's own 5-baud / wake-up levels as the UART sees them.
            s @ (State::Address { .. } | State::WakeLow { .. } | State::WakeHigh { .. }) => s,
            State::AwaitSync { .. } if byte == 0x55 => State::AwaitKb1 {
                deadline: now + W2_MAX + BYTE_TIME + TICK,
            },
            State::AwaitSync { .. } => {
                self.fail_init(LinkError::BadSync(byte));
                return;
            }
            State::AwaitKb1 { .. } => State::AwaitKb2 {
                kb1: byte,
                deadline: now + W3_MAX + BYTE_TIME + TICK,
            },
            State::AwaitKb2 { kb1, .. } => match classify_key_bytes(kb1, byte) {
                Some(protocol) => State::InvKb2 {
                    kb: [kb1, byte],
                    protocol,
                    tx: Transmitter::new(&[!byte], now + self.timing.w4, self.timing.p4),
                },
                None => {
                    self.fail_init(LinkError::UnsupportedKeyBytes([kb1, byte]));
                    return;
                }
            },
            State::InvKb2 {
                kb,
                protocol,
                mut tx,
            } => match tx.on_byte(now, byte) {
                Echo::Done => State::AwaitInvAddr {
                    kb,
                    protocol,
                    deadline: now + W4_MAX + BYTE_TIME + TICK,
                },
                Echo::More => State::InvKb2 { kb, protocol, tx },
                Echo::Mismatch { sent, got } => {
                    self.fail_init(LinkError::EchoMismatch { sent, got });
                    return;
                }
                Echo::Unexpected(b) => {
                    self.fail_init(LinkError::UnexpectedByte(b));
                    return;
                }
            },
            State::AwaitInvAddr { kb, protocol, .. } if byte == !OBD_FUNCTIONAL_ADDRESS => {
                self.protocol = Some(protocol);
                self.push_event(Event::Connected {
                    protocol,
                    key_bytes: kb,
                });
                State::Ready { since: now }
            }
            State::AwaitInvAddr { .. } => {
                self.fail_init(LinkError::BadInvertedAddress(byte));
                return;
            }
            State::StartComm { mut tx } => match tx.on_byte(now, byte) {
                Echo::Done => State::StartCommResp {
                    deadline: now + P2_MAX + BYTE_TIME + TICK,
                },
                Echo::More => State::StartComm { tx },
                Echo::Mismatch { sent, got } => {
                    self.fail_init(LinkError::EchoMismatch { sent, got });
                    return;
                }
                Echo::Unexpected(b) => {
                    self.fail_init(LinkError::UnexpectedByte(b));
                    return;
                }
            },
            State::StartCommResp { deadline } => {
                if self.asm.push(now, byte) == Assembled::Complete {
                    self.finish_start_comm();
                    return;
                }
                State::StartCommResp { deadline }
            }
            State::Ready { .. } => {
                self.push_event(Event::Error(LinkError::UnexpectedByte(byte)));
                State::Ready { since: now }
            }
            State::Sending { mut tx, keep_alive } => match tx.on_byte(now, byte) {
                Echo::Done => {
                    self.asm.clear();
                    State::Collecting {
                        deadline: now + P2_MAX + BYTE_TIME + TICK,
                        responses: 0,
                        busy: None,
                        keep_alive,
                        waiting: PendingWait::default(),
                    }
                }
                Echo::More => State::Sending { tx, keep_alive },
                Echo::Mismatch { sent, got } => {
                    self.push_event(Event::Error(LinkError::EchoMismatch { sent, got }));
                    State::Ready { since: now }
                }
                Echo::Unexpected(b) => {
                    self.push_event(Event::Error(LinkError::UnexpectedByte(b)));
                    State::Ready { since: now }
                }
            },
            mut st @ State::Collecting { .. } => {
                if self.asm.push(now, byte) == Assembled::Complete {
                    self.collect_frame(&mut st);
                }
                st
            }
        };
    }
}

/// The ISO 14230-2 §5.2.4.2 / ISO 14230-4 §5.2.2 StartCommunication request
/// `C1 33 F1 81 66` (functional, length in the format byte).
pub fn start_communication_request() -> heapless::Vec<u8, MAX_FRAME> {
    frame_request(Protocol::KwpFast, &[START_COMMUNICATION]).unwrap_or_default()
}

/// Frames `data` as an OBD request for `protocol`: ISO 9141-2 §6 `68 6A F1` or
/// ISO 14230-4 §5.2 `Cx 33 F1`, plus checksum.
pub fn frame_request(
    protocol: Protocol,
    data: &[u8],
) -> Result<heapless::Vec<u8, MAX_FRAME>, FrameError> {
    let header = if protocol.is_kwp() {
        Header::KWP_REQUEST
    } else {
        Header::ISO9141_REQUEST
    };
    crate::frame::Frame { header, data }.to_vec()
}
