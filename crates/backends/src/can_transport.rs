//! SAE J1979 over ISO 15765-4: the `obd_service::Transport` of every CAN link, built on the
//! `obd-isotp` tester core ([`obd_isotp::ObdRequest`]): one functional request, each ECU's
//! response reassembled separately with flow control to its physical ID, P2CAN / P2*CAN
//! response windows, and a bounded repeat of requests answered "busy, repeat request".
//! A service 01 request whose responders are known ([`obd_service::Responders`]: from the
//! supported-PID answers, else the last identical request) ends as soon as they have all
//! answered instead of waiting P2CAN for ECUs that do not support the PIDs.

use crate::can_link::{CanLink, LinkError};
use obd_isotp::{Addressing, Config, ObdRequest, Target};
use obd_service::{
    EcuId, EcuReply, Framing, PhysicalTarget, Responders, Transport, TransportError,
};
use obd_wire::Duration;

/// At most this many ECUs answer one request (ISO 15765-4 §6.3.2: 7E8-7EF).
pub const MAX_ECUS: usize = 8;
/// Largest response message: an ISO-TP first frame's 12-bit length.
pub const MAX_MESSAGE: usize = 4095;
/// How often a request answered `7F xx 21` is repeated (SAE J1979 §6.2 leaves the number
/// to the tester; three as the K-line core does).
pub const BUSY_RETRIES: u8 = 3;
/// Wait before repeating a request answered busy (at least P2CAN, so the ECU has time).
pub const BUSY_DELAY: Duration = Duration::from_millis(50);
/// Hard bound on one request's link time: P2*CAN (5 s) plus margin, so a misbehaving link
/// can never hang the caller.
pub const REQUEST_LIMIT: Duration = Duration::from_secs(12);

/// J1979 over ISO-TP on a [`CanLink`].
pub struct IsoTpTransport<L: CanLink> {
    link: L,
    addressing: Addressing,
    config: Config,
    responders: Responders,
    early_finish: bool,
}

fn describe(e: obd_isotp::Error) -> String {
    format!("ISO 15765-2 reception failed: {e:?}")
}

impl<L: CanLink> IsoTpTransport<L> {
    /// A transport with 11-bit or 29-bit OBD addressing on a link already at its bit rate.
    pub fn new(link: L, extended: bool) -> Self {
        IsoTpTransport {
            link,
            addressing: if extended {
                Addressing::Extended29
            } else {
                Addressing::Standard11
            },
            config: Config::OBD,
            responders: Responders::new(),
            early_finish: true,
        }
    }

    /// End requests as soon as every expected ECU answered (the default), or always wait
    /// the whole P2CAN window after the last frame (`false`: the baseline for benchmarks,
    /// or a vehicle whose ECUs answer PIDs they do not announce).
    pub fn set_early_finish(&mut self, on: bool) {
        self.early_finish = on;
    }

    /// Set the link to `bitrate` (500 000 / 250 000) and make a transport on it.
    pub fn open(mut link: L, extended: bool, bitrate: u32) -> Result<Self, TransportError> {
        link.set_bitrate(bitrate)?;
        Ok(Self::new(link, extended))
    }

    /// The link underneath.
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// Give the link back.
    pub fn into_link(self) -> L {
        self.link
    }

    fn once(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        self.exchange(Target::Functional, req)
    }

    fn exchange(&mut self, target: Target, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        let mut r: ObdRequest<MAX_ECUS, MAX_MESSAGE> =
            ObdRequest::new(self.config, self.addressing, target, req)
                .map_err(|e| TransportError::BadRequest(format!("{e:?}")))?;
        if self.early_finish && target == Target::Functional {
            if let Some(ecus) = self.responders.expected(req) {
                let addrs: Vec<u8> = ecus
                    .iter()
                    .filter_map(|e| match e {
                        EcuId::Can(id) => self.addressing.ecu_of_response(*id),
                        _ => None,
                    })
                    .collect();
                if addrs.len() == ecus.len() {
                    r.expect(&addrs);
                }
            }
        }
        let start = self.link.now();
        let mut spins = 0u32;
        loop {
            let now = self.link.now();
            if now - start > REQUEST_LIMIT || spins > 10_000 {
                return Err(TransportError::Timeout);
            }
            while let Some(f) = r.poll(now) {
                self.link.send(&f)?;
            }
            if r.is_finished() {
                break;
            }
            let deadline = r
                .next_deadline()
                .unwrap_or(now + Duration::from_millis(50))
                .max(now);
            if let Some(f) = self.link.recv(deadline)? {
                r.on_frame(self.link.now(), &f);
                spins = 0;
            } else if deadline <= now {
                spins += 1;
            }
        }
        if let Some(e) = r.failure() {
            return Err(TransportError::Protocol(format!("request not sent: {e:?}")));
        }
        let mut replies = Vec::new();
        let mut errors = Vec::new();
        for resp in r.responses() {
            match resp.result {
                Ok(data) => replies.push(EcuReply {
                    ecu: EcuId::Can(resp.response_id),
                    data: data.to_vec(),
                }),
                Err(e) => errors.push(describe(e)),
            }
        }
        if replies.is_empty() {
            if r.still_pending().next().is_some() {
                return Err(TransportError::Timeout);
            }
            if let Some(e) = errors.into_iter().next() {
                return Err(TransportError::Protocol(e));
            }
            return Err(TransportError::NoResponse);
        }
        Ok(replies)
    }

    fn wait(&mut self, d: Duration) -> Result<(), LinkError> {
        let until = self.link.now() + d;
        while self.link.recv(until)?.is_some() {}
        Ok(())
    }
}

fn is_busy(reply: &EcuReply, sid: u8) -> bool {
    reply.data == [0x7F, sid, 0x21]
}

impl<L: CanLink> Transport for IsoTpTransport<L> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        let Some(&sid) = req.first() else {
            return Err(TransportError::BadRequest("empty request".into()));
        };
        let mut replies = self.once(req)?;
        let mut tries = 0;
        while tries < BUSY_RETRIES && replies.iter().any(|r| is_busy(r, sid)) {
            tries += 1;
            self.wait(BUSY_DELAY)?;
            let again = self.once(req)?;
            // Keep the ECUs that answered properly; take the repeat's answers for the rest.
            replies.retain(|r| !is_busy(r, sid));
            for a in again {
                if !replies.iter().any(|r| r.ecu == a.ecu) {
                    replies.push(a);
                }
            }
        }
        replies.sort_by_key(|r| r.ecu);
        self.responders.observe(req, &replies);
        Ok(replies)
    }

    fn framing(&self) -> Framing {
        Framing::Can
    }

    /// One ECU by its ISO 15765-4 physical identifier (7E0 + n, or 18DAxxF1): ISO-TP with
    /// flow control to the same identifier, P2CAN / P2*CAN as for functional requests, the
    /// busy-repeat of the functional path.
    fn request_physical(
        &mut self,
        target: PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        let ecu = match (target, self.addressing) {
            (PhysicalTarget::Can11(i), Addressing::Standard11) if i < 8 => i,
            (PhysicalTarget::Can29(a), Addressing::Extended29) => a,
            _ => {
                return Err(TransportError::BadRequest(format!(
                    "{target:?} is not an address of this bus ({:?})",
                    self.addressing
                )));
            }
        };
        let Some(&sid) = req.first() else {
            return Err(TransportError::BadRequest("empty request".into()));
        };
        let mut replies = self.exchange(Target::Physical(ecu), req)?;
        let mut tries = 0;
        while tries < BUSY_RETRIES && replies.iter().any(|r| is_busy(r, sid)) {
            tries += 1;
            self.wait(BUSY_DELAY)?;
            replies = self.exchange(Target::Physical(ecu), req)?;
        }
        Ok(replies)
    }
}
