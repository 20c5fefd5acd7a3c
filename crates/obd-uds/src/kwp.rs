//! KWP2000 (ISO 14230-3) reads for K-line modules: ReadEcuIdentification (0x1A) and
//! ReadDiagnosticTroubleCodesByStatus (0x18), requests and decoders.
//!
//! The identification options and the status byte's layout are taken from public
//! descriptions of ISO 14230-3 (the standard's text was not at hand); the option numbers
//! 0x8A-0x97 are the ones UDS later kept as DIDs F18A-F197.

use heapless::Vec;
use obd_service::dtc::Dtc;

use crate::error::UdsError;
use crate::response::positive;
use crate::sid;

/// One ReadEcuIdentification option (identificationOption, ISO 14230-3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IdentOption {
    /// The identificationOption byte.
    pub option: u8,
    /// A short label.
    pub label: &'static str,
}

/// The identification options the scan reads from a KWP2000 module, in display order.
pub const IDENT_OPTIONS: [IdentOption; 6] = [
    IdentOption {
        option: 0x90,
        label: "VIN",
    },
    IdentOption {
        option: 0x97,
        label: "system name",
    },
    IdentOption {
        option: 0x91,
        label: "hardware number",
    },
    IdentOption {
        option: 0x8C,
        label: "serial number",
    },
    IdentOption {
        option: 0x94,
        label: "software number",
    },
    IdentOption {
        option: 0x8A,
        label: "supplier",
    },
];

/// ReadEcuIdentification request `1A option` (ISO 14230-3).
pub fn read_ecu_identification(option: u8) -> Vec<u8, 2> {
    Vec::from_slice(&[sid::KWP_READ_ECU_IDENTIFICATION, option]).unwrap_or_default()
}

/// The data of a ReadEcuIdentification answer `5A option data` for `option`.
pub fn ecu_identification(msg: &[u8], option: u8) -> Result<&[u8], UdsError> {
    let rest = positive(msg, sid::KWP_READ_ECU_IDENTIFICATION)?;
    let (&o, data) = rest.split_first().ok_or(UdsError::TooShort {
        needed: 2,
        found: msg.len(),
    })?;
    if o != option {
        return Err(UdsError::WrongEcho {
            expected: option as u16,
            found: o as u16,
        });
    }
    Ok(data)
}

/// statusOfDTC requestStoredDTCAndStatus (ISO 14230-3, public descriptions).
pub const STORED_DTCS_AND_STATUS: u8 = 0x02;
/// groupOfDTC "all groups" (ISO 14230-3).
pub const ALL_GROUPS: u16 = 0xFF00;

/// ReadDiagnosticTroubleCodesByStatus request `18 02 FF 00`: every stored DTC of every
/// group with its status (ISO 14230-3).
pub fn dtcs_by_status_request() -> Vec<u8, 4> {
    let [hi, lo] = ALL_GROUPS.to_be_bytes();
    Vec::from_slice(&[sid::KWP_READ_DTC_BY_STATUS, STORED_DTCS_AND_STATUS, hi, lo])
        .unwrap_or_default()
}

/// A KWP2000 statusOfDTC byte (ISO 14230-3 as public descriptions give it): bit 7 warning
/// lamp, bits 6-5 storage state, bit 4 test not complete, bits 3-0 fault symptom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct KwpStatus(pub u8);

impl KwpStatus {
    /// Bit 7: the ECU has its warning lamp on for this code.
    pub const fn warning_lamp(self) -> bool {
        self.0 & 0x80 != 0
    }
    /// Bits 6-5 in words: `not present`, `stored, not present now`, `maturing`,
    /// `present now`.
    pub const fn storage_state(self) -> &'static str {
        match (self.0 >> 5) & 0x3 {
            0 => "not present",
            1 => "stored, not present now",
            2 => "maturing",
            _ => "present now",
        }
    }
    /// Bit 4: the readiness flag, the test has not completed.
    pub const fn test_not_complete(self) -> bool {
        self.0 & 0x10 != 0
    }
    /// Bits 3-0: the fault symptom (manufacturer's numbering).
    pub const fn symptom(self) -> u8 {
        self.0 & 0x0F
    }
}

/// A ReadDiagnosticTroubleCodesByStatus answer `58 n (DTC[2] status)*`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KwpDtcList<'a> {
    /// numberOfDTC as the ECU sent it.
    pub count: u8,
    records: &'a [u8],
}

impl<'a> KwpDtcList<'a> {
    /// The DTCs and their status bytes.
    pub fn iter(&self) -> impl Iterator<Item = (Dtc, KwpStatus)> + 'a {
        self.records
            .chunks_exact(3)
            .map(|c| (Dtc::from_bytes(c[0], c[1]), KwpStatus(c[2])))
    }
}

/// Decode a ReadDiagnosticTroubleCodesByStatus answer. The count byte must match the
/// records that follow (an ECU whose list does not fit one message sends it again in
/// further messages: each is decoded on its own).
pub fn dtcs_by_status(msg: &[u8]) -> Result<KwpDtcList<'_>, UdsError> {
    let rest = positive(msg, sid::KWP_READ_DTC_BY_STATUS)?;
    let (&count, records) = rest.split_first().ok_or(UdsError::TooShort {
        needed: 2,
        found: msg.len(),
    })?;
    if records.len() % 3 != 0 {
        return Err(UdsError::Ragged {
            left_over: records.len() % 3,
        });
    }
    if records.len() / 3 > count as usize {
        return Err(UdsError::Ragged {
            left_over: records.len() - count as usize * 3,
        });
    }
    Ok(KwpDtcList { count, records })
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::string::ToString;

    #[test]
    fn kwp_identification_and_codes() {
        assert_eq!(&read_ecu_identification(0x90)[..], &[0x1A, 0x90]);
        assert_eq!(&dtcs_by_status_request()[..], &[0x18, 0x02, 0xFF, 0x00]);
        assert_eq!(
            ecu_identification(&[0x5A, 0x97, b'A', b'B'], 0x97),
            Ok(&b"AB"[..])
        );
        assert!(ecu_identification(&[0x5A, 0x90], 0x97).is_err());
        assert!(ecu_identification(&[0x5A], 0x97).is_err());
        assert!(matches!(
            ecu_identification(&[0x7F, 0x1A, 0x12], 0x97),
            Err(UdsError::Negative(_))
        ));
        let l = dtcs_by_status(&[0x58, 0x02, 0x40, 0x35, 0xE0, 0x90, 0x01, 0x20]).unwrap();
        let v: Vec<_, 2> = l.iter().collect();
        assert_eq!(v[0].0.to_string(), "C0035");
        assert!(v[0].1.warning_lamp());
        assert_eq!(v[0].1.storage_state(), "present now");
        assert_eq!(v[1].1.storage_state(), "stored, not present now");
        assert_eq!(KwpStatus(0x1F).symptom(), 0x0F);
        assert!(KwpStatus(0x10).test_not_complete());
        assert_eq!(dtcs_by_status(&[0x58, 0x00]).unwrap().iter().count(), 0);
        assert!(dtcs_by_status(&[0x58, 0x01, 1, 2]).is_err());
        assert!(dtcs_by_status(&[0x58, 0x00, 1, 2, 3]).is_err());
        assert!(dtcs_by_status(&[0x58]).is_err());
    }
}
