//! The two-byte diagnostic trouble code and its five-character form (SAE J2012 /
//! ISO 15031-6 §5.3; byte layout of ISO 15031-5 services 03/07/0A).
//!
//! Bits 15-14 pick the system (00 P powertrain, 01 C chassis, 10 B body, 11 U network),
//! bits 13-12 the first digit (0-3), and the remaining three nibbles are hex digits:
//! `01 43` is `P0143`, `C1 23` is `U0123`.

use core::fmt;
use core::str::FromStr;

/// The system a DTC belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum DtcSystem {
    /// P: powertrain.
    Powertrain,
    /// C: chassis.
    Chassis,
    /// B: body.
    Body,
    /// U: network / vehicle integration.
    Network,
}

impl DtcSystem {
    /// The letter of the system.
    pub const fn letter(self) -> char {
        match self {
            DtcSystem::Powertrain => 'P',
            DtcSystem::Chassis => 'C',
            DtcSystem::Body => 'B',
            DtcSystem::Network => 'U',
        }
    }
}

/// A diagnostic trouble code as the two bytes the ECU sends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Dtc(pub u16);

impl Dtc {
    /// The DTC of two bytes, high byte first.
    pub const fn from_bytes(hi: u8, lo: u8) -> Self {
        Dtc(u16::from_be_bytes([hi, lo]))
    }

    /// The two bytes, high byte first.
    pub const fn to_bytes(self) -> [u8; 2] {
        self.0.to_be_bytes()
    }

    /// The system (P/C/B/U).
    pub const fn system(self) -> DtcSystem {
        match self.0 >> 14 {
            0 => DtcSystem::Powertrain,
            1 => DtcSystem::Chassis,
            2 => DtcSystem::Body,
            _ => DtcSystem::Network,
        }
    }

    /// True for SAE-defined (generic) codes: first digit 0 (and 2, or 3 for some ranges in
    /// P); false for manufacturer-specific ones (first digit 1, or 3 outside P3400-P3999).
    pub const fn is_generic(self) -> bool {
        let first = (self.0 >> 12) & 0x3;
        match (self.system(), first) {
            (_, 0) | (DtcSystem::Powertrain, 2) => true,
            (DtcSystem::Powertrain, 3) => (self.0 & 0x0F00) >> 8 >= 4,
            _ => false,
        }
    }

    /// The five characters (`P0303`) as ASCII bytes, for no_std callers.
    pub fn to_ascii(self) -> [u8; 5] {
        const HEX: &[u8; 16] = b"0123456789ABCDEF";
        let v = self.0;
        [
            self.system().letter() as u8,
            b'0' + ((v >> 12) & 0x3) as u8,
            HEX[((v >> 8) & 0xF) as usize],
            HEX[((v >> 4) & 0xF) as usize],
            HEX[(v & 0xF) as usize],
        ]
    }
}

impl fmt::Display for Dtc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.to_ascii();
        // Always ASCII by construction.
        f.write_str(core::str::from_utf8(&a).unwrap_or("?????"))
    }
}

/// Why a string is not a DTC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum ParseDtcError {
    /// Not exactly five characters.
    Length,
    /// The first character is not P, C, B or U.
    System,
    /// The second character is not 0-3.
    FirstDigit,
    /// One of the last three characters is not a hex digit.
    Digit,
}

impl fmt::Display for ParseDtcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParseDtcError::Length => "a DTC has 5 characters, like P0303",
            ParseDtcError::System => "a DTC starts with P, C, B or U",
            ParseDtcError::FirstDigit => "the first digit of a DTC is 0-3",
            ParseDtcError::Digit => "the last three characters of a DTC are hex digits",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ParseDtcError {}

impl FromStr for Dtc {
    type Err = ParseDtcError;

    /// Parse `P0303` (case-insensitive, surrounding whitespace ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let b = s.trim().as_bytes();
        if b.len() != 5 {
            return Err(ParseDtcError::Length);
        }
        let system: u16 = match b[0].to_ascii_uppercase() {
            b'P' => 0,
            b'C' => 1,
            b'B' => 2,
            b'U' => 3,
            _ => return Err(ParseDtcError::System),
        };
        let first = match b[1] {
            c @ b'0'..=b'3' => u16::from(c - b'0'),
            _ => return Err(ParseDtcError::FirstDigit),
        };
        let mut v = (system << 14) | (first << 12);
        for (i, &c) in b[2..].iter().enumerate() {
            let d = (c as char).to_digit(16).ok_or(ParseDtcError::Digit)? as u16;
            v |= d << (8 - 4 * i);
        }
        Ok(Dtc(v))
    }
}

#[cfg(feature = "std")]
impl serde::Serialize for Dtc {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn codec_examples() {
        assert_eq!(Dtc::from_bytes(0x01, 0x43).to_string(), "P0143");
        assert_eq!(Dtc::from_bytes(0x03, 0x03).to_string(), "P0303");
        assert_eq!(Dtc::from_bytes(0x41, 0x96).to_string(), "C0196");
        assert_eq!(Dtc::from_bytes(0x80, 0x01).to_string(), "B0001");
        assert_eq!(Dtc::from_bytes(0xC1, 0x23).to_string(), "U0123");
        assert_eq!(Dtc::from_bytes(0x1A, 0xBC).to_string(), "P1ABC");
        assert_eq!(Dtc::from_bytes(0xF0, 0x00).to_string(), "U3000");
        assert_eq!("P0303".parse(), Ok(Dtc(0x0303)));
        assert_eq!(" u0123 ".parse(), Ok(Dtc(0xC123)));
        assert_eq!("p1abc".parse(), Ok(Dtc(0x1ABC)));
        assert_eq!("X0303".parse::<Dtc>(), Err(ParseDtcError::System));
        assert_eq!("P4303".parse::<Dtc>(), Err(ParseDtcError::FirstDigit));
        assert_eq!("P03G3".parse::<Dtc>(), Err(ParseDtcError::Digit));
        assert_eq!("P030".parse::<Dtc>(), Err(ParseDtcError::Length));
        assert_eq!("P03é".parse::<Dtc>(), Err(ParseDtcError::Digit));
        assert!(Dtc(0x0300).is_generic());
        assert!(!Dtc(0x1300).is_generic());
        assert!(Dtc(0x3400).is_generic());
        assert!(!Dtc(0x3000).is_generic());
        assert_eq!(Dtc(0x0303).system(), DtcSystem::Powertrain);
    }

    #[test]
    fn every_code_round_trips() {
        for v in 0..=u16::MAX {
            let d = Dtc(v);
            assert_eq!(d.to_string().parse(), Ok(d));
            assert_eq!(Dtc::from_bytes(d.to_bytes()[0], d.to_bytes()[1]), d);
        }
    }
}
