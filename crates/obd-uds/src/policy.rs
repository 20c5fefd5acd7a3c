//! The read-only allow-list every request of the all-modules scan passes before it is sent.
//!
//! Allowed: TesterPresent (ISO 14229-1 §9.6, sub-function 00 or 80), ReadDataByIdentifier
//! (§10.2), ReadDTCInformation (§11.3, the reporting sub-functions 01, 02, 03, 04, 06, 0A),
//! DiagnosticSessionControl to the default session only (§9.2, sub-function 01), and the
//! KWP2000 reads ReadEcuIdentification (0x1A) and ReadDiagnosticTroubleCodesByStatus (0x18)
//! of ISO 14230-3. ClearDiagnosticInformation (0x14) needs a [`ClearToken`]. Everything
//! else, among them ECUReset, SecurityAccess, every write, RoutineControl, the transfer
//! services and non-default sessions, is refused.

use crate::sid;

/// Proof that the user confirmed clearing, made only from obd-service's
/// `ClearConfirmation` (the typed `CLEAR` answer or `--clear --yes`), the confirmation
/// SAE J1979 service 04 already needs.
#[derive(Debug)]
pub struct ClearToken {
    _private: (),
}

impl ClearToken {
    /// The token for a confirmation the user gave.
    #[cfg(feature = "std")]
    pub fn from_confirmation(_confirmed: &obd_service::ClearConfirmation) -> Self {
        ClearToken { _private: () }
    }
}

/// Why the policy refused a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum Forbidden {
    /// The request is empty.
    Empty,
    /// A service that changes the ECU (session, reset, security, write, routine, transfer).
    Service(u8),
    /// An allowed service with a sub-function that is not a read (e.g. a non-default
    /// session, a ReadDTCInformation sub-function the scan does not use).
    SubFunction {
        /// The service.
        sid: u8,
        /// The refused sub-function.
        sub: u8,
    },
    /// ClearDiagnosticInformation without the user's confirmation.
    ClearNotConfirmed,
}

impl core::fmt::Display for Forbidden {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Forbidden::Empty => f.write_str("empty request"),
            Forbidden::Service(s) => write!(f, "service {s:02X} is not read-only: never sent"),
            Forbidden::SubFunction { sid, sub } => {
                write!(
                    f,
                    "service {sid:02X} sub-function {sub:02X} is not read-only"
                )
            }
            Forbidden::ClearNotConfirmed => {
                f.write_str("clearing codes needs the typed confirmation")
            }
        }
    }
}

/// ReadDTCInformation sub-functions the scan may use (ISO 14229-1 §11.3.1): 01 number of
/// DTCs by status mask, 02 DTCs by status mask, 03 snapshot identification, 04 snapshot
/// record by DTC number, 06 extended data record by DTC number, 0A supported DTCs.
pub const READ_DTC_SUB_FUNCTIONS: [u8; 6] = [0x01, 0x02, 0x03, 0x04, 0x06, 0x0A];

/// Check one request against the allow-list; `clear` is the user's confirmation, if any.
pub fn check(req: &[u8], clear: Option<&ClearToken>) -> Result<(), Forbidden> {
    let (&s, rest) = req.split_first().ok_or(Forbidden::Empty)?;
    let sub = rest.first().copied();
    match s {
        sid::TESTER_PRESENT => match sub {
            None | Some(0x00) | Some(0x01) | Some(0x80) => Ok(()),
            Some(sub) => Err(Forbidden::SubFunction { sid: s, sub }),
        },
        sid::READ_DATA_BY_IDENTIFIER
        | sid::KWP_READ_ECU_IDENTIFICATION
        | sid::KWP_READ_DTC_BY_STATUS => Ok(()),
        sid::READ_DTC_INFORMATION => match sub {
            Some(sub) if READ_DTC_SUB_FUNCTIONS.contains(&(sub & 0x7F)) => Ok(()),
            Some(sub) => Err(Forbidden::SubFunction { sid: s, sub }),
            None => Err(Forbidden::SubFunction { sid: s, sub: 0 }),
        },
        sid::DIAGNOSTIC_SESSION_CONTROL => match sub {
            Some(sub) if sub & 0x7F == sid::DEFAULT_SESSION => Ok(()),
            sub => Err(Forbidden::SubFunction {
                sid: s,
                sub: sub.unwrap_or(0),
            }),
        },
        sid::CLEAR_DIAGNOSTIC_INFORMATION => match clear {
            Some(_) => Ok(()),
            None => Err(Forbidden::ClearNotConfirmed),
        },
        other => Err(Forbidden::Service(other)),
    }
}

/// True for a service the scan never sends whatever the sub-function: ECUReset,
/// SecurityAccess, CommunicationControl, writes, I/O control, RoutineControl, the transfer
/// services, ControlDTCSetting (ISO 14229-1 service overview).
pub const fn is_forbidden_service(s: u8) -> bool {
    matches!(
        s,
        sid::ECU_RESET
            | sid::SECURITY_ACCESS
            | sid::COMMUNICATION_CONTROL
            | sid::WRITE_DATA_BY_IDENTIFIER
            | sid::IO_CONTROL
            | sid::ROUTINE_CONTROL
            | sid::REQUEST_DOWNLOAD
            | sid::REQUEST_UPLOAD
            | sid::TRANSFER_DATA
            | sid::REQUEST_TRANSFER_EXIT
            | sid::WRITE_MEMORY_BY_ADDRESS
            | sid::CONTROL_DTC_SETTING
            | 0x3B // KWP2000 WriteDataByLocalIdentifier (ISO 14230-3)
            | 0x30 // KWP2000 InputOutputControlByLocalIdentifier
            | 0x38 // KWP2000 StartRoutineByAddress
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_pass_and_changes_are_refused() {
        for ok in [
            &[0x3E, 0x00][..],
            &[0x22, 0xF1, 0x90],
            &[0x19, 0x02, 0xFF],
            &[0x19, 0x04, 1, 2, 3, 0xFF],
            &[0x19, 0x06, 1, 2, 3, 0xFF],
            &[0x10, 0x01],
            &[0x1A, 0x90],
            &[0x18, 0x02, 0xFF, 0x00],
        ] {
            assert_eq!(check(ok, None), Ok(()), "{ok:02X?}");
        }
        assert_eq!(check(&[], None), Err(Forbidden::Empty));
        assert!(matches!(
            check(&[0x10, 0x03], None),
            Err(Forbidden::SubFunction { sid: 0x10, sub: 3 })
        ));
        assert!(check(&[0x10, 0x02], None).is_err());
        assert!(check(&[0x10], None).is_err());
        assert!(check(&[0x19, 0x14], None).is_err());
        assert!(check(&[0x3E, 0x02], None).is_err());
        assert_eq!(
            check(&[0x14, 0xFF, 0xFF, 0xFF], None),
            Err(Forbidden::ClearNotConfirmed)
        );
        for s in 0..=255u8 {
            if is_forbidden_service(s) {
                assert!(check(&[s, 0x01, 0x00], None).is_err(), "{s:02X}");
            }
        }
        assert!(check(&[0x11, 0x01], None).is_err());
        assert!(check(&[0x27, 0x01], None).is_err());
        assert!(check(&[0x2E, 0xF1, 0x90, 0], None).is_err());
        assert!(check(&[0x31, 0x01, 0xFF, 0x00], None).is_err());
        assert!(check(&[0x34, 0, 0x44], None).is_err());
    }

    #[test]
    fn clearing_passes_with_a_token() {
        let token = ClearToken { _private: () };
        assert_eq!(check(&[0x14, 0xFF, 0xFF, 0xFF], Some(&token)), Ok(()));
    }
}
