//! The three-byte DTC of ISO 14229-1 (DTCFormatIdentifier 00: SAE J2012-DA / ISO 15031-6
//! format, §11.3.1 and Annex D.1): the two-byte P/C/B/U code followed by the failure-type
//! byte (FTB) that says how the component failed.

use obd_service::dtc::Dtc;

/// A UDS DTC: the J2012 code and its failure-type byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct UdsDtc {
    /// DTCHighByte and DTCMiddleByte: the five-character code (`C0035`).
    pub code: Dtc,
    /// DTCLowByte: the failure type (SAE J2012-DA category in the high nibble).
    pub failure_type: u8,
}

impl UdsDtc {
    /// The DTC of its three bytes, high byte first.
    pub const fn from_bytes(b: [u8; 3]) -> Self {
        UdsDtc {
            code: Dtc::from_bytes(b[0], b[1]),
            failure_type: b[2],
        }
    }

    /// The three bytes, high byte first.
    pub const fn to_bytes(self) -> [u8; 3] {
        let c = self.code.to_bytes();
        [c[0], c[1], self.failure_type]
    }

    /// The 24-bit value (`0xC03512`), as ReadDTCInformation 04/06 requests carry it.
    pub const fn to_u32(self) -> u32 {
        let b = self.to_bytes();
        (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32
    }

    /// The failure type in words (see [`failure_type_text`]).
    pub const fn failure_type_text(self) -> &'static str {
        failure_type_text(self.failure_type)
    }
}

impl core::fmt::Display for UdsDtc {
    /// `C0035-12`: the code, a dash, the failure type in hex (the usual workshop form).
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}-{:02X}", self.code, self.failure_type)
    }
}

/// Failure-type byte in words: the general categories (x0 in the high nibble's first
/// value) and the common sub-types of SAE J2012-DA as public descriptions list them; other
/// values get their category's name.
pub const fn failure_type_text(ftb: u8) -> &'static str {
    match ftb {
        0x00 => "no sub-type information",
        0x01 => "general electrical failure",
        0x02 => "general signal failure",
        0x03 => "FM / PWM failure",
        0x04 => "system internal failure",
        0x05 => "system programming failure",
        0x06 => "algorithm based failure",
        0x07 => "mechanical failure",
        0x08 => "bus signal / message failure",
        0x09 => "component failure",
        0x11 => "circuit short to ground",
        0x12 => "circuit short to battery",
        0x13 => "circuit open",
        0x14 => "circuit short to ground or open",
        0x15 => "circuit short to battery or open",
        0x16 => "circuit voltage below threshold",
        0x17 => "circuit voltage above threshold",
        0x1C => "circuit voltage out of range",
        0x29 => "signal invalid",
        0x31 => "no signal",
        0x4B => "over temperature",
        0x54 => "missing calibration",
        0x62 => "signal compare failure",
        0x64 => "signal plausibility failure",
        0x71 => "actuator stuck",
        0x87 => "missing message",
        0x96 => "component internal failure",
        0x10..=0x1F => "electrical circuit failure",
        0x20..=0x2F => "signal failure",
        0x30..=0x3F => "FM / PWM failure",
        0x40..=0x4F => "system internal failure",
        0x50..=0x5F => "system programming failure",
        0x60..=0x6F => "algorithm based failure",
        0x70..=0x7F => "mechanical failure",
        0x80..=0x8F => "bus signal / message failure",
        0x90..=0x9F => "component failure",
        _ => "manufacturer specific failure type",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::string::ToString;

    #[test]
    fn three_bytes_show_as_code_and_failure_type() {
        let d = UdsDtc::from_bytes([0x40, 0x35, 0x12]);
        assert_eq!(d.to_string(), "C0035-12");
        assert_eq!(d.failure_type_text(), "circuit short to battery");
        assert_eq!(d.to_u32(), 0x40_35_12);
        assert_eq!(UdsDtc::from_bytes(d.to_bytes()), d);
        assert_eq!(
            UdsDtc::from_bytes([0x90, 0x01, 0x13]).to_string(),
            "B1001-13"
        );
        assert_eq!(
            UdsDtc::from_bytes([0xC1, 0x00, 0x87]).to_string(),
            "U0100-87"
        );
        assert_eq!(failure_type_text(0x1A), "electrical circuit failure");
        assert_eq!(
            failure_type_text(0xF3),
            "manufacturer specific failure type"
        );
    }
}
