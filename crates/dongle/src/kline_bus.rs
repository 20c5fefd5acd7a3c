//! The interpreter's [`ObdBus`] over a [`KLinePort`]: ELM327 protocols 3, 4 and 5
//! (ISO 9141-2, ISO 14230-4 KWP with 5-baud init, KWP with fast init), running the
//! `obd_kline` tester core (initialisation, paced requests, echo removal, response
//! collection, keep-alive; ISO 9141-2 §5, ISO 14230-2 §5, ISO 14230-4 §5-6).
//!
//! Nothing here blocks and nothing reads a clock: the bus is a state machine the dongle's
//! main loop drives through [`KLineObdBus::service`] with the current time (line actions
//! due, received bytes, the tester's events), like every other core.
//!
//! - Initialisation: [`ObdBus::start_init`] starts the tester's 5-baud or fast init and
//!   answers `Pending`; `service` runs it; [`KLineObdBus::take_init_result`] hands the result
//!   to the caller for `Interpreter::on_bus_init`.
//! - Request: [`ObdBus::transmit_request`] hands it to the tester and answers
//!   [`TxStatus::Queued`]: the tester sends it once P3 has passed and any keep-alive exchange
//!   in progress is over (ISO 14230-4 §6). The bus counts the bytes the tester sends (a
//!   keep-alive's bytes come first, the request's after them) and, when the request's last
//!   byte is out, reports the time through [`KLineObdBus::take_request_sent`] for
//!   `Interpreter::on_request_sent` (the response timeout starts there; a busy-repeat,
//!   ISO 14230-3 NRC 0x21, reports again). Responses come back as they arrive, rebuilt as
//!   whole frames (header, data, checksum), through [`KLineObdBus::next_frame`]; an exchange
//!   that fails (echo wrong or missing: `FB ERROR`; busy-repeats exhausted: `BUS BUSY`;
//!   session lost: re-initialised) through [`KLineObdBus::take_request_failure`] for
//!   `Interpreter::on_request_failed`. A request that comes while the previous exchange
//!   still collects (its P2 silence, SAE J1979 §5.2) waits in the bus and goes out after it;
//!   what the old exchange still receives then is dropped.
//! - Between requests the tester keeps the session alive (ISO 14230-4 §6.3 keep-alive); a
//!   session lost since the last request makes `transmit_request` answer `InitFailed` at
//!   once, and the interpreter initialises the protocol again through `start_init`.

use elm327::Protocol;
use elm327::dongle::{BusFault, InitStart, ObdBus, TxFrame, TxStatus};
use heapless::{Deque, Vec};
use obd_kline::frame::{
    ISO9141_REQUEST_PRIORITY, ISO9141_REQUEST_TARGET, ISO9141_RESPONSE_PRIORITY,
    ISO9141_RESPONSE_TARGET, OBD_FUNCTIONAL_ADDRESS, TESTER_ADDRESS,
};
use obd_kline::tester::{Event, KEEP_ALIVE_REQUEST, LinkError, RequestError, frame_request};
use obd_kline::{InitMode, LineAction, Tester};
use obd_wire::{Duration, Instant};

use crate::kline_port::KLinePort;

/// Data bytes kept per response frame: 63, the most an ISO 14230-2 §4.1 format byte's length
/// field carries (SAE J1979 §5.2 keeps a K-line OBD message to 7; a KWP2000 module's
/// identification, such as `5A 90` and a 17-character VIN, needs 19). Longer frames (a
/// separate length byte) are dropped and counted.
pub const MAX_RX_DATA: usize = 63;
/// A rebuilt response frame: 3 or 4 header bytes, data, checksum.
pub const MAX_RX_FRAME: usize = 4 + MAX_RX_DATA + 1;
/// Response frames held between a request and the interpreter taking them.
pub const RX_FRAMES: usize = 8;
/// Longest initialisation: W5 + the 2 s address + W1..W4 maxima is under 3 s
/// (ISO 9141-2 §5.3.1); the tester's own timeouts end it earlier. (Under the interpreter's
/// own bound, `elm327::dongle::INIT_TIMEOUT`.)
pub const INIT_LIMIT: Duration = Duration::from_secs(4);
/// Data bytes of a request the bus holds while the previous exchange ends (SAE J1979 §5.2:
/// at most 7).
pub const MAX_TX_DATA: usize = 8;
/// A 5-baud initialisation that failed this recently (on the caller's clock) is not repeated
/// for the other 5-baud protocol: the protocol search tries ISO 9141-2 and then KWP 5-baud
/// right after it, and both use the same address-0x33 initialisation (ISO 9141-2 §5.2.2,
/// ISO 14230-2 §5.2.4.1), whose key bytes tell the two apart.
pub const SAME_SEARCH: Duration = Duration::from_millis(200);

/// The K-line protocol an ELM327 protocol number means.
pub fn kline_protocol(p: Protocol) -> Option<obd_kline::Protocol> {
    p.obd().and_then(obd_kline::Protocol::of)
}

/// The request data in an interpreter frame, if its header is the SAE J1979 functional one
/// the tester core sends (ISO 9141-2 `68 6A F1`, ISO 14230-4 `Cx 33 F1`).
pub fn request_data(protocol: obd_kline::Protocol, frame: &[u8]) -> Option<&[u8]> {
    request_target(protocol, frame).and_then(|(t, d)| t.is_none().then_some(d))
}

/// [`request_data`] that also takes ISO 14230-2 §4.1 physical KWP2000 headers `8n tt F1`
/// (`AT SH 80 tt F1`, the all-modules scan): `(Some(tt), data)` for those, `(None, data)`
/// for the J1979 functional header.
pub fn request_target(protocol: obd_kline::Protocol, frame: &[u8]) -> Option<(Option<u8>, &[u8])> {
    let (h, data) = (frame.get(..3)?, frame.get(3..)?);
    if protocol.is_kwp()
        && h[0] & 0xC0 == 0x80
        && usize::from(h[0] & 0x3F) == data.len()
        && h[2] == TESTER_ADDRESS
    {
        return Some((Some(h[1]), data));
    }
    let ok = if protocol.is_kwp() {
        h[0] & 0xC0 == 0xC0
            && usize::from(h[0] & 0x3F) == data.len()
            && h[1] == OBD_FUNCTIONAL_ADDRESS
            && h[2] == TESTER_ADDRESS
    } else {
        h == [
            ISO9141_REQUEST_PRIORITY,
            ISO9141_REQUEST_TARGET,
            TESTER_ADDRESS,
        ]
    };
    ok.then_some((None, data))
}

/// A response frame as it was on the line: the ISO 9141-2 §6 header `48 6B src` or the
/// ISO 14230-4 §5.2 header `8x F1 src` (length byte after it when over 63), the data and the
/// ISO 9141-2 §6 / ISO 14230-2 §4.4 sum checksum. `None` if over [`MAX_RX_DATA`].
pub fn response_frame(
    protocol: obd_kline::Protocol,
    source: u8,
    data: &[u8],
) -> Option<Vec<u8, MAX_RX_FRAME>> {
    if data.len() > MAX_RX_DATA {
        return None;
    }
    let mut f: Vec<u8, MAX_RX_FRAME> = Vec::new();
    if protocol.is_kwp() {
        f.extend_from_slice(&[0x80 | data.len() as u8, TESTER_ADDRESS, source])
            .ok()?;
    } else {
        f.extend_from_slice(&[ISO9141_RESPONSE_PRIORITY, ISO9141_RESPONSE_TARGET, source])
            .ok()?;
    }
    f.extend_from_slice(data).ok()?;
    let sum = f.iter().fold(0u8, |s, b| s.wrapping_add(*b));
    f.push(sum).ok()?;
    Some(f)
}

/// The K-line side of the dongle.
pub struct KLineObdBus<K> {
    port: K,
    tester: Tester,
    frames: Deque<Vec<u8, MAX_RX_FRAME>, RX_FRAMES>,
    dropped: u32,
    five_baud_failed: Option<Instant>,
    /// The initialisation in progress: the protocol wanted, its mode, when to give up.
    init: Option<(obd_kline::Protocol, InitMode, Instant)>,
    /// The result of the last initialisation, until taken.
    init_result: Option<Result<(), BusFault>>,
    /// The interpreter's request the tester is sending or collecting answers for.
    exchange: Option<Exchange>,
    /// A request that waits for `exchange` to end (the interpreter gave up on that one).
    next: Option<(obd_kline::Protocol, Option<u8>, Vec<u8, MAX_TX_DATA>)>,
    /// Bytes of a keep-alive request the tester has still to send.
    keep_alive_left: usize,
    /// When the request's last byte went out, until taken.
    sent: Option<Instant>,
    /// Why the exchange failed, until taken.
    failure: Option<BusFault>,
    /// When an ECU last answered `7F sid 78` or `7F sid 21` to the running exchange, not yet
    /// reported.
    pending: Option<Instant>,
    /// ECUs that answered `7F sid 78` / `7F sid 21` and have not answered since, and when
    /// the last of those frames came: until they answer, `pending` is reported again after
    /// every other ECU's answer (whose frame restarts the interpreter's shorter timer).
    waiting: (Vec<u8, 8>, Instant),
}

/// The interpreter's request in the tester.
#[derive(Clone, Debug)]
struct Exchange {
    /// Bytes of the framed request (header, data, checksum).
    len: usize,
    /// Request bytes the tester has sent (a busy-repeat sends them again).
    sent: usize,
    /// ECUs whose answers the interpreter has had in this exchange.
    answered: Vec<u8, 8>,
    /// ECUs that had answered before the request was repeated (after `7F sid 21`): their
    /// answers to the repeat are the same again, and not shown twice.
    earlier: Vec<u8, 8>,
}

impl<K> core::fmt::Debug for KLineObdBus<K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("KLineObdBus")
            .field("protocol", &self.tester.protocol())
            .field("frames", &self.frames.len())
            .field("dropped", &self.dropped)
            .finish()
    }
}

impl<K: KLinePort> KLineObdBus<K> {
    /// The bus over `port`, idle, with the tester's default timing.
    pub fn new(port: K) -> Self {
        KLineObdBus {
            port,
            tester: Tester::default(),
            frames: Deque::new(),
            dropped: 0,
            five_baud_failed: None,
            init: None,
            init_result: None,
            exchange: None,
            next: None,
            keep_alive_left: 0,
            sent: None,
            pending: None,
            failure: None,
            waiting: (Vec::new(), Instant::ZERO),
        }
    }

    /// When the request [`ObdBus::transmit_request`] queued went on the line (its last byte
    /// sent), once (for `Interpreter::on_request_sent`).
    pub fn take_request_sent(&mut self) -> Option<Instant> {
        self.sent.take()
    }

    /// When an ECU last said "response pending" (`7F sid 78`, ISO 14230-3 §4.4) or "busy,
    /// repeat request" (`7F sid 21`: the tester repeats the request) to the running exchange,
    /// once (for `Interpreter::on_response_pending`: the answer may now take up to P2*max).
    /// Reported again after each other ECU's answer while that ECU has not answered.
    pub fn take_response_pending(&mut self) -> Option<Instant> {
        self.pending.take()
    }

    /// Why the queued request's exchange failed, once (for `Interpreter::on_request_failed`).
    pub fn take_request_failure(&mut self) -> Option<BusFault> {
        self.failure.take()
    }

    /// True while a request's exchange runs (queued, sending, or collecting answers until
    /// the P2 silence).
    pub fn exchanging(&self) -> bool {
        self.exchange.is_some() || self.next.is_some()
    }

    /// The result of the initialisation [`ObdBus::start_init`] started, once it is known
    /// (for `Interpreter::on_bus_init`).
    pub fn take_init_result(&mut self) -> Option<Result<(), BusFault>> {
        self.init_result.take()
    }

    /// True while an initialisation runs.
    pub fn initialising(&self) -> bool {
        self.init.is_some()
    }

    /// The port.
    pub fn port_mut(&mut self) -> &mut K {
        &mut self.port
    }

    /// The K-line protocol of the open session, if one is open.
    pub fn session(&self) -> Option<obd_kline::Protocol> {
        self.tester.protocol()
    }

    /// Response frames dropped (longer than [`MAX_RX_DATA`], or more than [`RX_FRAMES`]
    /// waiting) since power-on.
    pub fn dropped_frames(&self) -> u32 {
        self.dropped
    }

    /// The next response frame for the interpreter (`RxFrame::NonCan`).
    pub fn next_frame(&mut self) -> Option<Vec<u8, MAX_RX_FRAME>> {
        self.frames.pop_front()
    }

    /// Non-blocking: perform the line actions due at `now`, hand received bytes to the
    /// tester, keep the session alive (ISO 14230-4 §6.3 keep-alive) and note a lost session.
    /// Returns when to be called next.
    pub fn service(&mut self, now: Instant) -> Option<Instant> {
        self.pump(now);
        while let Some(e) = self.tester.poll_event() {
            self.on_event(e, now);
        }
        // Out of time, or the tester has nothing left to wait for without having connected
        // (it gave up): the initialisation failed.
        if let Some((_, _, until)) = self.init
            && (now >= until || self.tester.next_deadline().is_none())
        {
            self.init_failed(now);
        }
        // The session ended under a running exchange (the tester is idle now).
        if self.exchange.is_some() && !self.tester.is_connected() {
            self.exchange_failed(BusFault::InitFailed);
        }
        if self.exchange.is_none()
            && let Some((want, target, data)) = self.next.take()
        {
            if self.tester.protocol() != Some(want) {
                self.failure = Some(BusFault::InitFailed);
            } else if let Err(f) = self.start_exchange(target, &data) {
                self.failure = Some(f);
            }
            // The request may be due at once (P3 passed long ago).
            self.pump(now);
            while let Some(e) = self.tester.poll_event() {
                self.on_event(e, now);
            }
        }
        let limit = self.init.map(|(_, _, until)| until);
        match (self.tester.next_deadline(), limit) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The initialisation in progress failed at `now` (no or wrong answer, or its time ran
    /// out).
    fn init_failed(&mut self, now: Instant) {
        let Some((_, mode, _)) = self.init.take() else {
            return;
        };
        self.tester.disconnect();
        self.port.release();
        if mode == InitMode::FiveBaud {
            self.five_baud_failed = Some(now);
        }
        self.init_result = Some(Err(BusFault::InitFailed));
    }

    fn perform(&mut self, a: LineAction, now: Instant) {
        match a {
            LineAction::SetBaud(b) => self.port.set_baud(b),
            LineAction::Drive { level, duration } => self.port.drive(level, duration),
            LineAction::Release => self.port.release(),
            LineAction::Send(b) => {
                self.port.send(b);
                self.count_sent(now);
            }
        }
    }

    /// One byte went out: a keep-alive's, or the interpreter's request's (the tester sends
    /// a keep-alive only with no request queued, and a queued request only after the
    /// keep-alive exchange, ISO 14230-4 §6.3), at `now`.
    fn count_sent(&mut self, now: Instant) {
        if self.init.is_some() || !self.tester.is_connected() {
            return;
        }
        if self.keep_alive_left > 0 {
            self.keep_alive_left -= 1;
            return;
        }
        match &mut self.exchange {
            Some(x) => {
                x.sent += 1;
                if x.sent % x.len == 0 && x.sent > x.len {
                    x.earlier = x.answered.clone();
                }
                if x.sent % x.len == 0 && self.next.is_none() {
                    self.sent = Some(now);
                }
            }
            None => {
                // The first byte of a keep-alive request (SAE J1979 `01 00` wake-up frame).
                let len = self
                    .tester
                    .protocol()
                    .and_then(|p| frame_request(p, &KEEP_ALIVE_REQUEST).ok())
                    .map_or(0, |f| f.len());
                self.keep_alive_left = len.saturating_sub(1);
            }
        }
    }

    /// Hands `data` to the tester as the interpreter's request.
    fn start_exchange(&mut self, target: Option<u8>, data: &[u8]) -> Result<(), BusFault> {
        let protocol = self.tester.protocol().ok_or(BusFault::InitFailed)?;
        let len = frame_request(protocol, data)
            .map_err(|_| BusFault::Unsupported)?
            .len();
        let queued = match target {
            None => self.tester.request(data),
            Some(t) => self.tester.request_to(t, data),
        };
        queued.map_err(|e| match e {
            RequestError::NotConnected => BusFault::InitFailed,
            RequestError::Busy => BusFault::Busy,
            RequestError::Frame(_) | RequestError::NoPhysicalAddressing => BusFault::Unsupported,
        })?;
        self.exchange = Some(Exchange {
            len,
            sent: 0,
            answered: Vec::new(),
            earlier: Vec::new(),
        });
        self.waiting.0.clear();
        Ok(())
    }

    /// The running exchange ended with `fault`: reported unless a newer request waits.
    fn exchange_failed(&mut self, fault: BusFault) {
        if self.exchange.take().is_some() && self.next.is_none() {
            self.sent = None;
            self.failure = Some(fault);
        }
    }

    /// Actions due at `now` and bytes received; true if anything happened.
    fn pump(&mut self, now: Instant) -> bool {
        let mut any = false;
        loop {
            while let Some(a) = self.tester.poll(now) {
                self.perform(a, now);
                any = true;
            }
            match self.port.receive() {
                Some((t, b)) => {
                    self.tester.on_byte(t, b);
                    any = true;
                }
                None => return any,
            }
        }
    }

    /// A tester event: the initialisation's outcome, the exchange's answers and end; the
    /// rest (a keep-alive's errors, stray bytes) is dropped.
    fn on_event(&mut self, e: Event, now: Instant) {
        if let Event::Error(_) = e {
            // A keep-alive cut short by an echo error sends no more bytes.
            self.keep_alive_left = 0;
        }
        if self.exchange.is_some() && self.init.is_none() {
            match &e {
                Event::RequestDone { .. } => {
                    self.exchange = None;
                    return;
                }
                Event::Response { source, .. } if self.next.is_none() => {
                    if let Some(x) = self.exchange.as_mut() {
                        if x.earlier.contains(source) {
                            return;
                        }
                        if !x.answered.contains(source) {
                            let _ = x.answered.push(*source);
                        }
                    }
                }
                // A frame with a bad checksum goes to the interpreter as it was on the line
                // (the ELM327 shows it with `<DATA ERROR`).
                Event::BadFrame { bytes } if self.next.is_none() => {
                    let kept = Vec::from_slice(bytes)
                        .ok()
                        .is_some_and(|f| self.frames.push_back(f).is_ok());
                    if !kept {
                        self.dropped = self.dropped.saturating_add(1);
                    }
                    return;
                }
                Event::ResponsePending { source, .. } | Event::BusyRepeat { source, .. }
                    if self.next.is_none() =>
                {
                    if !self.waiting.0.contains(source) {
                        let _ = self.waiting.0.push(*source);
                    }
                    self.waiting.1 = now;
                    self.pending = Some(now);
                    return;
                }
                Event::Error(LinkError::EchoMismatch { .. } | LinkError::EchoTimeout) => {
                    return self.exchange_failed(BusFault::Feedback);
                }
                Event::Error(LinkError::BusyRepeatExhausted { .. }) => {
                    return self.exchange_failed(BusFault::Busy);
                }
                Event::Error(LinkError::KeepAliveUnanswered | LinkError::SessionExpired) => {
                    return self.exchange_failed(BusFault::InitFailed);
                }
                // The answers of an exchange the interpreter gave up on are not shown.
                Event::Response { .. } if self.next.is_some() => return,
                // NoResponse is followed by RequestDone; a bad frame or a stray byte is
                // skipped (the interpreter answers NO DATA if nothing else came).
                _ => {}
            }
        }
        match (e, self.init) {
            (Event::Connected { protocol, .. }, Some((want, _, _))) => {
                self.init = None;
                self.init_result = Some(if protocol == want {
                    self.five_baud_failed = None;
                    Ok(())
                } else {
                    // Key bytes of the other 5-baud protocol: the session stays open for
                    // the search's next try.
                    Err(BusFault::InitFailed)
                });
            }
            (Event::Error(_), Some(_)) => self.init_failed(now),
            (Event::Response { source, data }, _) => {
                self.keep(source, &data);
                self.waiting.0.retain(|s| *s != source);
                if !self.waiting.0.is_empty() {
                    self.pending = Some(self.waiting.1);
                }
            }
            _ => {}
        }
    }

    fn keep(&mut self, source: u8, data: &[u8]) {
        let protocol = self
            .tester
            .protocol()
            .unwrap_or(obd_kline::Protocol::Iso9141);
        let kept = response_frame(protocol, source, data)
            .is_some_and(|f| self.frames.push_back(f).is_ok());
        if !kept {
            self.dropped = self.dropped.saturating_add(1);
        }
    }

    /// Whether an initialisation for `want` is needed (`Ok(Some(mode))`), not needed
    /// (`Ok(None)`: the session is open), or known to fail without trying at `now`.
    fn init_needed(
        &mut self,
        want: obd_kline::Protocol,
        now: Instant,
    ) -> Result<Option<InitMode>, BusFault> {
        if self.tester.protocol() == Some(want) {
            return Ok(None);
        }
        let both_five_baud = !matches!(want, obd_kline::Protocol::KwpFast)
            && matches!(
                self.tester.protocol(),
                Some(obd_kline::Protocol::Iso9141 | obd_kline::Protocol::Kwp5Baud)
            );
        if both_five_baud {
            // The 5-baud init already answered with the other protocol's key bytes
            // (ISO 9141-2 §5.2.4): keep that session for the protocol search's next try.
            return Err(BusFault::InitFailed);
        }
        let mode = match want {
            obd_kline::Protocol::KwpFast => InitMode::Fast,
            _ => InitMode::FiveBaud,
        };
        let just_failed = self
            .five_baud_failed
            .is_some_and(|t| now.saturating_since(t) < SAME_SEARCH);
        if mode == InitMode::FiveBaud && just_failed {
            return Err(BusFault::InitFailed);
        }
        Ok(Some(mode))
    }
}

impl<K: KLinePort> ObdBus for KLineObdBus<K> {
    fn transmit_request(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        _now: Instant,
    ) -> Result<TxStatus, BusFault> {
        let want = kline_protocol(protocol).ok_or(BusFault::Unsupported)?;
        let TxFrame::NonCan(bytes) = frame else {
            return Err(BusFault::Unsupported);
        };
        // The J1979 functional header, or a KWP2000 physical one: the tester core frames
        // requests itself.
        let (target, data) = request_target(want, bytes).ok_or(BusFault::Unsupported)?;
        // No session for `want` (never initialised, or lost since the last request: the
        // keep-alive went unanswered): the interpreter initialises it again
        // (`ObdBus::start_init`), without blocking here.
        if self.tester.protocol() != Some(want) || self.init.is_some() {
            return Err(BusFault::InitFailed);
        }
        self.sent = None;
        self.failure = None;
        if self.exchange.is_some() {
            // The previous exchange still collects: this request goes out after it.
            let data = Vec::from_slice(data).map_err(|_| BusFault::Unsupported)?;
            self.next = Some((want, target, data));
            return Ok(TxStatus::Queued);
        }
        self.next = None;
        self.start_exchange(target, data)?;
        Ok(TxStatus::Queued)
    }

    fn start_init(&mut self, protocol: Protocol, now: Instant) -> Result<InitStart, BusFault> {
        let want = kline_protocol(protocol).ok_or(BusFault::Unsupported)?;
        self.init = None;
        self.init_result = None;
        let Some(mode) = self.init_needed(want, now)? else {
            return Ok(InitStart::Done);
        };
        self.frames.clear();
        self.exchange = None;
        self.next = None;
        self.keep_alive_left = 0;
        self.tester.connect(now, mode);
        self.init = Some((want, mode, now + INIT_LIMIT));
        Ok(InitStart::Pending)
    }

    fn close(&mut self) {
        self.init = None;
        self.init_result = None;
        self.exchange = None;
        self.next = None;
        self.keep_alive_left = 0;
        self.sent = None;
        self.failure = None;
        self.pending = None;
        self.waiting.0.clear();
        self.tester.disconnect();
        self.port.release();
        self.frames.clear();
        self.five_baud_failed = None;
    }

    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_kline::Protocol as K;

    #[test]
    fn functional_headers_are_stripped_and_others_refused() {
        assert_eq!(
            request_data(K::Iso9141, &[0x68, 0x6A, 0xF1, 0x01, 0x00]),
            Some(&[0x01, 0x00][..])
        );
        assert_eq!(
            request_data(K::KwpFast, &[0xC2, 0x33, 0xF1, 0x01, 0x0C]),
            Some(&[0x01, 0x0C][..])
        );
        // A length in the format byte that does not match, a physical header, short input.
        assert_eq!(request_data(K::Kwp5Baud, &[0xC3, 0x33, 0xF1, 0x01]), None);
        assert_eq!(request_data(K::Iso9141, &[0x68, 0x10, 0xF1, 0x01]), None);
        assert_eq!(request_data(K::Iso9141, &[0x68, 0x6A]), None);
    }

    #[test]
    fn response_frames_carry_header_and_checksum() {
        let f = response_frame(K::Iso9141, 0x10, &[0x41, 0x0D, 0x00]).expect("fits");
        assert_eq!(&f[..], &[0x48, 0x6B, 0x10, 0x41, 0x0D, 0x00, 0x11]);
        let f = response_frame(K::KwpFast, 0x10, &[0x41, 0x0D, 0x00]).expect("fits");
        assert_eq!(&f[..], &[0x83, 0xF1, 0x10, 0x41, 0x0D, 0x00, 0xD2]);
        assert!(response_frame(K::KwpFast, 0x10, &[0; MAX_RX_DATA + 1]).is_none());
    }
}
