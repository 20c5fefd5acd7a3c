//! Negative responses: `7F SID NRC` (ISO 15031-5 §6.2.4, codes from ISO 14229-1 Annex A /
//! ISO 14230-3).

use crate::error::DecodeError;

/// The negative response service identifier.
pub const NEGATIVE_RESPONSE_SID: u8 = 0x7F;

/// Offset from a request SID to its positive response SID (ISO 15031-5 §6.2.3).
pub const POSITIVE_OFFSET: u8 = 0x40;

/// A negative response code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum Nrc {
    /// 0x10 general reject.
    GeneralReject,
    /// 0x11 service not supported.
    ServiceNotSupported,
    /// 0x12 sub-function (PID / parameter) not supported or invalid format.
    SubFunctionNotSupported,
    /// 0x13 incorrect message length or invalid format.
    IncorrectLength,
    /// 0x21 busy, repeat request.
    BusyRepeatRequest,
    /// 0x22 conditions not correct (e.g. clearing DTCs with the engine running).
    ConditionsNotCorrect,
    /// 0x31 request out of range.
    RequestOutOfRange,
    /// 0x33 security access denied.
    SecurityAccessDenied,
    /// 0x78 request correctly received, response pending.
    ResponsePending,
    /// Any other code, kept as sent.
    Other(u8),
}

impl Nrc {
    /// The code for a byte.
    pub const fn from_byte(b: u8) -> Self {
        match b {
            0x10 => Nrc::GeneralReject,
            0x11 => Nrc::ServiceNotSupported,
            0x12 => Nrc::SubFunctionNotSupported,
            0x13 => Nrc::IncorrectLength,
            0x21 => Nrc::BusyRepeatRequest,
            0x22 => Nrc::ConditionsNotCorrect,
            0x31 => Nrc::RequestOutOfRange,
            0x33 => Nrc::SecurityAccessDenied,
            0x78 => Nrc::ResponsePending,
            other => Nrc::Other(other),
        }
    }

    /// The byte for a code.
    pub const fn to_byte(self) -> u8 {
        match self {
            Nrc::GeneralReject => 0x10,
            Nrc::ServiceNotSupported => 0x11,
            Nrc::SubFunctionNotSupported => 0x12,
            Nrc::IncorrectLength => 0x13,
            Nrc::BusyRepeatRequest => 0x21,
            Nrc::ConditionsNotCorrect => 0x22,
            Nrc::RequestOutOfRange => 0x31,
            Nrc::SecurityAccessDenied => 0x33,
            Nrc::ResponsePending => 0x78,
            Nrc::Other(b) => b,
        }
    }

    /// A short English description.
    pub const fn text(self) -> &'static str {
        match self {
            Nrc::GeneralReject => "general reject",
            Nrc::ServiceNotSupported => "service not supported",
            Nrc::SubFunctionNotSupported => "parameter not supported",
            Nrc::IncorrectLength => "incorrect message length",
            Nrc::BusyRepeatRequest => "busy, repeat request",
            Nrc::ConditionsNotCorrect => "conditions not correct",
            Nrc::RequestOutOfRange => "request out of range",
            Nrc::SecurityAccessDenied => "security access denied",
            Nrc::ResponsePending => "response pending",
            Nrc::Other(_) => "unknown negative response code",
        }
    }
}

/// A decoded `7F SID NRC` message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct NegativeResponse {
    /// The request service ID being refused.
    pub sid: u8,
    /// Why.
    pub nrc: Nrc,
}

impl core::fmt::Display for NegativeResponse {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "ECU refused service {:02X}: {} (NRC {:02X})",
            self.sid,
            self.nrc.text(),
            self.nrc.to_byte()
        )
    }
}

/// Decode a negative response; `None` if `msg` is not one (or is truncated).
pub fn negative_response(msg: &[u8]) -> Option<NegativeResponse> {
    match msg {
        [NEGATIVE_RESPONSE_SID, sid, nrc, ..] => Some(NegativeResponse {
            sid: *sid,
            nrc: Nrc::from_byte(*nrc),
        }),
        _ => None,
    }
}

/// Check that `msg` is a positive response to request service `sid` and return the bytes
/// after the response SID. A `7F` message becomes [`DecodeError::Negative`].
pub fn expect_positive(msg: &[u8], sid: u8) -> Result<&[u8], DecodeError> {
    let (&first, rest) = msg.split_first().ok_or(DecodeError::Empty)?;
    if first == NEGATIVE_RESPONSE_SID {
        return match negative_response(msg) {
            Some(n) => Err(DecodeError::Negative(n)),
            None => Err(DecodeError::TooShort {
                needed: 3,
                found: msg.len(),
            }),
        };
    }
    let expected = sid.wrapping_add(POSITIVE_OFFSET);
    if first != expected {
        return Err(DecodeError::WrongService {
            expected,
            found: first,
        });
    }
    Ok(rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_responses_decode() {
        assert_eq!(
            expect_positive(&[0x7F, 0x01, 0x12], 0x01),
            Err(DecodeError::Negative(NegativeResponse {
                sid: 0x01,
                nrc: Nrc::SubFunctionNotSupported
            }))
        );
        assert_eq!(
            negative_response(&[0x7F, 0x04, 0x22]).map(|n| n.nrc),
            Some(Nrc::ConditionsNotCorrect)
        );
        for b in 0..=255u8 {
            assert_eq!(Nrc::from_byte(b).to_byte(), b);
        }
        assert_eq!(
            expect_positive(&[0x7F, 0x01], 0x01),
            Err(DecodeError::TooShort {
                needed: 3,
                found: 2
            })
        );
        assert_eq!(
            expect_positive(&[0x42, 0x0C], 0x01),
            Err(DecodeError::WrongService {
                expected: 0x41,
                found: 0x42
            })
        );
        assert_eq!(expect_positive(&[], 0x01), Err(DecodeError::Empty));
        assert_eq!(expect_positive(&[0x41, 0x0C], 0x01), Ok(&[0x0C][..]));
    }
}
