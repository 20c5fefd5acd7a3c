//! The CAN side of one simulated ECU, on the `obd-isotp` ECU-side core
//! ([`obd_isotp::EcuEndpoint`]): single-frame requests on the functional and physical IDs,
//! responses segmented into FF + CF paced by the tester's flow control (BS, STmin, N_Bs),
//! DLC-8 padding with 0xAA (ISO 15765-2 §9.6, ISO 15765-4 §6.5.2.1). This module only
//! schedules: it holds the J1979 answers until their ready time and stages the core's next
//! frame for the bus's arbitration.

use crate::fault::Faults;
use crate::rng::SimRng;
use crate::server::{Addressing, EcuKind};
use obd_isotp::{Config, EcuEndpoint, Event, SendError};
use obd_wire::{CanFrame, CanId, Instant};
use std::collections::VecDeque;

/// Largest response (ISO-TP 12-bit first-frame length).
pub const MAX_RESPONSE: usize = 4095;

/// CAN identifiers of one ECU (ISO 15765-4 §6.3.2 11-bit, §6.3.3 29-bit normal fixed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanIds {
    /// Functional request ID (7DF / 18DB33F1).
    pub functional: CanId,
    /// Physical request ID (7E0 + n / 18DAxxF1).
    pub physical: CanId,
    /// Response ID (7E8 + n / 18DAF1xx).
    pub response: CanId,
}

impl CanIds {
    /// The IDs of `ecu` for 11-bit or 29-bit addressing.
    pub fn of(ecu: EcuKind, extended: bool) -> Self {
        if extended {
            let a = ecu.address() as u32;
            CanIds {
                functional: CanId::Extended(0x18DB_33F1),
                physical: CanId::Extended(0x18DA_00F1 | a << 8),
                response: CanId::Extended(0x18DA_F100 | a),
            }
        } else {
            CanIds {
                functional: CanId::Standard(0x7DF),
                physical: CanId::Standard(ecu.can11_request()),
                response: CanId::Standard(ecu.can11_response()),
            }
        }
    }
}

/// A request the node has received, to be answered by the J1979 server.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Request {
    /// The J1979 request bytes.
    pub data: Vec<u8>,
    /// Functional or physical.
    pub addressing: Addressing,
}

/// One ECU's CAN node.
pub struct CanEcu {
    /// Which ECU this is.
    pub kind: EcuKind,
    /// Its identifiers.
    pub ids: CanIds,
    endpoint: Box<EcuEndpoint<MAX_RESPONSE>>,
    outbox: VecDeque<(Instant, Vec<u8>)>,
    staged: Option<(Instant, CanFrame)>,
    tx_busy: bool,
}

impl core::fmt::Debug for CanEcu {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CanEcu")
            .field("kind", &self.kind)
            .field("queued", &self.outbox.len())
            .field("tx_busy", &self.tx_busy)
            .finish()
    }
}

impl CanEcu {
    /// An idle node for `ecu`.
    pub fn new(kind: EcuKind, extended: bool) -> Self {
        let addressing = if extended {
            obd_isotp::Addressing::Extended29
        } else {
            obd_isotp::Addressing::Standard11
        };
        // Transmit confirmation on: STmin counts from the end of each frame on the bus.
        let config = Config {
            tx_confirm: true,
            ..Config::OBD
        };
        // obd-isotp numbers 11-bit ECUs by index (7E0 + n), 29-bit ones by address.
        let n = if extended {
            kind.address()
        } else {
            kind_index(kind)
        };
        let endpoint = EcuEndpoint::new(config, addressing, n)
            .expect("indices 0-5 and every 29-bit address have OBD identifiers");
        CanEcu {
            kind,
            ids: CanIds::of(kind, extended),
            endpoint: Box::new(endpoint),
            outbox: VecDeque::new(),
            staged: None,
            tx_busy: false,
        }
    }

    /// Queue J1979 response messages to send at their ready times.
    pub fn queue(&mut self, msgs: Vec<(Instant, Vec<u8>)>) {
        self.outbox.extend(msgs);
    }

    /// True if nothing is queued or in progress.
    pub fn is_idle(&self) -> bool {
        self.outbox.is_empty() && !self.tx_busy && self.staged.is_none()
    }

    fn drain(&mut self) -> bool {
        let mut received = false;
        while let Some(ev) = self.endpoint.next_event() {
            match ev {
                Event::Received { .. } => received = true,
                Event::Sent | Event::Error(_) => self.tx_busy = false,
                _ => {}
            }
        }
        received
    }

    /// A frame from the bus, ended at `now`. Returns a request to serve, if one completed.
    pub fn on_frame(&mut self, f: &CanFrame, now: Instant) -> Option<Request> {
        let addressing = if f.id() == self.ids.functional {
            Addressing::Functional
        } else if f.id() == self.ids.physical {
            Addressing::Physical
        } else {
            return None;
        };
        self.endpoint.on_frame(now, f);
        if !self.drain() {
            return None;
        }
        let data = self.endpoint.request()?.to_vec();
        Some(Request { data, addressing })
    }

    /// When this node next needs to act (a timer of the core, or a queued answer coming
    /// due), unless a frame is already staged.
    pub fn next_time(&self) -> Option<Instant> {
        if self.staged.is_some() {
            return None;
        }
        let due = self
            .outbox
            .front()
            .filter(|_| !self.tx_busy)
            .map(|(t, _)| *t);
        match (due, self.endpoint.next_deadline()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Act at `t`: start a due answer, run the core's timers, stage its next frame.
    pub fn act(&mut self, t: Instant) {
        if !self.tx_busy {
            if let Some((ready, msg)) = self.outbox.front() {
                if *ready <= t {
                    match self.endpoint.respond(msg) {
                        Ok(()) => {
                            self.tx_busy = true;
                            self.outbox.pop_front();
                        }
                        Err(SendError::Busy) => self.tx_busy = true,
                        Err(_) => {
                            self.outbox.pop_front();
                        }
                    }
                }
            }
        }
        if self.staged.is_none() {
            if let Some(f) = self.endpoint.poll(t) {
                self.staged = Some((t, f));
            }
        }
        self.drain();
    }

    /// The staged frame and the time it became ready.
    pub fn staged(&self) -> Option<(Instant, CanFrame)> {
        self.staged
    }

    /// The staged frame finished transmitting at `end`.
    pub fn sent(&mut self, end: Instant) {
        self.staged = None;
        self.endpoint.on_tx_done(end);
        self.drain();
    }
}

fn kind_index(kind: EcuKind) -> u8 {
    kind.can11_index()
}

/// Apply frame faults to an outgoing frame: `None` if dropped, else possibly corrupted.
pub fn damage(f: CanFrame, faults: &Faults, ecu: EcuKind, rng: &mut SimRng) -> Option<CanFrame> {
    if !faults.applies(ecu) {
        return Some(f);
    }
    if faults.drop_rate > 0.0 && rng.chance(faults.drop_rate) {
        return None;
    }
    let d = f.data();
    if faults.wrong_sequence && d.first().is_some_and(|p| p >> 4 == 2) {
        // A consecutive frame whose sequence number skips one (ISO 15765-2 §9.6.4.3).
        let mut d = d.to_vec();
        d[0] = 0x20 | (d[0].wrapping_add(1) & 0x0F);
        return CanFrame::new(f.id(), &d).ok();
    }
    if faults.corrupt_rate > 0.0 && rng.chance(faults.corrupt_rate) {
        let mut d = f.data().to_vec();
        let i = rng.range_u64(0, d.len().saturating_sub(1) as u64) as usize;
        if let Some(b) = d.get_mut(i) {
            *b ^= 1 << rng.range_u64(0, 7);
        }
        return CanFrame::new(f.id(), &d).ok();
    }
    Some(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_follow_iso_15765_4() {
        let e = CanIds::of(EcuKind::Engine, false);
        assert_eq!(e.physical, CanId::Standard(0x7E0));
        assert_eq!(e.response, CanId::Standard(0x7E8));
        let t = CanIds::of(EcuKind::Transmission, true);
        assert_eq!(t.physical, CanId::Extended(0x18DA_18F1));
        assert_eq!(t.response, CanId::Extended(0x18DA_F118));
        assert_eq!(t.functional, CanId::Extended(0x18DB_33F1));
    }

    fn act_until_staged(n: &mut CanEcu) -> (Instant, CanFrame) {
        for _ in 0..10 {
            if let Some(s) = n.staged() {
                return s;
            }
            let t = n.next_time().expect("node has something to do");
            n.act(t);
        }
        panic!("nothing staged")
    }

    #[test]
    fn segments_a_vin_with_flow_control() {
        for ext in [false, true] {
            let mut n = CanEcu::new(EcuKind::Transmission, ext);
            let msg: Vec<u8> = (0..20).collect();
            n.queue(vec![(Instant(1000), msg.clone())]);
            assert_eq!(n.next_time(), Some(Instant(1000)));
            let (t, ff) = act_until_staged(&mut n);
            assert_eq!(t, Instant(1000));
            assert_eq!(ff.id(), n.ids.response);
            assert_eq!(ff.data(), &[0x10, 20, 0, 1, 2, 3, 4, 5]);
            n.sent(Instant(1200));
            // Waiting for FC: only the N_Bs timer is pending.
            assert!(n.staged().is_none());
            let fc = CanFrame::new(n.ids.physical, &[0x30, 0, 0, 0, 0, 0, 0, 0]).unwrap();
            assert_eq!(n.on_frame(&fc, Instant(2000)), None);
            let (_, cf1) = act_until_staged(&mut n);
            assert_eq!(cf1.data(), &[0x21, 6, 7, 8, 9, 10, 11, 12]);
            n.sent(Instant(2300));
            let (_, cf2) = act_until_staged(&mut n);
            assert_eq!(cf2.data(), &[0x22, 13, 14, 15, 16, 17, 18, 19]);
            n.sent(Instant(2600));
            assert!(n.is_idle(), "{n:?}");
        }
    }

    #[test]
    fn requests_are_parsed_and_bad_pci_ignored() {
        let mut n = CanEcu::new(EcuKind::Engine, false);
        let f = CanFrame::new(CanId::Standard(0x7DF), &[0x02, 0x01, 0x00, 0, 0, 0, 0, 0]).unwrap();
        let r = n.on_frame(&f, Instant(0)).unwrap();
        assert_eq!(r.data, vec![0x01, 0x00]);
        assert_eq!(r.addressing, Addressing::Functional);
        for bad in [
            [0x00u8; 8],
            [0x08, 1, 2, 3, 4, 5, 6, 7],
            [0x10, 0x20, 1, 2, 3, 4, 5, 6],
        ] {
            let f = CanFrame::new(CanId::Standard(0x7DF), &bad).unwrap();
            assert!(n.on_frame(&f, Instant(0)).is_none());
        }
        let other = CanFrame::new(CanId::Standard(0x7E1), &[0x02, 0x01, 0x00]).unwrap();
        assert!(n.on_frame(&other, Instant(0)).is_none());
        let phys =
            CanFrame::new(CanId::Standard(0x7E0), &[0x02, 0x09, 0x02, 0, 0, 0, 0, 0]).unwrap();
        assert_eq!(
            n.on_frame(&phys, Instant(0)).unwrap().addressing,
            Addressing::Physical
        );
    }

    #[test]
    fn wrong_sequence_fault_skips_one() {
        let f = CanFrame::new(CanId::Standard(0x7E8), &[0x21, 1, 2, 3, 4, 5, 6, 7]).unwrap();
        let faults = Faults {
            wrong_sequence: true,
            ..Faults::default()
        };
        let mut rng = SimRng::new(1);
        let g = damage(f, &faults, EcuKind::Engine, &mut rng).unwrap();
        assert_eq!(g.data()[0], 0x22);
    }
}
