//! The OBD-II protocols a vehicle can speak (SAE J1979 / ISO 15031-5 §5: the legislated set,
//! minus SAE J1850 which obdkit does not model).

use core::fmt;
use core::str::FromStr;

/// One OBD-II physical/data-link protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Protocol {
    /// ISO 15765-4 CAN, 11-bit identifiers, 500 kbit/s.
    Can11_500,
    /// ISO 15765-4 CAN, 29-bit identifiers, 500 kbit/s.
    Can29_500,
    /// ISO 15765-4 CAN, 11-bit identifiers, 250 kbit/s.
    Can11_250,
    /// ISO 15765-4 CAN, 29-bit identifiers, 250 kbit/s.
    Can29_250,
    /// ISO 14230-4 KWP2000 with fast initialisation (10400 baud).
    KwpFast,
    /// ISO 14230-4 KWP2000 with 5-baud initialisation.
    Kwp5Baud,
    /// ISO 9141-2 with 5-baud initialisation.
    Iso9141_2,
}

impl Protocol {
    /// Every protocol, in the order scan tools try them (see `backends::detect`).
    pub const ALL: [Protocol; 7] = [
        Protocol::Can11_500,
        Protocol::Can29_500,
        Protocol::Can11_250,
        Protocol::Can29_250,
        Protocol::KwpFast,
        Protocol::Kwp5Baud,
        Protocol::Iso9141_2,
    ];

    /// True for the four ISO 15765-4 CAN variants.
    pub const fn is_can(self) -> bool {
        matches!(
            self,
            Protocol::Can11_500 | Protocol::Can29_500 | Protocol::Can11_250 | Protocol::Can29_250
        )
    }

    /// True for 29-bit CAN identifiers.
    pub const fn is_extended(self) -> bool {
        matches!(self, Protocol::Can29_500 | Protocol::Can29_250)
    }

    /// CAN bit rate in bit/s (ISO 15765-4 §6.1: 250 k or 500 k), `None` on K-line.
    pub const fn can_bitrate(self) -> Option<u32> {
        match self {
            Protocol::Can11_500 | Protocol::Can29_500 => Some(500_000),
            Protocol::Can11_250 | Protocol::Can29_250 => Some(250_000),
            _ => None,
        }
    }

    /// The short name used on the command line (`can11-500`, `kwp-fast`, `iso9141`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Protocol::Can11_500 => "can11-500",
            Protocol::Can29_500 => "can29-500",
            Protocol::Can11_250 => "can11-250",
            Protocol::Can29_250 => "can29-250",
            Protocol::KwpFast => "kwp-fast",
            Protocol::Kwp5Baud => "kwp-5baud",
            Protocol::Iso9141_2 => "iso9141",
        }
    }

    /// The human description (as ELM327's `ATDP` words it).
    pub const fn description(self) -> &'static str {
        match self {
            Protocol::Can11_500 => "ISO 15765-4 (CAN 11/500)",
            Protocol::Can29_500 => "ISO 15765-4 (CAN 29/500)",
            Protocol::Can11_250 => "ISO 15765-4 (CAN 11/250)",
            Protocol::Can29_250 => "ISO 15765-4 (CAN 29/250)",
            Protocol::KwpFast => "ISO 14230-4 (KWP FAST)",
            Protocol::Kwp5Baud => "ISO 14230-4 (KWP 5BAUD)",
            Protocol::Iso9141_2 => "ISO 9141-2",
        }
    }
}

impl fmt::Display for Protocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A protocol name that is not one of [`Protocol::name`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownProtocol(pub String);

impl fmt::Display for UnknownProtocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown protocol {:?} (expected one of: ", self.0)?;
        for (i, p) in Protocol::ALL.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(p.name())?;
        }
        f.write_str(")")
    }
}

impl std::error::Error for UnknownProtocol {}

impl FromStr for Protocol {
    type Err = UnknownProtocol;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let l = s.to_ascii_lowercase();
        Protocol::ALL
            .into_iter()
            .find(|p| p.name() == l)
            .or(match l.as_str() {
                "can" => Some(Protocol::Can11_500),
                "kwp" => Some(Protocol::KwpFast),
                "iso9141-2" => Some(Protocol::Iso9141_2),
                _ => None,
            })
            .ok_or_else(|| UnknownProtocol(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for p in Protocol::ALL {
            assert_eq!(p.name().parse::<Protocol>(), Ok(p));
        }
        assert!("j1850".parse::<Protocol>().is_err());
    }
}
