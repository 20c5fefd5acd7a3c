//! SAE J1979 over ISO 9141-2 / ISO 14230-4: the `obd_service::Transport` of every K-line
//! link, built on the `obd-kline` tester core ([`obd_kline::Tester`]): 5-baud or fast
//! initialisation on the first request (and again after the session is lost), paced
//! requests with echo removal, every ECU's messages within P2, busy-repeat and
//! response-pending handled by the core.

use crate::can_link::LinkError;
use crate::kline_link::KLineLink;
use obd_kline::{Event, InitMode, LineAction, LineLevel, Protocol, RequestError, Tester};
use obd_service::{EcuId, EcuReply, Framing, PhysicalTarget, Transport, TransportError};
use obd_wire::Duration;
use std::collections::VecDeque;

/// Hard bound on one initialisation or request in link time (a 5-baud init is about 2.5 s;
/// response-pending may extend a request to P2* = 5 s).
pub const STEP_LIMIT: Duration = Duration::from_secs(15);

/// J1979 over a K-line.
pub struct KLineTransport<L: KLineLink> {
    link: L,
    tester: Tester,
    mode: InitMode,
    protocol: Option<Protocol>,
    spins: u32,
    events: VecDeque<Event>,
}

fn link_error(e: obd_kline::LinkError) -> TransportError {
    use obd_kline::LinkError as K;
    match e {
        K::NoSync | K::NoKeyBytes | K::NoInvertedAddress | K::NoResponse => {
            TransportError::NoResponse
        }
        K::KeepAliveUnanswered | K::SessionExpired => {
            TransportError::Disconnected(format!("K-line session lost: {e:?}"))
        }
        K::EchoTimeout => TransportError::Disconnected("no echo from the K-line".into()),
        other => TransportError::Protocol(format!("{other:?}")),
    }
}

impl<L: KLineLink> KLineTransport<L> {
    /// A transport that initialises with `mode` (5-baud: ISO 9141-2 or KWP by key bytes;
    /// fast: KWP2000) on the first request.
    pub fn new(link: L, mode: InitMode) -> Self {
        KLineTransport {
            link,
            tester: Tester::default(),
            mode,
            protocol: None,
            spins: 0,
            events: VecDeque::new(),
        }
    }

    /// The protocol the key bytes selected, once connected.
    pub fn protocol(&self) -> Option<Protocol> {
        self.protocol
    }

    /// The link underneath.
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// Give the link back.
    pub fn into_link(self) -> L {
        self.link
    }

    fn perform(&mut self, a: LineAction) -> Result<(), LinkError> {
        match a {
            LineAction::SetBaud(b) => self.link.set_baud(b),
            LineAction::Drive { level, duration } => {
                self.link.drive(level == LineLevel::Low, duration)
            }
            LineAction::Release => self.link.set_break(false),
            LineAction::Send(b) => self.link.send_byte(b),
        }
    }

    /// Run the core once: perform its actions; unless it reported events, wait for a byte
    /// or its next deadline.
    fn step(&mut self) -> Result<(), TransportError> {
        let now = self.link.now();
        while let Some(a) = self.tester.poll(now) {
            self.perform(a)?;
        }
        while let Some(ev) = self.tester.poll_event() {
            self.events.push_back(ev);
        }
        if !self.events.is_empty() {
            return Ok(());
        }
        let Some(deadline) = self.tester.next_deadline() else {
            return Ok(());
        };
        if deadline <= now {
            // A core that keeps asking for "now" without progress must not freeze the
            // clock: after a few rounds let one microsecond pass.
            self.spins += 1;
            if self.spins > 64 {
                self.spins = 0;
                self.link.wait_until(now + Duration::from_micros(1));
            }
            return Ok(());
        }
        self.spins = 0;
        if let Some((t, b)) = self.link.recv_byte_at(deadline)? {
            self.tester.on_byte(t, b);
        }
        while let Some(ev) = self.tester.poll_event() {
            self.events.push_back(ev);
        }
        Ok(())
    }

    /// Initialise the link now (done automatically by the first request).
    pub fn connect(&mut self) -> Result<Protocol, TransportError> {
        self.events.clear();
        self.tester.connect(self.link.now(), self.mode);
        let start = self.link.now();
        loop {
            self.step()?;
            while let Some(ev) = self.events.pop_front() {
                match ev {
                    Event::Connected { protocol, .. } => {
                        self.protocol = Some(protocol);
                        return Ok(protocol);
                    }
                    Event::Error(e) => return Err(link_error(e)),
                    _ => {}
                }
            }
            if self.link.now() - start > STEP_LIMIT {
                return Err(TransportError::Timeout);
            }
        }
    }

    fn ensure_ready(&mut self) -> Result<(), TransportError> {
        // Bytes that reached the interface while nobody read it (a late answer to an
        // earlier request, a second ECU's tail) go to the core first, so that it sees the
        // line busy and waits P3min after them (ISO 9141-2 §7, ISO 14230-2 §6) instead of
        // reading them as the echo of its next request.
        let now = self.link.now();
        while let Some((t, b)) = self.link.recv_byte_at(now)? {
            self.tester.on_byte(t, b);
        }
        while self.tester.poll_event().is_some() {}
        // Let the core notice an expired session or finish a keep-alive in progress.
        let start = self.link.now();
        loop {
            let now = self.link.now();
            while let Some(a) = self.tester.poll(now) {
                self.perform(a)?;
            }
            while self.tester.poll_event().is_some() {}
            self.events.clear();
            if !self.tester.is_connected() {
                self.connect()?;
            }
            if self.tester.is_ready() {
                return Ok(());
            }
            self.step()?;
            if self.link.now() - start > STEP_LIMIT {
                return Err(TransportError::Timeout);
            }
        }
    }
}

impl<L: KLineLink> KLineTransport<L> {
    fn exchange(
        &mut self,
        target: Option<u8>,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        if req.is_empty() {
            return Err(TransportError::BadRequest("empty request".into()));
        }
        self.ensure_ready()?;
        let queued = match target {
            None => self.tester.request(req),
            Some(t) => self.tester.request_to(t, req),
        };
        match queued {
            Ok(()) => {}
            Err(RequestError::NoPhysicalAddressing) => {
                return Err(TransportError::BadRequest(
                    "ISO 9141-2 has no physical addressing (KWP2000 only)".into(),
                ));
            }
            Err(RequestError::Frame(e)) => {
                return Err(TransportError::BadRequest(format!("{e:?}")));
            }
            Err(e) => return Err(TransportError::Protocol(format!("{e:?}"))),
        }
        let start = self.link.now();
        let mut replies = Vec::new();
        loop {
            self.step()?;
            while let Some(ev) = self.events.pop_front() {
                match ev {
                    Event::Response { source, data } => {
                        if target.is_none_or(|t| t == source) {
                            replies.push(EcuReply {
                                ecu: EcuId::KLine(source),
                                data: data.to_vec(),
                            });
                        }
                    }
                    Event::RequestDone { .. } => {
                        if replies.is_empty() {
                            return Err(TransportError::NoResponse);
                        }
                        return Ok(replies);
                    }
                    Event::Error(obd_kline::LinkError::NoResponse) => {}
                    Event::Error(e) => return Err(link_error(e)),
                    Event::Connected { .. }
                    | Event::ResponsePending { .. }
                    | Event::BusyRepeat { .. }
                    | Event::BadFrame { .. } => {}
                }
            }
            if self.link.now() - start > STEP_LIMIT {
                return Err(TransportError::Timeout);
            }
        }
    }
}

impl<L: KLineLink> Transport for KLineTransport<L> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        self.exchange(None, req)
    }

    fn framing(&self) -> Framing {
        Framing::KLine
    }

    /// One KWP2000 ECU by its address: the ISO 14230-2 physical header `8x addr F1` in the
    /// open session; only that ECU's messages are returned.
    fn request_physical(
        &mut self,
        target: PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        match target {
            PhysicalTarget::KLine(a) => self.exchange(Some(a), req),
            other => Err(TransportError::BadRequest(format!(
                "{other:?} is not a K-line address"
            ))),
        }
    }
}
