//! Protocol auto-detection: try the OBD-II protocols in the order scan tools use and stop at
//! the first one whose ECUs answer `01 00`, recording what each attempt cost in link time.
//!
//! Order: the four ISO 15765-4 CAN variants first (CAN 11/500, 29/500, 11/250, 29/250),
//! then the K-line (ISO 14230-4 fast init, then the 5-baud init): the order of
//! `obd_wire::Protocol::ALL`. Its sources: ISO 15765-4:2005 §4.2 makes CAN the first thing a tester checks
//! on the connector (the 11-bit identifier verification over the bit rates of its
//! baudrateRecord, then the 29-bit verification) and requires that a wrong bit rate is
//! noticed and the transmission stopped at once; the interleaving per bit rate used here
//! (11 then 29 bit at 500 kbit/s before 250 kbit/s) follows ELM327's protocol
//! numbering (6 = 11/500, 7 = 29/500, 8 = 11/250, 9 = 29/250); whether the standard's own
//! procedure interleaves the same way was not checked against its text. Each wrong CAN
//! attempt costs about one P2CAN (50 ms). On the K-line the fast init (about 0.4 s with the
//! W5 idle) goes before the 5-baud init (W5 + 2 s address + W1..W4). ISO 9141-2 and KWP
//! 5-baud share one 5-baud initialisation of address 0x33 whose key bytes tell them apart
//! (ISO 9141-2 §5.2.4, ISO 14230-4 §5.1), so the last attempt covers both. SAE J1850 is not
//! modelled.

use crate::can_link::CanLink;
use crate::can_transport::IsoTpTransport;
use crate::kline_link::KLineLink;
use crate::kline_transport::KLineTransport;
use obd_kline::InitMode;
use obd_service::{EcuReply, Framing, Transport, TransportError};
use obd_wire::Duration;
use obd_wire::Protocol;

/// The detection order: [`Protocol::ALL`] without ISO 9141-2, whose 5-baud initialisation
/// the `Kwp5Baud` attempt shares (see the module documentation).
pub const ORDER: [Protocol; 6] = {
    let mut out = [Protocol::Can11_500; 6];
    let mut i = 0;
    while i < out.len() {
        out[i] = Protocol::ALL[i];
        i += 1;
    }
    out
};

/// One detection attempt.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Attempt {
    /// The protocol tried (`Kwp5Baud` stands for the shared 5-baud init).
    pub tried: Protocol,
    /// Link time the attempt took.
    pub cost: Duration,
    /// The protocol found, or why nothing answered.
    pub outcome: Result<Protocol, TransportError>,
}

/// A transport opened by detection: the one that answered, plus the other link.
pub enum DetectedTransport<C: CanLink, K: KLineLink> {
    /// A CAN protocol answered.
    Can(IsoTpTransport<C>, K),
    /// A K-line protocol answered (the session is already initialised).
    KLine(Box<KLineTransport<K>>, C),
}

impl<C: CanLink, K: KLineLink> Transport for DetectedTransport<C, K> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        match self {
            DetectedTransport::Can(t, _) => t.request(req),
            DetectedTransport::KLine(t, _) => t.request(req),
        }
    }
    fn framing(&self) -> Framing {
        match self {
            DetectedTransport::Can(..) => Framing::Can,
            DetectedTransport::KLine(..) => Framing::KLine,
        }
    }

    fn request_physical(
        &mut self,
        target: obd_service::PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        match self {
            DetectedTransport::Can(t, _) => t.request_physical(target, req),
            DetectedTransport::KLine(t, _) => t.request_physical(target, req),
        }
    }
}

/// A successful detection.
pub struct Detection<C: CanLink, K: KLineLink> {
    /// The protocol that answered `01 00`.
    pub protocol: Protocol,
    /// Every attempt, in order, the successful one last.
    pub attempts: Vec<Attempt>,
    /// The ECUs' answers to `01 00` (supported PIDs 01-20).
    pub first_reply: Vec<EcuReply>,
    /// The open transport.
    pub transport: DetectedTransport<C, K>,
}

impl<C: CanLink, K: KLineLink> Detection<C, K> {
    /// Total link time of the detection.
    pub fn total(&self) -> Duration {
        self.attempts.iter().fold(Duration::ZERO, |a, b| a + b.cost)
    }
}

/// Nothing answered.
#[derive(Debug)]
pub struct DetectFailure {
    /// Every attempt made.
    pub attempts: Vec<Attempt>,
}

impl core::fmt::Display for DetectFailure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "no OBD-II protocol answered 01 00 ({} protocols tried): is the ignition on?",
            self.attempts.len()
        )
    }
}

impl std::error::Error for DetectFailure {}

/// Detect the protocol (see [`detect_with`]).
pub fn detect<C: CanLink, K: KLineLink>(
    can: C,
    kline: K,
) -> Result<Detection<C, K>, DetectFailure> {
    detect_with(can, kline, |_| {})
}

/// Detect the protocol, reporting each finished attempt to `progress` as it happens.
pub fn detect_with<C: CanLink, K: KLineLink>(
    mut can: C,
    mut kline: K,
    mut progress: impl FnMut(&Attempt),
) -> Result<Detection<C, K>, DetectFailure> {
    let mut attempts = Vec::new();
    let mut record = |attempts: &mut Vec<Attempt>,
                      tried: Protocol,
                      cost: Duration,
                      outcome: Result<Protocol, TransportError>| {
        let a = Attempt {
            tried,
            cost,
            outcome,
        };
        progress(&a);
        attempts.push(a);
    };
    for p in ORDER {
        if let Some(rate) = p.can_bitrate() {
            let t0 = can.now();
            if let Err(e) = can.set_bitrate(rate) {
                let cost = can.now() - t0;
                record(&mut attempts, p, cost, Err(e.into()));
                continue;
            }
            let mut t = IsoTpTransport::new(can, p.is_extended());
            let r = t.request(&[0x01, 0x00]);
            let cost = t.link_mut().now() - t0;
            let (outcome, answered) = match r {
                Ok(first_reply)
                    if first_reply
                        .iter()
                        .any(|r| r.data.starts_with(&[0x41, 0x00])) =>
                {
                    (Ok(p), Some(first_reply))
                }
                Ok(_) => (Err(TransportError::NoResponse), None),
                Err(e) => (Err(e), None),
            };
            record(&mut attempts, p, cost, outcome);
            if let Some(first_reply) = answered {
                return Ok(Detection {
                    protocol: p,
                    attempts,
                    first_reply,
                    transport: DetectedTransport::Can(t, kline),
                });
            }
            can = t.into_link();
        } else {
            let mode = if p == Protocol::KwpFast {
                InitMode::Fast
            } else {
                InitMode::FiveBaud
            };
            let t0 = kline.now();
            let mut t = KLineTransport::new(kline, mode);
            let r = t
                .connect()
                .and_then(|found| Ok((found, t.request(&[0x01, 0x00])?)));
            let cost = t.link_mut().now() - t0;
            let (outcome, answered) = match r {
                Ok((found, first_reply)) => {
                    let found = Protocol::from(found);
                    (Ok(found), Some((found, first_reply)))
                }
                Err(e) => (Err(e), None),
            };
            record(&mut attempts, p, cost, outcome);
            if let Some((found, first_reply)) = answered {
                return Ok(Detection {
                    protocol: found,
                    attempts,
                    first_reply,
                    transport: DetectedTransport::KLine(Box::new(t), can),
                });
            }
            kline = t.into_link();
        }
    }
    Err(DetectFailure { attempts })
}
