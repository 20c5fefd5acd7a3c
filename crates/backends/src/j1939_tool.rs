//! A J1939 diagnostic tool session over any raw [`CanLink`] (SocketCAN, SLCAN, the simulated
//! truck's bus): the off-board tool at source address 0xF9 listens to the broadcasts,
//! reassembles multi-packet messages with `obd_j1939`'s [`TpReceiver`] (answering RTS/CTS
//! itself), keeps the address claims it hears, requests PGNs (PGN 59904, SAE J1939-21
//! §5.4.2) and waits for the answer, a NACK or the timeout, and sends the DM3 / DM11 clears
//! only with a [`ClearConfirmation`] (SAE J1939-73 §5.7.3, §5.7.11). Every wait is bounded.

use std::collections::BTreeMap;

use obd_j1939::address_claim::{AddressTable, Name};
use obd_j1939::id::split;
use obd_j1939::request::{self, AckControl, Acknowledgement};
use obd_j1939::tp::RxEvent;
use obd_j1939::{Address, ClearConfirmation, GLOBAL, Pgn, TpConfig, TpReceiver};
use obd_wire::{CanFrame, Duration, Instant};

use crate::can_link::{CanLink, LinkError};

/// The tool's source address: the off-board diagnostic-service tool #1 (SAE J1939
/// appendix B preferred address 249).
pub const TOOL_ADDRESS: Address = 0xF9;
/// The J1939 bit rate (SAE J1939-11: 250 kbit/s).
pub const J1939_BITRATE: u32 = 250_000;
/// How long the tool waits for the first frame of an answer: Tr = 200 ms
/// (SAE J1939-21 §5.10.2.4) plus the 1.05 s a node may need to start a BAM answer after a
/// running one (its T4-like slack); a multi-packet answer under way is waited for until
/// the transport finishes or times out (T1 / T2, enforced by the receiver).
pub const ANSWER_TIMEOUT: Duration = Duration::from_millis(1250);
/// The most any one request waits in all, so a chatty bus can never stall the tool.
pub const REQUEST_LIMIT: Duration = Duration::from_millis(5000);

/// Why a J1939 request gave no data.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum J1939Error {
    /// The link failed.
    Link(LinkError),
    /// Nobody answered within [`ANSWER_TIMEOUT`].
    NoAnswer {
        /// What was asked for.
        pgn: Pgn,
        /// Of whom.
        address: Address,
    },
    /// The node answered with a negative acknowledgement (SAE J1939-21 §5.4.4).
    Refused {
        /// What was asked for.
        pgn: Pgn,
        /// Who refused.
        address: Address,
        /// NACK, access denied or cannot respond.
        control: AckControl,
    },
    /// The multi-packet answer failed (SAE J1939-21 §5.10: timeout, abort, bad sequence).
    Transport(RxEvent),
}

impl core::fmt::Display for J1939Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            J1939Error::Link(e) => write!(f, "{e}"),
            J1939Error::NoAnswer { pgn, address } => {
                write!(
                    f,
                    "no answer to the request for PGN {} from {address:02X}",
                    pgn.raw()
                )
            }
            J1939Error::Refused {
                pgn,
                address,
                control,
            } => write!(f, "{address:02X} refused PGN {} ({control:?})", pgn.raw()),
            J1939Error::Transport(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for J1939Error {}

impl From<LinkError> for J1939Error {
    fn from(e: LinkError) -> Self {
        J1939Error::Link(e)
    }
}

/// A message the tool has seen: one frame, or a reassembled multi-packet message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Seen {
    /// When it arrived.
    pub at: Instant,
    /// Its bytes.
    pub data: Vec<u8>,
}

/// The most acknowledgements, failures and (source, PGN) entries kept: a long session or a
/// bus full of garbage cannot grow the tool without bound.
pub const KEEP: usize = 512;

fn push_bounded<T>(v: &mut Vec<T>, item: T) {
    if v.len() >= KEEP {
        v.drain(..KEEP / 2);
    }
    v.push(item);
}

/// Which codes a clear erases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClearKind {
    /// DM11: active codes (SAE J1939-73 §5.7.11).
    Active,
    /// DM3: previously active codes (SAE J1939-73 §5.7.3).
    PreviouslyActive,
}

/// The tool on one J1939 bus.
pub struct J1939Tool<L: CanLink> {
    link: L,
    rx: TpReceiver<4, 1785>,
    claims: AddressTable<32>,
    seen: BTreeMap<(Address, u32), Seen>,
    acks: Vec<(Instant, Address, Acknowledgement)>,
    failures: Vec<(Instant, RxEvent)>,
}

impl<L: CanLink> J1939Tool<L> {
    /// A tool on `link`, switched to 250 kbit/s.
    pub fn new(mut link: L) -> Result<Self, LinkError> {
        link.set_bitrate(J1939_BITRATE)?;
        Ok(J1939Tool {
            link,
            rx: TpReceiver::new(TpConfig::DEFAULT, TOOL_ADDRESS),
            claims: AddressTable::new(),
            seen: BTreeMap::new(),
            acks: Vec::new(),
            failures: Vec::new(),
        })
    }

    /// The link underneath.
    pub fn link_mut(&mut self) -> &mut L {
        &mut self.link
    }

    /// The link's time.
    pub fn now(&self) -> Instant {
        self.link.now()
    }

    /// The latest `pgn` from `source`, if seen.
    pub fn latest(&self, source: Address, pgn: Pgn) -> Option<&Seen> {
        self.seen.get(&(source, pgn.raw()))
    }

    /// Every source address heard, with its NAME if it claimed its address.
    pub fn sources(&self) -> Vec<(Address, Option<Name>)> {
        let mut out: Vec<(Address, Option<Name>)> = self
            .seen
            .keys()
            .map(|(a, _)| *a)
            .chain(self.claims.iter().map(|(a, _)| a))
            .map(|a| (a, self.claims.name_of(a)))
            .collect();
        out.sort();
        out.dedup();
        out
    }

    fn handle(&mut self, at: Instant, frame: &CanFrame) {
        let _ = self.claims.on_frame(frame);
        let Some((id, data)) = split(frame) else {
            return;
        };
        if let Some(m) = self.rx.on_frame(at, frame) {
            let key = (m.source, m.pgn.raw());
            if self.seen.len() >= KEEP && !self.seen.contains_key(&key) {
                return;
            }
            let data = m.data.to_vec();
            self.seen.insert(key, Seen { at, data });
        }
        while let Some(e) = self.rx.next_event() {
            push_bounded(&mut self.failures, (at, e));
        }
        let pgn = id.pgn();
        if pgn == Pgn::TP_CM || pgn == Pgn::TP_DT || pgn == Pgn::REQUEST {
            return;
        }
        if pgn == Pgn::ACKNOWLEDGEMENT {
            if let Ok(a) = Acknowledgement::parse(data) {
                push_bounded(&mut self.acks, (at, id.sa, a));
            }
            return;
        }
        let d = id.destination();
        let key = (id.sa, pgn.raw());
        if self.seen.len() >= KEEP && !self.seen.contains_key(&key) {
            return;
        }
        if d == GLOBAL || d == TOOL_ADDRESS {
            self.seen.insert(
                key,
                Seen {
                    at,
                    data: data.to_vec(),
                },
            );
        }
    }

    fn flush(&mut self) -> Result<(), LinkError> {
        let now = self.link.now();
        while let Some(f) = self.rx.poll(now) {
            self.link.send(&f)?;
        }
        let now = self.link.now();
        while let Some(e) = self.rx.next_event() {
            push_bounded(&mut self.failures, (now, e));
        }
        Ok(())
    }

    /// Listens until `deadline`, or until `done` says so after a frame.
    pub fn listen_until(
        &mut self,
        deadline: Instant,
        mut done: impl FnMut(&Self) -> bool,
    ) -> Result<(), LinkError> {
        loop {
            self.flush()?;
            if done(self) {
                return Ok(());
            }
            let now = self.link.now();
            if now >= deadline {
                return Ok(());
            }
            let wait = self
                .rx
                .next_deadline()
                .filter(|d| *d > now)
                .map_or(deadline, |d| d.min(deadline));
            if let Some(f) = self.link.recv(wait)? {
                let at = self.link.now();
                self.handle(at, &f);
            }
        }
    }

    /// Listens for `d`.
    pub fn listen(&mut self, d: Duration) -> Result<(), LinkError> {
        let end = self.link.now() + d;
        self.listen_until(end, |_| false)
    }

    fn answered(&self, pgn: Pgn, address: Address, since: Instant) -> bool {
        let fresh = |a: &Address| {
            self.seen
                .get(&(*a, pgn.raw()))
                .is_some_and(|s| s.at >= since)
        };
        if address == GLOBAL {
            self.seen
                .iter()
                .any(|((_, p), s)| *p == pgn.raw() && s.at >= since)
        } else {
            fresh(&address)
        }
    }

    fn refusal(&self, pgn: Pgn, address: Address, since: Instant) -> Option<AckControl> {
        self.acks
            .iter()
            .rev()
            .take_while(|(at, _, _)| *at >= since)
            .find(|(_, sa, a)| *sa == address && a.pgn == pgn && a.address == TOOL_ADDRESS)
            .map(|(_, _, a)| a.control)
    }

    fn failure(&self, pgn: Pgn, address: Address, since: Instant) -> Option<RxEvent> {
        self.failures
            .iter()
            .rev()
            .take_while(|(at, _)| *at >= since)
            .find(|(_, e)| e.pgn == pgn && (address == GLOBAL || e.source == address))
            .map(|(_, e)| *e)
    }

    /// Sends `frame` and waits for `pgn` from `address` (any node for [`GLOBAL`]): its data,
    /// or why not.
    fn ask(&mut self, frame: CanFrame, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939Error> {
        let since = self.link.now();
        self.link.send(&frame)?;
        let first = since + ANSWER_TIMEOUT;
        let limit = since + REQUEST_LIMIT;
        let mut outcome = None;
        self.listen_until(limit, |t| {
            let busy = t.rx.active() > 0;
            outcome = if t.answered(pgn, address, since) {
                Some(Ok(()))
            } else if let Some(c) = t.refusal(pgn, address, since) {
                Some(Err(J1939Error::Refused {
                    pgn,
                    address,
                    control: c,
                }))
            } else if let Some(e) = t.failure(pgn, address, since) {
                Some(Err(J1939Error::Transport(e)))
            } else if !busy && t.link.now() >= first {
                Some(Err(J1939Error::NoAnswer { pgn, address }))
            } else {
                None
            };
            outcome.is_some()
        })?;
        match outcome {
            Some(Ok(())) => {
                let s = if address == GLOBAL {
                    self.seen
                        .iter()
                        .filter(|((_, p), s)| *p == pgn.raw() && s.at >= since)
                        .map(|(_, s)| s)
                        .next()
                } else {
                    self.seen.get(&(address, pgn.raw()))
                };
                Ok(s.map(|s| s.data.clone()).unwrap_or_default())
            }
            Some(Err(e)) => Err(e),
            None => Err(J1939Error::NoAnswer { pgn, address }),
        }
    }

    /// Requests `pgn` from `address` and returns its data (SAE J1939-21 §5.4.2). DM3 and
    /// DM11 are refused here: use [`J1939Tool::clear`].
    pub fn request(&mut self, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939Error> {
        let frame = match request::request(pgn, TOOL_ADDRESS, address) {
            Ok(f) => f,
            Err(_) => {
                return Err(J1939Error::Refused {
                    pgn,
                    address,
                    control: AckControl::AccessDenied,
                });
            }
        };
        self.ask(frame, pgn, address)
    }

    /// Asks every node to claim its address again and listens `d` (SAE J1939-81 §4.4.1).
    pub fn discover(&mut self, d: Duration) -> Result<Vec<(Address, Option<Name>)>, LinkError> {
        if let Ok(f) = request::request(Pgn::ADDRESS_CLAIMED, TOOL_ADDRESS, GLOBAL) {
            self.link.send(&f)?;
        }
        self.listen(d)?;
        Ok(self.sources())
    }

    /// Clears the active (DM11) or previously active (DM3) codes of `address`, with the
    /// user's confirmation, and waits for its acknowledgement.
    pub fn clear(
        &mut self,
        kind: ClearKind,
        confirm: ClearConfirmation,
        address: Address,
    ) -> Result<(), J1939Error> {
        let (frame, pgn) = match kind {
            ClearKind::Active => (
                request::clear_active(confirm, TOOL_ADDRESS, address),
                Pgn::DM11,
            ),
            ClearKind::PreviouslyActive => (
                request::clear_previously_active(confirm, TOOL_ADDRESS, address),
                Pgn::DM3,
            ),
        };
        let since = self.link.now();
        self.link.send(&frame)?;
        let end = since + ANSWER_TIMEOUT;
        let mut result = None;
        self.listen_until(end, |t| {
            result = t
                .acks
                .iter()
                .rev()
                .take_while(|(at, _, _)| *at >= since)
                .find(|(_, sa, a)| *sa == address && a.pgn == pgn)
                .map(|(_, _, a)| a.control);
            result.is_some()
        })?;
        match result {
            Some(AckControl::Ack) => Ok(()),
            Some(control) => Err(J1939Error::Refused {
                pgn,
                address,
                control,
            }),
            None => Err(J1939Error::NoAnswer { pgn, address }),
        }
    }
}
