//! UDS request builders (ISO 14229-1): each returns the request bytes, service ID first,
//! in a bounded buffer; the scan passes every one through [`crate::policy::check`].

use heapless::Vec;

use crate::dtc::UdsDtc;
use crate::policy::ClearToken;
use crate::sid;

/// Longest request built here (ReadDTCInformation 04/06: 6 bytes).
pub const MAX_REQUEST: usize = 8;
/// A request.
pub type Request = Vec<u8, MAX_REQUEST>;

fn of(bytes: &[u8]) -> Request {
    // Every builder here is at most MAX_REQUEST bytes.
    Vec::from_slice(bytes).unwrap_or_default()
}

/// TesterPresent with sub-function zeroSubFunction 00 (ISO 14229-1 §9.6.2): a positive
/// response `7E 00` says an ECU is there.
pub fn tester_present() -> Request {
    of(&[sid::TESTER_PRESENT, 0x00])
}

/// DiagnosticSessionControl to the defaultSession (ISO 14229-1 §9.2.2, sub-function 01):
/// the only session request obdkit builds.
pub fn default_session() -> Request {
    of(&[sid::DIAGNOSTIC_SESSION_CONTROL, sid::DEFAULT_SESSION])
}

/// ReadDataByIdentifier for one data identifier (ISO 14229-1 §10.2.2).
pub fn read_did(did: u16) -> Request {
    let [hi, lo] = did.to_be_bytes();
    of(&[sid::READ_DATA_BY_IDENTIFIER, hi, lo])
}

/// ReadDTCInformation reportDTCByStatusMask (sub-function 02, ISO 14229-1 §11.3.2.2):
/// every DTC whose status has a bit of `mask` set (0xFF: all stored).
pub fn dtcs_by_status(mask: u8) -> Request {
    of(&[sid::READ_DTC_INFORMATION, 0x02, mask])
}

/// ReadDTCInformation reportDTCSnapshotRecordByDTCNumber (sub-function 04, §11.3.2.2):
/// the snapshot (freeze frame) `record` of `dtc`, 0xFF for all records.
pub fn snapshot(dtc: UdsDtc, record: u8) -> Request {
    let b = dtc.to_bytes();
    of(&[sid::READ_DTC_INFORMATION, 0x04, b[0], b[1], b[2], record])
}

/// ReadDTCInformation reportDTCExtDataRecordByDTCNumber (sub-function 06, §11.3.2.2): the
/// extended data `record` (counters, ages) of `dtc`, 0xFF for all records.
pub fn extended_data(dtc: UdsDtc, record: u8) -> Request {
    let b = dtc.to_bytes();
    of(&[sid::READ_DTC_INFORMATION, 0x06, b[0], b[1], b[2], record])
}

/// ClearDiagnosticInformation for every group (groupOfDTC FFFFFF, ISO 14229-1 §11.2.2):
/// only with the user's [`ClearToken`].
pub fn clear_all(_confirmed: &ClearToken) -> Request {
    of(&[sid::CLEAR_DIAGNOSTIC_INFORMATION, 0xFF, 0xFF, 0xFF])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::check;

    #[test]
    fn requests_are_byte_exact_and_read_only() {
        assert_eq!(&tester_present()[..], &[0x3E, 0x00]);
        assert_eq!(&default_session()[..], &[0x10, 0x01]);
        assert_eq!(&read_did(0xF190)[..], &[0x22, 0xF1, 0x90]);
        assert_eq!(&dtcs_by_status(0xFF)[..], &[0x19, 0x02, 0xFF]);
        let d = UdsDtc::from_bytes([0x40, 0x35, 0x12]);
        assert_eq!(
            &snapshot(d, 0xFF)[..],
            &[0x19, 0x04, 0x40, 0x35, 0x12, 0xFF]
        );
        assert_eq!(
            &extended_data(d, 0xFF)[..],
            &[0x19, 0x06, 0x40, 0x35, 0x12, 0xFF]
        );
        for r in [
            tester_present(),
            default_session(),
            read_did(0xF190),
            dtcs_by_status(0xFF),
            snapshot(d, 1),
            extended_data(d, 1),
        ] {
            assert_eq!(check(&r, None), Ok(()));
        }
    }
}
