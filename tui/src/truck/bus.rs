//! The way to a J1939 truck, whatever carries it ([`TruckBus`]): a raw CAN link with obdkit's
//! own J1939 tool session (`backends::j1939_tool`: SocketCAN, SLCAN, the simulated truck's
//! bus), or an ELM327 on protocol A (`elm327::blocking::j1939`, [`ElmTruck`]). The reader
//! ([`super::reader::Truck`]) and the screens work on either.

use std::collections::BTreeMap;
use std::io::{Read, Write};

use backends::can_link::{CanLink, LinkError};
use backends::j1939_tool::{ClearKind, J1939Error, J1939Tool};
use elm327::blocking::j1939::{J1939DriverError, J1939Session};
use obd_j1939::address_claim::Name;
use obd_j1939::{Address, ClearConfirmation, Pgn};
use obd_wire::{Duration, Instant};

/// What reading a truck needs: address discovery (SAE J1939-81 §4.4.1), PGN requests
/// (SAE J1939-21 §5.4.2), current broadcasts, and the DM11 / DM3 clears behind the core's
/// [`ClearConfirmation`] (SAE J1939-73 §5.7.3, §5.7.11). Every call is bounded in time.
pub trait TruckBus {
    /// The nodes that claim an address when asked or are heard within `window`.
    fn discover(&mut self, window: Duration) -> Result<Vec<(Address, Option<Name>)>, J1939Error>;

    /// `pgn` requested from `address`: its data, or why not.
    fn request(&mut self, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939Error>;

    /// The current broadcast of each of `pgns` from `address`: one heard within `fresh`,
    /// waiting `wait` at most for those missing (`None`: none came).
    fn broadcasts(
        &mut self,
        pgns: &[Pgn],
        address: Address,
        fresh: Duration,
        wait: Duration,
    ) -> Result<Vec<Option<Vec<u8>>>, J1939Error>;

    /// Clears the active (DM11) or previously active (DM3) codes of `address` and waits for
    /// its acknowledgement.
    fn clear(
        &mut self,
        kind: ClearKind,
        confirm: ClearConfirmation,
        address: Address,
    ) -> Result<(), J1939Error>;
}

fn age(now: Instant, at: Instant) -> u64 {
    now.as_micros().saturating_sub(at.as_micros())
}

impl<L: CanLink> TruckBus for J1939Tool<L> {
    fn discover(&mut self, window: Duration) -> Result<Vec<(Address, Option<Name>)>, J1939Error> {
        J1939Tool::discover(self, window).map_err(J1939Error::Link)
    }

    fn request(&mut self, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939Error> {
        J1939Tool::request(self, pgn, address)
    }

    fn broadcasts(
        &mut self,
        pgns: &[Pgn],
        address: Address,
        fresh: Duration,
        wait: Duration,
    ) -> Result<Vec<Option<Vec<u8>>>, J1939Error> {
        fn current<L: CanLink>(
            t: &J1939Tool<L>,
            address: Address,
            p: Pgn,
            fresh: Duration,
        ) -> Option<&backends::j1939_tool::Seen> {
            t.latest(address, p)
                .filter(|s| age(t.now(), s.at) <= fresh.as_micros())
        }
        if pgns
            .iter()
            .any(|p| current(self, address, *p, fresh).is_none())
        {
            let end = self.now() + wait;
            self.listen_until(end, |t| {
                pgns.iter()
                    .all(|p| current(t, address, *p, fresh).is_some())
            })?;
        }
        Ok(pgns
            .iter()
            .map(|p| current(self, address, *p, fresh).map(|s| s.data.clone()))
            .collect())
    }

    fn clear(
        &mut self,
        kind: ClearKind,
        confirm: ClearConfirmation,
        address: Address,
    ) -> Result<(), J1939Error> {
        J1939Tool::clear(self, kind, confirm, address)
    }
}

/// How long [`ElmTruck`] listens with `AT MA` before reading broadcasts.
pub const LISTEN: Duration = Duration::from_millis(120);
/// The most (source, PGN) broadcasts [`ElmTruck`] keeps.
pub const KEEP: usize = 256;

/// A J1939 truck through an ELM327 on protocol A: requests as `00FECA1` with `AT SH EA dd
/// F9`, broadcasts heard by `AT MA` for [`LISTEN`] or else by `AT MP hhhh 1` (kept for
/// `fresh`), discovery by a global request for address claims and `AT MA` (ELM327 data
/// sheet, "Using J1939").
pub struct ElmTruck<L> {
    session: J1939Session<L>,
    heard: BTreeMap<(Address, u32), (Instant, Vec<u8>)>,
}

impl<L: Read + Write> ElmTruck<L> {
    /// The truck behind `session`.
    pub fn new(session: J1939Session<L>) -> Self {
        ElmTruck {
            session,
            heard: BTreeMap::new(),
        }
    }
}

/// An ELM327 J1939 failure in the words of the direct path's [`J1939Error`].
pub fn elm_error(e: J1939DriverError) -> J1939Error {
    match e {
        J1939DriverError::NoAnswer { pgn, address } => J1939Error::NoAnswer { pgn, address },
        J1939DriverError::Refused {
            pgn,
            address,
            control,
        } => J1939Error::Refused {
            pgn,
            address,
            control,
        },
        J1939DriverError::Transport(t) => J1939Error::Transport(t),
        J1939DriverError::Driver(elm327::blocking::DriverError::Disconnected) => {
            J1939Error::Link(LinkError::Disconnected("the ELM327 link closed".into()))
        }
        other => J1939Error::Link(LinkError::Io(format!("ELM327: {other}"))),
    }
}

impl<L: Read + Write> TruckBus for ElmTruck<L> {
    fn discover(&mut self, window: Duration) -> Result<Vec<(Address, Option<Name>)>, J1939Error> {
        self.session.discover(window).map_err(elm_error)
    }

    fn request(&mut self, pgn: Pgn, address: Address) -> Result<Vec<u8>, J1939Error> {
        self.session.request(pgn, address).map_err(elm_error)
    }

    fn broadcasts(
        &mut self,
        pgns: &[Pgn],
        address: Address,
        fresh: Duration,
        wait: Duration,
    ) -> Result<Vec<Option<Vec<u8>>>, J1939Error> {
        let end = self.session.now() + wait;
        // A short `AT MA` first: every broadcast heard in it is current (the fast ones, EEC1
        // every 20 ms, always are); `AT MP` only for what is still missing.
        let text = self
            .session
            .monitor_for(&elm327::at::AtCommand::MonitorAll, LISTEN)
            .map_err(elm_error)?;
        let at = self.session.now();
        for m in elm327::blocking::j1939::parse_reply(&text).messages {
            if self.heard.len() < KEEP || self.heard.contains_key(&(m.source, m.pgn.raw())) {
                self.heard.insert((m.source, m.pgn.raw()), (at, m.data));
            }
        }
        let mut out = Vec::with_capacity(pgns.len());
        for p in pgns {
            let key = (address, p.raw());
            let now = self.session.now();
            let kept = self
                .heard
                .get(&key)
                .filter(|(at, _)| age(now, *at) <= fresh.as_micros())
                .map(|(_, d)| d.clone());
            if kept.is_some() || now >= end {
                out.push(kept);
                continue;
            }
            match self.session.broadcast(*p, address, end - now) {
                Ok(d) => {
                    self.heard.insert(key, (self.session.now(), d.clone()));
                    out.push(Some(d));
                }
                Err(J1939DriverError::NoAnswer { .. }) => out.push(None),
                Err(e) => return Err(elm_error(e)),
            }
        }
        Ok(out)
    }

    fn clear(
        &mut self,
        kind: ClearKind,
        confirm: ClearConfirmation,
        address: Address,
    ) -> Result<(), J1939Error> {
        self.heard.clear();
        self.session
            .clear(kind == ClearKind::Active, confirm, address)
            .map_err(elm_error)
    }
}
