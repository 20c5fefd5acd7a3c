//! Services 03 / 07 / 0A responses: stored, pending and permanent DTCs
//! (ISO 15031-5 §6.3, §6.7, §6.10).
//!
//! * ISO 15765-4 (CAN): `43 N d1hi d1lo ... dNhi dNlo`, one message per ECU, `N` = count.
//! * K-line / J1850: `43 d1hi d1lo d2hi d2lo d3hi d3lo`, always three DTC slots per
//!   message, unused slots `00 00`, as many messages as needed. A message may also be cut
//!   short by an ECU; any whole number of pairs is accepted.

use crate::dtc::Dtc;
use crate::error::DecodeError;
use crate::framing::Framing;
use crate::nrc::expect_positive;
use crate::sid;

/// Which DTC memory to read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum DtcKind {
    /// Service 03: confirmed (stored) DTCs, the ones that light the MIL.
    Stored,
    /// Service 07: pending DTCs of the current or last driving cycle.
    Pending,
    /// Service 0A: permanent DTCs, which only the ECU itself can erase.
    Permanent,
}

impl DtcKind {
    /// The request service ID.
    pub const fn service(self) -> u8 {
        match self {
            DtcKind::Stored => sid::STORED_DTCS,
            DtcKind::Pending => sid::PENDING_DTCS,
            DtcKind::Permanent => sid::PERMANENT_DTCS,
        }
    }

    /// A short English name.
    pub const fn name(self) -> &'static str {
        match self {
            DtcKind::Stored => "stored",
            DtcKind::Pending => "pending",
            DtcKind::Permanent => "permanent",
        }
    }
}

/// The DTCs in one response message, in order. `00 00` slots (K-line padding) are skipped.
#[derive(Clone, Debug)]
pub struct DtcIter<'a> {
    pairs: core::slice::ChunksExact<'a, u8>,
    skip_zero: bool,
}

impl Iterator for DtcIter<'_> {
    type Item = Dtc;
    fn next(&mut self) -> Option<Dtc> {
        loop {
            let p = self.pairs.next()?;
            let d = Dtc::from_bytes(p[0], p[1]);
            if !(self.skip_zero && d.0 == 0) {
                return Some(d);
            }
        }
    }
}

/// Decode one service 03 / 07 / 0A response message.
///
/// On CAN the count byte must match the pairs that follow; trailing `00 00` pairs beyond
/// the count are tolerated (some ECUs pad), anything else is an error.
pub fn dtcs(kind: DtcKind, framing: Framing, msg: &[u8]) -> Result<DtcIter<'_>, DecodeError> {
    let rest = expect_positive(msg, kind.service())?;
    match framing {
        Framing::Can => {
            let (&count, pairs) = rest.split_first().ok_or(DecodeError::TooShort {
                needed: 2,
                found: msg.len(),
            })?;
            let count = count as usize;
            let found = pairs.len() / 2;
            if pairs.len() % 2 != 0 {
                return Err(DecodeError::TrailingBytes { count: 1 });
            }
            if found < count {
                return Err(DecodeError::CountMismatch {
                    declared: count,
                    found,
                });
            }
            let (used, extra) = pairs.split_at(count * 2);
            if extra.iter().any(|&b| b != 0) {
                return Err(DecodeError::CountMismatch {
                    declared: count,
                    found,
                });
            }
            Ok(DtcIter {
                pairs: used.chunks_exact(2),
                skip_zero: false,
            })
        }
        Framing::KLine => {
            if rest.len() % 2 != 0 {
                return Err(DecodeError::TrailingBytes { count: 1 });
            }
            Ok(DtcIter {
                pairs: rest.chunks_exact(2),
                skip_zero: true,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    fn collect(kind: DtcKind, framing: Framing, msg: &[u8]) -> Result<Vec<Dtc>, DecodeError> {
        dtcs(kind, framing, msg).map(|it| it.collect())
    }

    #[test]
    fn can_count_form() {
        // 43 02 01 43 03 03: two stored DTCs P0143, P0303.
        assert_eq!(
            collect(
                DtcKind::Stored,
                Framing::Can,
                &[0x43, 0x02, 0x01, 0x43, 0x03, 0x03]
            ),
            Ok(std::vec![Dtc(0x0143), Dtc(0x0303)])
        );
        // 47 00: no pending DTCs.
        assert_eq!(
            collect(DtcKind::Pending, Framing::Can, &[0x47, 0x00]),
            Ok(Vec::new())
        );
        // 4A 01 C1 23 00 00: one permanent (U0123) with a zero pad pair.
        assert_eq!(
            collect(
                DtcKind::Permanent,
                Framing::Can,
                &[0x4A, 0x01, 0xC1, 0x23, 0, 0]
            ),
            Ok(std::vec![Dtc(0xC123)])
        );
        assert_eq!(
            collect(DtcKind::Stored, Framing::Can, &[0x43, 0x03, 0x01, 0x43]),
            Err(DecodeError::CountMismatch {
                declared: 3,
                found: 1
            })
        );
        assert_eq!(
            collect(
                DtcKind::Stored,
                Framing::Can,
                &[0x43, 0x01, 0x01, 0x43, 0x05]
            ),
            Err(DecodeError::TrailingBytes { count: 1 })
        );
        assert_eq!(
            collect(DtcKind::Stored, Framing::Can, &[0x43]),
            Err(DecodeError::TooShort {
                needed: 2,
                found: 1
            })
        );
    }

    #[test]
    fn kline_group_form() {
        // 43 01 43 03 03 00 00: P0143, P0303, padding.
        assert_eq!(
            collect(
                DtcKind::Stored,
                Framing::KLine,
                &[0x43, 0x01, 0x43, 0x03, 0x03, 0, 0]
            ),
            Ok(std::vec![Dtc(0x0143), Dtc(0x0303)])
        );
        // 43 00 00 00 00 00 00: no DTCs.
        assert_eq!(
            collect(DtcKind::Stored, Framing::KLine, &[0x43, 0, 0, 0, 0, 0, 0]),
            Ok(Vec::new())
        );
        // A pending response must not decode as stored.
        assert_eq!(
            collect(DtcKind::Stored, Framing::KLine, &[0x47, 0, 0, 0, 0, 0, 0]),
            Err(DecodeError::WrongService {
                expected: 0x43,
                found: 0x47
            })
        );
        assert_eq!(
            collect(DtcKind::Stored, Framing::KLine, &[0x7F, 0x03, 0x11])
                .map_err(|e| matches!(e, DecodeError::Negative(_))),
            Err(true)
        );
    }
}
