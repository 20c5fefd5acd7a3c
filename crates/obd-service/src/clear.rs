//! Service 04: clear / reset emission-related diagnostic information (ISO 15031-5 §6.4),
//! and the service 08 response check (§6.8).
//!
//! Clearing erases stored and pending DTCs, freeze frames, service 06 results and resets
//! the readiness monitors, so the car will fail an inspection until it has been driven
//! through its monitors again. The caller must confirm with the user first; the request
//! builder is [`crate::request::clear_dtcs`].

use crate::error::DecodeError;
use crate::nrc::expect_positive;
use crate::sid;

/// Check an ECU's answer to service 04: `44` is success; `7F 04 22` (conditions not
/// correct, typically engine running) and any other refusal become
/// [`DecodeError::Negative`].
pub fn check_clear_response(msg: &[u8]) -> Result<(), DecodeError> {
    let rest = expect_positive(msg, sid::CLEAR_DTCS)?;
    if !rest.is_empty() {
        return Err(DecodeError::TrailingBytes { count: rest.len() });
    }
    Ok(())
}

/// Check an ECU's answer to service 08 for test `tid`: `48 TID [data]`; returns the data
/// bytes after the TID.
pub fn check_control_response(msg: &[u8], tid: u8) -> Result<&[u8], DecodeError> {
    let rest = expect_positive(msg, sid::CONTROL)?;
    let (&t, data) = rest.split_first().ok_or(DecodeError::TooShort {
        needed: 2,
        found: msg.len(),
    })?;
    if t != tid {
        return Err(DecodeError::WrongParameter {
            expected: tid,
            found: t,
        });
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nrc::{NegativeResponse, Nrc};

    #[test]
    fn clear_responses() {
        assert_eq!(check_clear_response(&[0x44]), Ok(()));
        assert_eq!(
            check_clear_response(&[0x7F, 0x04, 0x22]),
            Err(DecodeError::Negative(NegativeResponse {
                sid: 0x04,
                nrc: Nrc::ConditionsNotCorrect
            }))
        );
        assert_eq!(
            check_clear_response(&[0x44, 0x00]),
            Err(DecodeError::TrailingBytes { count: 1 })
        );
        assert_eq!(
            check_control_response(&[0x48, 0x01, 0x00], 0x01),
            Ok(&[0u8][..])
        );
        assert!(check_control_response(&[0x48, 0x02], 0x01).is_err());
    }
}
