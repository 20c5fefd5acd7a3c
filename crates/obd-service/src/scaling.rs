//! Unit and scaling identifiers of service 06 test results on CAN (SAE J1979 / ISO 15031-5
//! Appendix E "unit and scaling ID definitions", unsigned 0x01-0x41 and signed 0x81-0xFE
//! as far as publicly documented; unknown IDs keep the raw value).

use crate::unit::Unit;

/// How to turn a 16-bit test value into a physical value.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct Scaling {
    /// The unit and scaling ID.
    pub id: u8,
    /// True if the raw value is two's complement.
    pub signed: bool,
    /// Physical value per count.
    pub factor: f32,
    /// Added after scaling.
    pub offset: f32,
    /// The unit; [`Unit::None`] for raw and for unknown IDs.
    pub unit: Unit,
    /// False if this crate does not know the ID (then factor 1, offset 0, unsigned).
    pub known: bool,
}

const fn s(id: u8, factor: f32, offset: f32, unit: Unit) -> Scaling {
    Scaling {
        id,
        signed: id >= 0x80,
        factor,
        offset,
        unit,
        known: true,
    }
}

impl Scaling {
    /// The scaling of unit and scaling ID `id`.
    pub const fn from_id(id: u8) -> Scaling {
        use Unit::*;
        match id {
            0x01 => s(id, 1.0, 0.0, None),
            0x02 => s(id, 0.1, 0.0, None),
            0x03 => s(id, 0.01, 0.0, None),
            0x04 => s(id, 0.001, 0.0, None),
            0x05 => s(id, 1.0 / 32768.0, 0.0, None),
            0x06 => s(id, 0.000_305, 0.0, None),
            0x07 => s(id, 0.25, 0.0, Rpm),
            0x08 => s(id, 0.01, 0.0, KmPerHour),
            0x09 => s(id, 1.0, 0.0, KmPerHour),
            0x0A => s(id, 0.122, 0.0, MilliVolt),
            0x0B => s(id, 0.001, 0.0, Volt),
            0x0C => s(id, 0.01, 0.0, Volt),
            0x0D => s(id, 1.0 / 256.0, 0.0, MilliAmpere),
            0x0E => s(id, 0.001, 0.0, Ampere),
            0x0F => s(id, 0.01, 0.0, Ampere),
            0x10 => s(id, 1.0, 0.0, MilliSecond),
            0x11 => s(id, 100.0, 0.0, MilliSecond),
            0x12 => s(id, 1.0, 0.0, Second),
            0x13 => s(id, 0.001, 0.0, Ohm),
            0x14 => s(id, 1.0, 0.0, Ohm),
            0x15 => s(id, 1000.0, 0.0, Ohm),
            0x16 => s(id, 0.1, -40.0, Celsius),
            0x17 => s(id, 0.01, 0.0, KiloPascal),
            0x18 => s(id, 0.0117, 0.0, KiloPascal),
            0x19 => s(id, 0.079, 0.0, KiloPascal),
            0x1A => s(id, 1.0, 0.0, KiloPascal),
            0x1B => s(id, 10.0, 0.0, KiloPascal),
            0x1C => s(id, 0.01, 0.0, Degree),
            0x1D => s(id, 0.5, 0.0, Degree),
            0x1E => s(id, 1.0 / 32768.0, 0.0, None),
            0x1F => s(id, 0.05, 0.0, None),
            0x20 => s(id, 1.0 / 256.0, 0.0, None),
            0x21 => s(id, 0.001, 0.0, Hertz),
            0x22 => s(id, 1.0, 0.0, Hertz),
            0x23 => s(id, 1000.0, 0.0, Hertz),
            0x24 => s(id, 1.0, 0.0, Count),
            0x25 => s(id, 1.0, 0.0, Kilometre),
            0x26 => s(id, 0.1, 0.0, MilliVoltPerMilliSecond),
            0x27 => s(id, 0.01, 0.0, GramsPerSecond),
            0x28 => s(id, 1.0, 0.0, GramsPerSecond),
            0x29 => s(id, 0.25, 0.0, PascalPerSecond),
            0x2A => s(id, 0.001, 0.0, KgPerHour),
            0x2B => s(id, 1.0, 0.0, Count),
            0x2C => s(id, 0.01, 0.0, GramsPerCylinder),
            0x2D => s(id, 0.01, 0.0, MilliGramsPerStroke),
            0x2E => s(id, 1.0, 0.0, Boolean),
            0x2F => s(id, 0.01, 0.0, Percent),
            0x30 => s(id, 100.0 / 65535.0, 0.0, Percent),
            0x31 => s(id, 0.001, 0.0, Litre),
            0x32 => s(id, 25.4 / 32768.0, 0.0, MilliMetre),
            0x33 => s(id, 1.0 / 4096.0, 0.0, None),
            0x34 => s(id, 1.0, 0.0, Minute),
            0x35 => s(id, 10.0, 0.0, MilliSecond),
            0x36 => s(id, 0.01, 0.0, Gram),
            0x37 => s(id, 0.1, 0.0, Gram),
            0x38 => s(id, 1.0, 0.0, Gram),
            0x39 => s(id, 0.01, -327.68, Percent),
            0x3A => s(id, 0.001, 0.0, Gram),
            0x3B => s(id, 0.0001, 0.0, Gram),
            0x3C => s(id, 0.1, 0.0, MicroSecond),
            0x3D => s(id, 0.01, 0.0, MilliAmpere),
            0x3E => s(id, 1.0 / 16384.0, 0.0, SquareMilliMetre),
            0x3F => s(id, 0.01, 0.0, Litre),
            0x40 => s(id, 1.0, 0.0, Ppm),
            0x41 => s(id, 0.01, 0.0, MicroAmpere),
            0x81 => s(id, 1.0, 0.0, None),
            0x82 => s(id, 0.1, 0.0, None),
            0x83 => s(id, 0.01, 0.0, None),
            0x84 => s(id, 0.001, 0.0, None),
            0x85 => s(id, 1.0 / 32768.0, 0.0, None),
            0x86 => s(id, 0.000_305, 0.0, None),
            0x8A => s(id, 0.122, 0.0, MilliVolt),
            0x8B => s(id, 0.001, 0.0, Volt),
            0x8C => s(id, 0.01, 0.0, Volt),
            0x8D => s(id, 1.0 / 256.0, 0.0, MilliAmpere),
            0x8E => s(id, 0.001, 0.0, Ampere),
            0x90 => s(id, 1.0, 0.0, MilliSecond),
            0x96 => s(id, 0.1, 0.0, Celsius),
            0x99 => s(id, 0.1, 0.0, KiloPascal),
            0x9C => s(id, 0.01, 0.0, Degree),
            0x9D => s(id, 0.5, 0.0, Degree),
            0xA8 => s(id, 1.0, 0.0, GramsPerSecond),
            0xA9 => s(id, 0.25, 0.0, PascalPerSecond),
            0xAD => s(id, 0.01, 0.0, MilliGramsPerStroke),
            0xAE => s(id, 0.1, 0.0, MilliGramsPerStroke),
            0xAF => s(id, 0.01, 0.0, Percent),
            0xB0 => s(id, 100.0 / 32767.0, 0.0, Percent),
            0xB1 => s(id, 2.0, 0.0, MilliVoltPerSecond),
            0xFC => s(id, 0.01, 0.0, KiloPascal),
            0xFD => s(id, 0.001, 0.0, KiloPascal),
            0xFE => s(id, 0.25, 0.0, Pascal),
            _ => Scaling {
                id,
                signed: id >= 0x80,
                factor: 1.0,
                offset: 0.0,
                unit: Unit::None,
                known: false,
            },
        }
    }

    /// The raw 16-bit value as the integer it encodes (sign-extended if signed).
    pub const fn raw(&self, v: u16) -> i32 {
        if self.signed {
            v as i16 as i32
        } else {
            v as i32
        }
    }

    /// The physical value of raw `v`.
    pub fn apply(&self, v: u16) -> f32 {
        self.raw(v) as f32 * self.factor + self.offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalings() {
        let t = Scaling::from_id(0x16);
        assert!((t.apply(0x0BB8) - 260.0).abs() < 0.01);
        assert_eq!(t.unit, Unit::Celsius);
        let v = Scaling::from_id(0x0B);
        assert!((v.apply(450) - 0.45).abs() < 1e-6);
        let sgn = Scaling::from_id(0x8B);
        assert!((sgn.apply(0xFFFF) + 0.001).abs() < 1e-6);
        assert_eq!(Scaling::from_id(0x24).apply(12), 12.0);
        let unknown = Scaling::from_id(0x70);
        assert!(!unknown.known);
        assert_eq!(unknown.apply(7), 7.0);
        assert!(Scaling::from_id(0xF0).signed);
    }
}
