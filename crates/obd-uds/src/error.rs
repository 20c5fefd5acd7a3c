//! Why a UDS / KWP2000 message could not be decoded: a value, never a panic.

use obd_service::nrc::NegativeResponse;

/// A decoding failure of one response message (ISO 14229-1 §8 message structure).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum UdsError {
    /// No bytes at all.
    Empty,
    /// The ECU refused: `7F SID NRC` (ISO 14229-1 §8.3, codes of Annex A.1).
    Negative(NegativeResponse),
    /// A positive response to another service.
    WrongService {
        /// The positive response SID expected (request + 0x40).
        expected: u8,
        /// What came.
        found: u8,
    },
    /// The echoed sub-function, data identifier or option is not the one requested.
    WrongEcho {
        /// What was requested.
        expected: u16,
        /// What the response echoed.
        found: u16,
    },
    /// The message ends before a field it must hold.
    TooShort {
        /// Bytes needed.
        needed: usize,
        /// Bytes present.
        found: usize,
    },
    /// Records of a fixed size do not fill the message evenly.
    Ragged {
        /// Bytes left over after the last whole record.
        left_over: usize,
    },
}

impl core::fmt::Display for UdsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            UdsError::Empty => f.write_str("empty message"),
            UdsError::Negative(n) => write!(
                f,
                "ECU refused service {:02X}: {} (NRC {:02X})",
                n.sid,
                crate::nrc::text(n.nrc.to_byte()),
                n.nrc.to_byte()
            ),
            UdsError::WrongService { expected, found } => {
                write!(f, "expected response {expected:02X}, got {found:02X}")
            }
            UdsError::WrongEcho { expected, found } => {
                write!(f, "response is for {found:04X}, asked for {expected:04X}")
            }
            UdsError::TooShort { needed, found } => {
                write!(f, "message too short: {found} bytes, needs {needed}")
            }
            UdsError::Ragged { left_over } => {
                write!(f, "{left_over} bytes left over after the last record")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for UdsError {}
