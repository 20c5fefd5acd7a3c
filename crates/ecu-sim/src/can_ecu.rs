//! The CAN side of one simulated ECU: ISO 15765-2 segmentation of its responses (single
//! frame, first frame + consecutive frames paced by the tester's flow control), reception of
//! single-frame requests, DLC-8 padding (ISO 15765-4 §6.5.2.1), and frame-level faults.
//!
//! This is the ECU's own small ISO-TP sender; it will be replaced by the `obd-isotp` crate's
//! ECU-side helper once that lands.

use crate::fault::Faults;
use crate::rng::SimRng;
use crate::server::{Addressing, EcuKind};
use obd_wire::{CanFrame, CanId, Duration, Instant};
use std::collections::VecDeque;

/// ISO 15765-4 Table 3: N_Bs, the sender's wait for a flow control frame.
pub const N_BS: Duration = Duration::from_millis(75);
/// Padding byte of unused data bytes (ISO 15765-4 leaves the value open; 0xAA is common).
pub const PAD: u8 = 0xAA;
/// The ECU's own minimum gap before a consecutive frame after a flow control (N_Cs), µs.
pub const N_CS_MIN: Duration = Duration::from_micros(300);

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

#[derive(Clone, Debug)]
enum Tx {
    Idle,
    WaitFc {
        msg: Vec<u8>,
        offset: usize,
        sn: u8,
        deadline: Instant,
    },
    Sending {
        msg: Vec<u8>,
        offset: usize,
        sn: u8,
        bs: u8,
        sent_in_block: u8,
        stmin: Duration,
        ready: Instant,
    },
}

/// One ECU's CAN node.
#[derive(Clone, Debug)]
pub struct CanEcu {
    /// Which ECU this is.
    pub kind: EcuKind,
    /// Its identifiers.
    pub ids: CanIds,
    outbox: VecDeque<(Instant, Vec<u8>)>,
    tx: Tx,
}

/// A request the node has received, to be answered by the J1979 server.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Request {
    /// The J1979 request bytes.
    pub data: Vec<u8>,
    /// Functional or physical.
    pub addressing: Addressing,
}

/// ISO 15765-2 Table 14 STmin: 0x00-0x7F ms, 0xF1-0xF9 100-900 µs, reserved values are
/// treated as 0x7F (127 ms) by the sender.
pub fn stmin_duration(b: u8) -> Duration {
    match b {
        0x00..=0x7F => Duration::from_millis(b as u64),
        0xF1..=0xF9 => Duration::from_micros((b - 0xF0) as u64 * 100),
        _ => Duration::from_millis(127),
    }
}

fn frame(id: CanId, bytes: &[u8]) -> CanFrame {
    let mut d = [PAD; 8];
    d[..bytes.len().min(8)].copy_from_slice(&bytes[..bytes.len().min(8)]);
    CanFrame::new(id, &d).expect("8 bytes always fit a classic CAN frame")
}

impl CanEcu {
    /// An idle node for `ecu`.
    pub fn new(kind: EcuKind, extended: bool) -> Self {
        CanEcu {
            kind,
            ids: CanIds::of(kind, extended),
            outbox: VecDeque::new(),
            tx: Tx::Idle,
        }
    }

    /// Queue J1979 response messages to send at their ready times.
    pub fn queue(&mut self, msgs: Vec<(Instant, Vec<u8>)>) {
        self.outbox.extend(msgs);
    }

    /// True if nothing is queued or in progress.
    pub fn is_idle(&self) -> bool {
        self.outbox.is_empty() && matches!(self.tx, Tx::Idle)
    }

    /// A frame from the bus, ended at `now`. Returns a request to serve, if it was one.
    pub fn on_frame(&mut self, f: &CanFrame, now: Instant) -> Option<Request> {
        let d = f.data();
        let addressing = if f.id() == self.ids.functional {
            Addressing::Functional
        } else if f.id() == self.ids.physical {
            Addressing::Physical
        } else {
            return None;
        };
        let pci = *d.first()?;
        match pci >> 4 {
            // Single frame: SF_DL 1..=7 and within the DLC, else ignored (ISO 15765-2 §9.6.2).
            0 => {
                let len = (pci & 0x0F) as usize;
                if len == 0 || len > 7 || len + 1 > d.len() {
                    return None;
                }
                Some(Request {
                    data: d[1..=len].to_vec(),
                    addressing,
                })
            }
            // Flow control, only to the physical ID (ISO 15765-4 §6.5.3).
            3 if addressing == Addressing::Physical => {
                if let Tx::WaitFc {
                    msg,
                    offset,
                    sn,
                    deadline,
                } = &self.tx
                {
                    if now > *deadline || d.len() < 3 {
                        self.tx = Tx::Idle;
                        return None;
                    }
                    match pci & 0x0F {
                        0 => {
                            self.tx = Tx::Sending {
                                msg: msg.clone(),
                                offset: *offset,
                                sn: *sn,
                                bs: d[1],
                                sent_in_block: 0,
                                stmin: stmin_duration(d[2]),
                                ready: now + N_CS_MIN.max(stmin_duration(d[2])),
                            };
                        }
                        1 => {
                            if let Tx::WaitFc { deadline, .. } = &mut self.tx {
                                *deadline = now + N_BS;
                            }
                        }
                        _ => self.tx = Tx::Idle, // overflow or invalid: abort
                    }
                }
                None
            }
            _ => None,
        }
    }

    /// The next frame this node wants to send and from when, if any. Pure: call
    /// [`CanEcu::sent`] once the bus has transmitted it.
    pub fn next_frame(&mut self, now: Instant) -> Option<(Instant, CanFrame)> {
        if let Tx::WaitFc { deadline, .. } = self.tx {
            if now > deadline {
                self.tx = Tx::Idle; // N_Bs expired: the transfer is abandoned
            }
        }
        match &self.tx {
            Tx::Idle => {
                let (ready, msg) = self.outbox.front()?;
                let f = if msg.len() <= 7 {
                    let mut b = vec![msg.len() as u8];
                    b.extend(msg);
                    frame(self.ids.response, &b)
                } else {
                    let n = msg.len().min(0xFFF);
                    let mut b = vec![0x10 | (n >> 8) as u8, n as u8];
                    b.extend(&msg[..6]);
                    frame(self.ids.response, &b)
                };
                Some((*ready, f))
            }
            Tx::WaitFc { .. } => None,
            Tx::Sending {
                msg,
                offset,
                sn,
                ready,
                ..
            } => {
                let end = (*offset + 7).min(msg.len());
                let mut b = vec![0x20 | sn];
                b.extend(&msg[*offset..end]);
                Some((*ready, frame(self.ids.response, &b)))
            }
        }
    }

    /// The frame from [`CanEcu::next_frame`] finished transmitting at `end`.
    pub fn sent(&mut self, end: Instant, faults: &Faults) {
        match &mut self.tx {
            Tx::Idle => {
                if let Some((_, msg)) = self.outbox.pop_front() {
                    if msg.len() > 7 {
                        self.tx = Tx::WaitFc {
                            msg,
                            offset: 6,
                            sn: 1,
                            deadline: end + N_BS,
                        };
                    }
                }
            }
            Tx::WaitFc { .. } => {}
            Tx::Sending {
                msg,
                offset,
                sn,
                bs,
                sent_in_block,
                stmin,
                ready,
            } => {
                *offset += 7;
                let step = if faults.wrong_sequence && faults.applies(self.kind) {
                    2
                } else {
                    1
                };
                *sn = (*sn + step) & 0x0F;
                *sent_in_block = sent_in_block.saturating_add(1);
                if *offset >= msg.len() {
                    self.tx = Tx::Idle;
                } else if *bs != 0 && *sent_in_block >= *bs {
                    self.tx = Tx::WaitFc {
                        msg: std::mem::take(msg),
                        offset: *offset,
                        sn: *sn,
                        deadline: end + N_BS,
                    };
                } else {
                    *ready = end + *stmin;
                }
            }
        }
    }
}

/// Apply frame faults to an outgoing frame: `None` if dropped, else possibly corrupted.
pub fn damage(f: CanFrame, faults: &Faults, ecu: EcuKind, rng: &mut SimRng) -> Option<CanFrame> {
    if !faults.applies(ecu) {
        return Some(f);
    }
    if faults.drop_rate > 0.0 && rng.chance(faults.drop_rate) {
        return None;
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

    #[test]
    fn stmin_codes() {
        assert_eq!(stmin_duration(0x14), Duration::from_millis(20));
        assert_eq!(stmin_duration(0xF3), Duration::from_micros(300));
        assert_eq!(stmin_duration(0x80), Duration::from_millis(127));
        assert_eq!(stmin_duration(0xFA), Duration::from_millis(127));
    }

    #[test]
    fn segments_a_vin_with_flow_control() {
        let mut n = CanEcu::new(EcuKind::Engine, false);
        let msg: Vec<u8> = (0..20).collect();
        n.queue(vec![(Instant(1000), msg.clone())]);
        let (t, ff) = n.next_frame(Instant(0)).unwrap();
        assert_eq!(t, Instant(1000));
        assert_eq!(ff.data(), &[0x10, 20, 0, 1, 2, 3, 4, 5]);
        n.sent(Instant(1200), &Faults::default());
        assert!(n.next_frame(Instant(1300)).is_none());
        let fc = CanFrame::new(CanId::Standard(0x7E0), &[0x30, 0, 0, 0, 0, 0, 0, 0]).unwrap();
        assert_eq!(n.on_frame(&fc, Instant(2000)), None);
        let (_, cf1) = n.next_frame(Instant(2000)).unwrap();
        assert_eq!(cf1.data(), &[0x21, 6, 7, 8, 9, 10, 11, 12]);
        n.sent(Instant(2300), &Faults::default());
        let (_, cf2) = n.next_frame(Instant(2300)).unwrap();
        assert_eq!(cf2.data(), &[0x22, 13, 14, 15, 16, 17, 18, 19]);
        n.sent(Instant(2600), &Faults::default());
        assert!(n.is_idle());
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
    }
}
