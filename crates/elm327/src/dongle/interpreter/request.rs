//! OBD requests: the line parsed into bytes and a response count, the protocol search and
//! bus initialisation, sending, the bus's refusals and late failures (ELM327 data sheet, "OBD
//! commands", "Selecting Protocols", "Setting timeouts").

#[allow(clippy::wildcard_imports)]
use super::*;

impl Interpreter {
    pub(super) fn obd_request<E: ObdBus>(&mut self, line: &[u8], now: Instant, env: &mut E) {
        let mut digits: Vec<u8, MAX_LINE> = Vec::new();
        for c in line {
            match digit_value(*c) {
                Some(v) => {
                    let _ = digits.push(v);
                }
                None => return self.error(AdapterError::Unknown),
            }
        }
        let expected = if digits.len() % 2 == 1 {
            digits.pop().filter(|n| *n > 0)
        } else {
            None
        };
        let mut data: Vec<u8, 8> = Vec::new();
        for pair in digits.chunks(2) {
            if data.push(pair[0] << 4 | pair[1]).is_err() {
                return self.error(AdapterError::Unknown);
            }
        }
        let j1939 = super::J1939 && self.active.or(self.settings.protocol) == Some(Protocol::J1939);
        if j1939 && self.settings.j1939_elm_format && data.len() == 3 {
            // A PGN typed as printed (`00FECA`) goes on the bus least significant byte
            // first (data sheet, "Using J1939": the JE format).
            data.reverse();
        }
        let max = if self.settings.caf && !j1939 { 7 } else { 8 };
        if data.is_empty() || data.len() > max || (digits.len() % 2 == 1 && expected.is_none()) {
            return self.error(AdapterError::Unknown);
        }
        let s = &self.settings;
        let watch = if j1939 {
            let id = match s.header {
                Some(h) => header_id(Protocol::J1939, h, s.can_priority).map(|i| i.raw()),
                None => Some(j1939::DEFAULT_REQUEST_ID),
            };
            id.and_then(|id| {
                let pgn = j1939::requested_pgn(id, &data)?;
                Some(j1939::Watch::request(pgn, id as u8))
            })
        } else {
            None
        };
        let (candidates, searching): (Vec<Protocol, 12>, bool) = match (self.active, s.protocol) {
            (Some(p), _) => (Vec::from_slice(&[p]).unwrap_or_default(), false),
            (None, Some(p)) if !s.auto => (Vec::from_slice(&[p]).unwrap_or_default(), false),
            (None, first) => {
                let mut v: Vec<Protocol, 12> = Vec::new();
                if let Some(p) = first {
                    let _ = v.push(p);
                }
                for p in SEARCH_ORDER {
                    if Some(p) != first {
                        let _ = v.push(p);
                    }
                }
                (v, true)
            }
        };
        if searching {
            self.out.line(b"SEARCHING...");
        }
        let first = candidates.first().copied().unwrap_or(Protocol::Can11_500);
        self.mode = Mode::Request(Request {
            data,
            expected,
            candidates,
            searching,
            protocol: first,
            sent_at: now,
            deadline: now,
            messages: 0,
            frames: 0,
            open: Vec::new(),
            init: None,
            queued: false,
            waiting: Vec::new(),
            pending_until: now,
            learned_latency: self.latency,
            watch,
        });
        self.try_next(now, env);
    }

    /// The rest of `BUS INIT: ...`'s dots, `printed` of them being out already.
    pub(super) fn print_dots(&mut self, printed: u8) {
        for _ in printed..INIT_DOTS {
            self.out.raw(b".");
        }
    }

    /// The bus reports the result of the initialisation it started when
    /// [`ObdBus::start_init`] answered [`InitStart::Pending`]. The interpreter prints
    /// `OK` or `ERROR` after `BUS INIT: ...` (nothing while searching), then sends the request
    /// with its response timeout starting at `now`; a failure while searching goes on to the
    /// next protocol. A result nobody waits for (the init was stopped or timed out) is
    /// ignored.
    pub fn on_bus_init<E: ObdBus>(
        &mut self,
        result: Result<(), BusFault>,
        now: Instant,
        env: &mut E,
    ) {
        let Mode::Request(r) = &mut self.mode else {
            return;
        };
        let Some(w) = r.init.take() else { return };
        let searching = r.searching;
        if !searching {
            self.print_dots(w.dots);
        }
        self.after_init(result, searching, now, env);
    }

    /// An initialisation ended: print the verdict, then send or go on.
    pub(super) fn after_init<E: ObdBus>(
        &mut self,
        result: Result<(), BusFault>,
        searching: bool,
        now: Instant,
        env: &mut E,
    ) {
        if !searching {
            self.out.line(if result.is_ok() { b"OK" } else { b"ERROR" });
        }
        match result {
            Ok(()) => {
                if !self.send(now, env) {
                    self.try_next(now, env);
                }
            }
            // The bus cleaned up after its own failure (a K-line bus may keep a session whose
            // key bytes named the search's next protocol).
            Err(_) if searching => self.try_next(now, env),
            Err(_) => self.finish(),
        }
    }

    /// Send the request on the next candidate protocol (initialising it first if it needs
    /// it), or give up.
    pub(super) fn try_next<E: ObdBus>(&mut self, now: Instant, env: &mut E) {
        loop {
            let Mode::Request(r) = &mut self.mode else {
                return;
            };
            if r.candidates.is_empty() {
                return self.error(AdapterError::UnableToConnect);
            }
            let p = r.candidates.remove(0);
            let searching = r.searching;
            r.protocol = p;
            if p.needs_init() && self.active != Some(p) {
                if !searching {
                    self.out.raw(b"BUS INIT: ");
                }
                match env.start_init(p, now) {
                    Ok(InitStart::Pending) => {
                        let dots = u8::from(!searching);
                        if dots > 0 {
                            self.out.raw(b".");
                        }
                        if let Mode::Request(r) = &mut self.mode {
                            r.init = Some(InitWait {
                                deadline: now + INIT_TIMEOUT,
                                next_dot: now + INIT_DOT_PERIOD,
                                dots,
                            });
                        }
                        return;
                    }
                    Ok(InitStart::Done) => {
                        if !searching {
                            self.print_dots(0);
                        }
                        return self.after_init(Ok(()), searching, now, env);
                    }
                    Err(f) => {
                        if !searching {
                            self.print_dots(0);
                        }
                        return self.after_init(Err(f), searching, now, env);
                    }
                }
            }
            if self.send(now, env) {
                return;
            }
        }
    }

    /// Send the request on the current protocol; false if the search should go on to the
    /// next candidate (the request could not be framed or sent there).
    pub(super) fn send<E: ObdBus>(&mut self, now: Instant, env: &mut E) -> bool {
        let Mode::Request(r) = &mut self.mode else {
            return true;
        };
        let p = r.protocol;
        let searching = r.searching;
        let mut buf: Vec<u8, 16> = Vec::new();
        let frame = match request_frame(&self.settings, p, &r.data, &mut buf) {
            Some(f) => f,
            None => {
                if searching {
                    return false;
                }
                self.error(AdapterError::Unknown);
                return true;
            }
        };
        match env.transmit_request(p, frame, now) {
            Ok(status) => {
                let queued = status == TxStatus::Queued;
                r.queued = queued;
                r.sent_at = now;
                r.deadline = now
                    + if queued {
                        QUEUE_TIMEOUT
                    } else {
                        self.settings.response_timeout()
                    };
                r.messages = 0;
                r.frames = 0;
                r.open.clear();
                r.waiting.clear();
                if !self.settings.responses {
                    self.finish();
                }
                true
            }
            Err(f) => self.refused(f),
        }
    }

    /// The bus refused the request or could not complete it; false if the search (or a
    /// re-initialisation) should go on with the next candidate.
    pub(super) fn refused(&mut self, f: BusFault) -> bool {
        let Mode::Request(r) = &mut self.mode else {
            return true;
        };
        let p = r.protocol;
        match f {
            // The K-line session was lost since the last request (the ECU ended it): the
            // protocol is initialised again, once, as the ELM327 does.
            BusFault::InitFailed if p.needs_init() && self.active == Some(p) => {
                self.active = None;
                let _ = r.candidates.insert(0, p);
                false
            }
            _ if r.searching => false,
            f => {
                self.error(fault_error(f));
                true
            }
        }
    }

    /// The bus put the request it held ([`TxStatus::Queued`]) on the line at `now` (a
    /// K-line bus: its last byte went out after P3 and any keep-alive exchange, ISO 14230-4
    /// §6). The response timeout (`AT ST`, SAE J1979 §5.2 P2) starts here; a bus that sends
    /// the request again (ISO 14230-3 negative response 0x21, busy-repeat) reports again and
    /// the timeout restarts, as long as no answer came yet. Ignored when no request waits.
    pub fn on_request_sent(&mut self, now: Instant) {
        let Mode::Request(r) = &mut self.mode else {
            return;
        };
        if r.init.is_some() || r.frames > 0 {
            return;
        }
        r.queued = false;
        r.sent_at = now;
        r.deadline = now + self.settings.response_timeout();
    }

    /// An ECU answered the running request with "response pending" (`7F sid 78`, ISO 14230-3
    /// §4.4, reported by a bus whose tester hides that frame, as the K-line tester does): the
    /// response timer becomes [`RESPONSE_PENDING_TIMEOUT`] from `now` (P2*max) instead of
    /// `AT ST`. Ignored when no request waits or it is still initialising.
    pub fn on_response_pending(&mut self, now: Instant) {
        let Mode::Request(r) = &mut self.mode else {
            return;
        };
        if r.init.is_some() {
            return;
        }
        r.queued = false;
        r.deadline = r.deadline.max(now + RESPONSE_PENDING_TIMEOUT);
    }

    /// The bus could not complete the request it accepted: the same ELM327 message as if
    /// [`ObdBus::transmit_request`] had refused it (`FB ERROR` for a wrong echo, `BUS BUSY`
    /// after the busy-repeats, a lost K-line session initialised again once, the search going
    /// on). When answers were shown already the request just ends. Ignored when no request
    /// waits.
    pub fn on_request_failed<E: ObdBus>(&mut self, fault: BusFault, now: Instant, env: &mut E) {
        let Mode::Request(r) = &self.mode else {
            return;
        };
        if r.init.is_some() {
            return;
        }
        if r.frames > 0 {
            return self.finish();
        }
        if !self.refused(fault) {
            self.try_next(now, env);
        }
    }
}

/// The CAN ID an `AT SH` / `AT FC SH` header means on `protocol`; `priority` is the
/// `AT CP` value that tops a 6-digit header on 29-bit CAN.
pub(super) fn header_id(protocol: Protocol, h: HeaderBytes, priority: u8) -> Option<CanId> {
    match (protocol.family(), h.digits) {
        (Family::Can11, 3) => CanId::standard(h.value as u16),
        (Family::Can29, 8) => CanId::extended(h.value),
        // 6 digits on 29-bit CAN: bits 28-24 from AT CP (default 0x18).
        (Family::Can29, 6) => CanId::extended(((priority as u32 & 0x1F) << 24) | h.value),
        _ => None,
    }
}

/// The request frame for `data` on `protocol` with the current header settings.
pub(super) fn request_frame<'a>(
    s: &Settings,
    protocol: Protocol,
    data: &[u8],
    buf: &'a mut Vec<u8, 16>,
) -> Option<TxFrame<'a>> {
    if protocol == Protocol::J1939 {
        // SAE J1939-21: the bytes as they are, no ISO 15765-2 PCI byte, no padding.
        let id = match s.header {
            Some(h) => header_id(protocol, h, s.can_priority)?,
            None => CanId::Extended(j1939::DEFAULT_REQUEST_ID),
        };
        return CanFrame::new(id, data).ok().map(TxFrame::Can);
    }
    match protocol.family() {
        Family::Can11 | Family::Can29 => {
            let id = match s.header {
                Some(h) => header_id(protocol, h, s.can_priority)?,
                None if protocol.family() == Family::Can11 => CanId::Standard(0x7DF),
                None => CanId::Extended(0x18DB_33F1),
            };
            let mut frame = [0u8; 8];
            let len = if s.caf {
                frame[0] = data.len() as u8;
                frame[1..1 + data.len()].copy_from_slice(data);
                8
            } else {
                frame[..data.len()].copy_from_slice(data);
                data.len()
            };
            CanFrame::new(id, &frame[..len]).ok().map(TxFrame::Can)
        }
        Family::NonCan => {
            let header: [u8; 3] = match s.header {
                // ISO 14230-2 §4.1 format byte: the adapter puts the data length in its low
                // six bits (physical `80 tt F1` goes out as `8n tt F1`, the default
                // `C1 33 F1` as `Cn 33 F1`), as the ELM327 data sheet describes for KWP.
                Some(HeaderBytes { digits: 6, value })
                    if matches!(protocol, Protocol::Kwp5Baud | Protocol::KwpFast) =>
                {
                    let b = value.to_be_bytes();
                    [(b[1] & 0xC0) | (data.len() as u8 & 0x3F), b[2], b[3]]
                }
                Some(HeaderBytes { digits: 6, value }) => {
                    let b = value.to_be_bytes();
                    [b[1], b[2], b[3]]
                }
                Some(_) => return None,
                None => match protocol {
                    Protocol::J1850Pwm => [0x61, 0x6A, 0xF1],
                    Protocol::Kwp5Baud | Protocol::KwpFast => [0xC0 | data.len() as u8, 0x33, 0xF1],
                    _ => [0x68, 0x6A, 0xF1],
                },
            };
            buf.extend_from_slice(&header).ok()?;
            buf.extend_from_slice(data).ok()?;
            Some(TxFrame::NonCan(buf))
        }
    }
}
