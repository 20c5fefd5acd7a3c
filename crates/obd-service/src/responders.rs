//! Which ECUs will answer a service 01 request, learned from the session's own traffic, so
//! a transport can end the request as soon as they all answered instead of waiting out the
//! response window (P2CAN on ISO 15765-4, the ELM327's `AT ST` timeout; the ELM327 data
//! sheet's response-count digit, `01 0C 1`, is the adapter-side form of the same idea).
//!
//! Two sources, the first preferred:
//! - **Discovery**: the supported-PID answers (`01 00`, `01 20`, ... `01 E0`; SAE J1979 /
//!   ISO 15031-5 "PIDs supported") each ECU gave. An ECU answers a functional service 01
//!   request when it supports at least one PID of it and stays silent otherwise (SAE J1979
//!   §6.1: a request with several PIDs is answered with the supported ones only), so the
//!   responders of `01 p1 .. pn` are the ECUs whose bitmaps hold any of `p1 .. pn`. Every
//!   OBD ECU answers `01 00`.
//! - **The last answer** to the same request bytes, when discovery cannot tell (a PID in a
//!   range an ECU's bitmaps did not cover).
//!
//! A prediction only shortens waits: a transport still waits the full window when an
//! expected ECU stays silent, and it collects every answer that arrives before the
//! expected ones are complete. Replies from ECUs the transport cannot name
//! ([`EcuId::Unknown`], an ELM327 with headers off) teach nothing.

use std::collections::{BTreeMap, BTreeSet};
use std::vec::Vec;

use crate::bitmap::SupportedSet;
use crate::transport::{EcuId, EcuReply};

/// Requests whose responders are remembered at most (the oldest are not replaced: a
/// session reads a bounded set of PID groups).
pub const MAX_LEARNED: usize = 256;

/// What one ECU's supported-PID answers said.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Ranges {
    set: SupportedSet,
    /// Which of the eight ranges (00, 20, ... E0) the ECU answered.
    known: u8,
}

impl Ranges {
    /// `Some(true/false)` when this ECU's answers decide whether it supports `pid`.
    fn supports(&self, pid: u8) -> Option<bool> {
        if pid == 0 {
            return Some(true);
        }
        let range = (pid - 1) / 0x20;
        if self.known & (1 << range) != 0 {
            return Some(self.set.contains(pid));
        }
        // The previous range's last bit announces this range; clear = nothing here.
        let prev = range.checked_sub(1)?;
        if self.known & (1 << prev) != 0 && !self.set.next_range_supported(prev * 0x20) {
            return Some(false);
        }
        None
    }
}

/// The responders of service 01 requests seen so far in one session.
#[derive(Clone, Debug, Default)]
pub struct Responders {
    ranges: BTreeMap<EcuId, Ranges>,
    learned: BTreeMap<Vec<u8>, BTreeSet<EcuId>>,
}

fn is_range_request(req: &[u8]) -> Option<u8> {
    match req {
        [0x01, base] if base % 0x20 == 0 => Some(*base),
        _ => None,
    }
}

impl Responders {
    /// Nothing known yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forget everything (a new session: the adapter was reset, another vehicle).
    pub fn clear(&mut self) {
        self.ranges.clear();
        self.learned.clear();
    }

    /// Learn from one completed request and every reply it got.
    pub fn observe(&mut self, req: &[u8], replies: &[EcuReply]) {
        if req.first() != Some(&0x01)
            || replies.is_empty()
            || replies.iter().any(|r| r.ecu == EcuId::Unknown)
        {
            return;
        }
        if let Some(base) = is_range_request(req) {
            for r in replies {
                if let [0x41, b, a0, a1, a2, a3, ..] = r.data[..] {
                    if b == base {
                        let e = self.ranges.entry(r.ecu).or_default();
                        e.set.add_range(base, [a0, a1, a2, a3]);
                        e.known |= 1 << (base / 0x20);
                    }
                }
            }
        }
        let ecus: BTreeSet<EcuId> = replies.iter().map(|r| r.ecu).collect();
        if self.learned.len() < MAX_LEARNED || self.learned.contains_key(req) {
            self.learned.insert(req.to_vec(), ecus);
        }
    }

    /// The ECUs expected to answer `req`, when known: from discovery if every known ECU's
    /// bitmaps decide every PID of the request, else the responders of the last identical
    /// request. `None` for other services, unknown requests, or when no ECU supports any
    /// of the PIDs (that request ends with "no data" after the full window anyway).
    pub fn expected(&self, req: &[u8]) -> Option<BTreeSet<EcuId>> {
        if req.first() != Some(&0x01) || req.len() < 2 {
            return None;
        }
        self.by_discovery(&req[1..])
            .or_else(|| self.learned.get(req).cloned())
            .filter(|s| !s.is_empty())
    }

    fn by_discovery(&self, pids: &[u8]) -> Option<BTreeSet<EcuId>> {
        if !self.ranges.values().any(|r| r.known & 1 != 0) {
            return None;
        }
        let mut out = BTreeSet::new();
        for (ecu, r) in &self.ranges {
            let mut any = false;
            for &p in pids {
                any |= r.supports(p)?;
            }
            if any {
                out.insert(*ecu);
            }
        }
        Some(out)
    }

    /// How many ECUs are expected to answer `req` ([`Responders::expected`]'s size).
    pub fn expected_count(&self, req: &[u8]) -> Option<usize> {
        self.expected(req).map(|s| s.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_wire::CanId;
    use std::vec;

    fn ecu(id: u16) -> EcuId {
        EcuId::Can(CanId::Standard(id))
    }

    fn reply(id: u16, data: &[u8]) -> EcuReply {
        EcuReply {
            ecu: ecu(id),
            data: data.to_vec(),
        }
    }

    /// Engine: 01-20 with 04 05 0C 0D 0F 11 and range 20 announced; 21-40 with nothing but
    /// 40 clear. Transmission: 0D only, no further range.
    fn discovered() -> Responders {
        let mut r = Responders::new();
        r.observe(
            &[0x01, 0x00],
            &[
                reply(0x7E8, &[0x41, 0x00, 0x18, 0x1A, 0x80, 0x01]),
                reply(0x7E9, &[0x41, 0x00, 0x00, 0x08, 0x00, 0x00]),
            ],
        );
        r.observe(
            &[0x01, 0x20],
            &[reply(0x7E8, &[0x41, 0x20, 0x80, 0x00, 0x00, 0x00])],
        );
        r
    }

    #[test]
    fn discovery_names_the_ecus_that_support_any_requested_pid() {
        let r = discovered();
        assert_eq!(
            r.expected(&[0x01, 0x0C, 0x0D, 0x05]),
            Some([ecu(0x7E8), ecu(0x7E9)].into())
        );
        assert_eq!(r.expected(&[0x01, 0x0C]), Some([ecu(0x7E8)].into()));
        assert_eq!(
            r.expected(&[0x01, 0x0D]),
            Some([ecu(0x7E8), ecu(0x7E9)].into())
        );
        // PID 21 is in the engine's range 20; the transmission announced no range 20.
        assert_eq!(r.expected(&[0x01, 0x21]), Some([ecu(0x7E8)].into()));
        // Nobody has PID 02: no prediction.
        assert_eq!(r.expected(&[0x01, 0x02]), None);
        // PID 00: every ECU.
        assert_eq!(r.expected_count(&[0x01, 0x00]), Some(2));
        // Range 40 was not announced by anyone: nobody answers, no prediction.
        assert_eq!(r.expected(&[0x01, 0x42]), None);
        // Not service 01.
        assert_eq!(r.expected(&[0x09, 0x02]), None);
    }

    #[test]
    fn an_undecided_range_falls_back_to_the_last_answer() {
        let mut r = Responders::new();
        r.observe(
            &[0x01, 0x00],
            &[reply(0x7E8, &[0x41, 0x00, 0x00, 0x00, 0x00, 0x01])],
        );
        // Range 20 announced but never asked: undecided.
        assert_eq!(r.expected(&[0x01, 0x21]), None);
        r.observe(&[0x01, 0x21], &[reply(0x7E8, &[0x41, 0x21, 0x00, 0x10])]);
        assert_eq!(r.expected(&[0x01, 0x21]), Some([ecu(0x7E8)].into()));
    }

    #[test]
    fn unnamed_replies_teach_nothing() {
        let mut r = Responders::new();
        r.observe(
            &[0x01, 0x0C],
            &[EcuReply {
                ecu: EcuId::Unknown,
                data: vec![0x41, 0x0C, 0x1A, 0xF8],
            }],
        );
        assert_eq!(r.expected(&[0x01, 0x0C]), None);
        let mut d = discovered();
        d.clear();
        assert_eq!(d.expected(&[0x01, 0x0C]), None);
    }
}
