//! Why a J1979 message could not be decoded.

use crate::nrc::NegativeResponse;

/// A J1979 response that is not what the request asked for, or is malformed.
///
/// Every decoder in this crate returns this instead of panicking, whatever bytes it gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum DecodeError {
    /// The message has no bytes at all.
    Empty,
    /// The ECU refused the request (`7F SID NRC`, ISO 15031-5 §6.2.4 / ISO 14229-1 Annex A).
    Negative(NegativeResponse),
    /// The response service ID is not the request SID + 0x40.
    WrongService {
        /// The response SID that was expected.
        expected: u8,
        /// The byte that was found.
        found: u8,
    },
    /// The response echoes a different PID / MID / TID / InfoType than asked for.
    WrongParameter {
        /// The parameter that was expected.
        expected: u8,
        /// The parameter that was found.
        found: u8,
    },
    /// The message ends before a field that must be there.
    TooShort {
        /// Bytes needed (from the start of the message).
        needed: usize,
        /// Bytes present.
        found: usize,
    },
    /// Bytes after the last complete item that do not form another item.
    TrailingBytes {
        /// How many bytes are left over.
        count: usize,
    },
    /// A PID this crate has no length for appears in a multi-PID response, so the rest of
    /// the message cannot be split.
    UnknownPid(u8),
    /// A declared item count does not match the bytes that follow it.
    CountMismatch {
        /// Items the count byte declares.
        declared: usize,
        /// Items the remaining bytes hold.
        found: usize,
    },
    /// A K-line message sequence number is missing, repeated or out of range.
    BadSequence {
        /// The sequence number that was expected next.
        expected: u8,
        /// The sequence number found.
        found: u8,
    },
    /// More items than the fixed-size output can hold.
    TooMany,
    /// A value outside what the field allows (e.g. a VIN with a non-printable byte).
    InvalidValue,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DecodeError::Empty => f.write_str("empty message"),
            DecodeError::Negative(n) => write!(f, "{n}"),
            DecodeError::WrongService { expected, found } => {
                write!(
                    f,
                    "expected response service {expected:02X}, got {found:02X}"
                )
            }
            DecodeError::WrongParameter { expected, found } => {
                write!(f, "expected parameter {expected:02X}, got {found:02X}")
            }
            DecodeError::TooShort { needed, found } => {
                write!(f, "message too short: {found} bytes, need {needed}")
            }
            DecodeError::TrailingBytes { count } => write!(f, "{count} unexpected trailing bytes"),
            DecodeError::UnknownPid(p) => write!(f, "unknown PID {p:02X} in multi-PID response"),
            DecodeError::CountMismatch { declared, found } => {
                write!(f, "count byte says {declared} items, message holds {found}")
            }
            DecodeError::BadSequence { expected, found } => {
                write!(
                    f,
                    "message sequence number {found} where {expected} was expected"
                )
            }
            DecodeError::TooMany => f.write_str("more items than fit the output"),
            DecodeError::InvalidValue => f.write_str("value outside its allowed range"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DecodeError {}
