//! UDS response decoders (ISO 14229-1): one message in (response SID first), typed values or
//! a typed [`UdsError`] out. Negative responses `7F SID NRC` become [`UdsError::Negative`].

use crate::dtc::UdsDtc;
use crate::error::UdsError;
use crate::sid;
use crate::status::DtcStatus;

/// The bytes after the positive response SID of a response to request `service`
/// (ISO 14229-1 §8.2 positive, §8.3 negative response format).
pub fn positive(msg: &[u8], service: u8) -> Result<&[u8], UdsError> {
    let (&first, rest) = msg.split_first().ok_or(UdsError::Empty)?;
    if first == sid::NEGATIVE_RESPONSE {
        return crate::nrc::negative(msg)
            .map(|n| Err(UdsError::Negative(n)))
            .unwrap_or(Err(UdsError::TooShort {
                needed: 3,
                found: msg.len(),
            }));
    }
    let expected = service.wrapping_add(sid::POSITIVE_OFFSET);
    if first != expected {
        return Err(UdsError::WrongService {
            expected,
            found: first,
        });
    }
    Ok(rest)
}

fn need(rest: &[u8], n: usize, msg: &[u8]) -> Result<(), UdsError> {
    if rest.len() < n {
        return Err(UdsError::TooShort {
            needed: msg.len() - rest.len() + n,
            found: msg.len(),
        });
    }
    Ok(())
}

fn echo(expected: u16, found: u16) -> Result<(), UdsError> {
    if expected == found {
        Ok(())
    } else {
        Err(UdsError::WrongEcho { expected, found })
    }
}

/// Check a TesterPresent answer `7E 00` (ISO 14229-1 §9.6.3).
pub fn check_tester_present(msg: &[u8]) -> Result<(), UdsError> {
    let rest = positive(msg, sid::TESTER_PRESENT)?;
    need(rest, 1, msg)?;
    echo(0x00, rest[0] as u16 & 0x7F)
}

/// Check a DiagnosticSessionControl answer `50 01 [timing]` for the default session
/// (ISO 14229-1 §9.2.3).
pub fn check_default_session(msg: &[u8]) -> Result<(), UdsError> {
    let rest = positive(msg, sid::DIAGNOSTIC_SESSION_CONTROL)?;
    need(rest, 1, msg)?;
    echo(sid::DEFAULT_SESSION as u16, rest[0] as u16)
}

/// The data record of a ReadDataByIdentifier answer `62 DID data` for `did`
/// (ISO 14229-1 §10.2.3).
pub fn did_data(msg: &[u8], did: u16) -> Result<&[u8], UdsError> {
    let rest = positive(msg, sid::READ_DATA_BY_IDENTIFIER)?;
    need(rest, 2, msg)?;
    echo(did, u16::from_be_bytes([rest[0], rest[1]]))?;
    Ok(&rest[2..])
}

/// A reportDTCByStatusMask answer `59 02 availabilityMask (DTC[3] status)*`
/// (ISO 14229-1 §11.3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DtcList<'a> {
    /// DTCStatusAvailabilityMask: the status bits this ECU supports.
    pub availability: DtcStatus,
    records: &'a [u8],
}

impl<'a> DtcList<'a> {
    /// The DTCs and their status bytes, in the ECU's order.
    pub fn iter(&self) -> impl Iterator<Item = (UdsDtc, DtcStatus)> + 'a {
        self.records
            .chunks_exact(4)
            .map(|c| (UdsDtc::from_bytes([c[0], c[1], c[2]]), DtcStatus(c[3])))
    }

    /// How many DTCs the answer holds.
    pub fn len(&self) -> usize {
        self.records.len() / 4
    }

    /// True if the ECU reported none.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
}

/// Decode a reportDTCByStatusMask answer (ISO 14229-1 §11.3.3, sub-function 02).
pub fn dtcs_by_status(msg: &[u8]) -> Result<DtcList<'_>, UdsError> {
    let rest = positive(msg, sid::READ_DTC_INFORMATION)?;
    need(rest, 2, msg)?;
    echo(0x02, rest[0] as u16)?;
    let records = &rest[2..];
    if records.len() % 4 != 0 {
        return Err(UdsError::Ragged {
            left_over: records.len() % 4,
        });
    }
    Ok(DtcList {
        availability: DtcStatus(rest[1]),
        records,
    })
}

/// A ReadDTCInformation answer about one DTC: sub-function 04 (snapshot records) or 06
/// (extended data records), `59 sub DTC[3] status records...` (ISO 14229-1 §11.3.3).
///
/// The records' layout after their record number is the vehicle manufacturer's (snapshot:
/// number of identifiers, then DID + data whose length only the manufacturer's data
/// dictionary knows), so they are kept as bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DtcRecords<'a> {
    /// The DTC the answer is about.
    pub dtc: UdsDtc,
    /// Its status byte.
    pub status: DtcStatus,
    /// The record bytes (record number first); empty if the ECU has none stored.
    pub records: &'a [u8],
}

impl DtcRecords<'_> {
    /// For a snapshot (04) answer: the first record's number, its number of identifiers and
    /// its first data identifier, if the answer holds that much.
    pub fn first_snapshot(&self) -> Option<(u8, u8, u16)> {
        match self.records {
            [n, count, hi, lo, ..] => Some((*n, *count, u16::from_be_bytes([*hi, *lo]))),
            _ => None,
        }
    }
}

fn dtc_records(msg: &[u8], sub: u8, dtc: UdsDtc) -> Result<DtcRecords<'_>, UdsError> {
    let rest = positive(msg, sid::READ_DTC_INFORMATION)?;
    need(rest, 1, msg)?;
    echo(sub as u16, rest[0] as u16)?;
    need(rest, 5, msg)?;
    let got = UdsDtc::from_bytes([rest[1], rest[2], rest[3]]);
    if got != dtc {
        return Err(UdsError::WrongEcho {
            expected: (dtc.to_u32() & 0xFFFF) as u16,
            found: (got.to_u32() & 0xFFFF) as u16,
        });
    }
    Ok(DtcRecords {
        dtc: got,
        status: DtcStatus(rest[4]),
        records: &rest[5..],
    })
}

/// Decode a reportDTCSnapshotRecordByDTCNumber answer for `dtc` (sub-function 04).
pub fn snapshot(msg: &[u8], dtc: UdsDtc) -> Result<DtcRecords<'_>, UdsError> {
    dtc_records(msg, 0x04, dtc)
}

/// Decode a reportDTCExtDataRecordByDTCNumber answer for `dtc` (sub-function 06).
pub fn extended_data(msg: &[u8], dtc: UdsDtc) -> Result<DtcRecords<'_>, UdsError> {
    dtc_records(msg, 0x06, dtc)
}

/// Check a ClearDiagnosticInformation answer `54` (ISO 14229-1 §11.2.3).
pub fn check_clear(msg: &[u8]) -> Result<(), UdsError> {
    positive(msg, sid::CLEAR_DIAGNOSTIC_INFORMATION).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nrc::Nrc;

    #[test]
    fn did_answers_and_refusals() {
        assert_eq!(
            did_data(&[0x62, 0xF1, 0x90, b'W', b'0'], 0xF190),
            Ok(&b"W0"[..])
        );
        assert_eq!(
            did_data(&[0x62, 0xF1, 0x87, b'1'], 0xF190),
            Err(UdsError::WrongEcho {
                expected: 0xF190,
                found: 0xF187
            })
        );
        let e = did_data(&[0x7F, 0x22, 0x31], 0xF18C).unwrap_err();
        assert!(matches!(e, UdsError::Negative(n) if n.nrc == Nrc::RequestOutOfRange));
        assert_eq!(
            did_data(&[0x62, 0xF1], 0xF190),
            Err(UdsError::TooShort {
                needed: 3,
                found: 2
            })
        );
        assert_eq!(did_data(&[], 0xF190), Err(UdsError::Empty));
        assert!(matches!(
            did_data(&[0x7F, 0x22], 0xF190),
            Err(UdsError::TooShort { .. })
        ));
        assert!(matches!(
            did_data(&[0x50, 0x01], 0xF190),
            Err(UdsError::WrongService {
                expected: 0x62,
                found: 0x50
            })
        ));
        assert_eq!(check_tester_present(&[0x7E, 0x00]), Ok(()));
        assert!(check_tester_present(&[0x7E]).is_err());
        assert_eq!(
            check_default_session(&[0x50, 0x01, 0, 0x32, 1, 0xF4]),
            Ok(())
        );
        assert_eq!(check_clear(&[0x54]), Ok(()));
    }

    #[test]
    fn dtc_lists_decode() {
        let msg = [
            0x59, 0x02, 0xFF, 0x40, 0x35, 0x12, 0x2F, 0x90, 0x01, 0x13, 0x24,
        ];
        let l = dtcs_by_status(&msg).unwrap();
        assert_eq!(l.availability, DtcStatus(0xFF));
        assert_eq!(l.len(), 2);
        let v: heapless::Vec<_, 4> = l.iter().collect();
        assert_eq!(v[0].0, UdsDtc::from_bytes([0x40, 0x35, 0x12]));
        assert_eq!(v[1].1, DtcStatus(0x24));
        assert!(dtcs_by_status(&[0x59, 0x02, 0xFF]).unwrap().is_empty());
        assert_eq!(
            dtcs_by_status(&[0x59, 0x02, 0xFF, 1, 2]),
            Err(UdsError::Ragged { left_over: 2 })
        );
        assert!(dtcs_by_status(&[0x59, 0x04, 0xFF]).is_err());
    }

    #[test]
    fn snapshot_and_extended_records() {
        let d = UdsDtc::from_bytes([0x40, 0x35, 0x12]);
        let msg = [
            0x59, 0x04, 0x40, 0x35, 0x12, 0x2F, 0x01, 0x01, 0xDD, 0x01, 0x00, 0x2A,
        ];
        let s = snapshot(&msg, d).unwrap();
        assert_eq!(s.status, DtcStatus(0x2F));
        assert_eq!(s.first_snapshot(), Some((1, 1, 0xDD01)));
        let e = extended_data(&[0x59, 0x06, 0x40, 0x35, 0x12, 0x2F, 0x01, 0x05], d).unwrap();
        assert_eq!(e.records, &[0x01, 0x05]);
        assert!(extended_data(&[0x59, 0x06, 0x40, 0x35, 0x13, 0x2F], d).is_err());
        assert!(snapshot(&[0x59, 0x06, 0x40, 0x35, 0x12, 0x2F], d).is_err());
        assert!(snapshot(&[0x59, 0x04, 0x40], d).is_err());
    }
}
