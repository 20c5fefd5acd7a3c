//! Enumerated-state PIDs of service 01: 03 fuel system status, 12 secondary air, 13 / 1D
//! oxygen sensor locations, 1C OBD standard, 51 fuel type (ISO 15031-5 Annex B).

/// One fuel system's state (PID 03, byte A = system 1, byte B = system 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum FuelSystemState {
    /// 0x00: the system is not present.
    NotPresent,
    /// 0x01: open loop, not yet warm enough for closed loop.
    OpenLoopCold,
    /// 0x02: closed loop, using the oxygen sensor(s).
    ClosedLoop,
    /// 0x04: open loop because of driving conditions (power enrichment, deceleration).
    OpenLoopDriving,
    /// 0x08: open loop because a system fault was detected.
    OpenLoopFault,
    /// 0x10: closed loop, but a feedback sensor has a fault.
    ClosedLoopFault,
    /// Any other (invalid: more than one bit, or a reserved bit) value.
    Invalid(u8),
}

impl FuelSystemState {
    /// Decode one status byte.
    pub const fn from_byte(b: u8) -> Self {
        match b {
            0x00 => FuelSystemState::NotPresent,
            0x01 => FuelSystemState::OpenLoopCold,
            0x02 => FuelSystemState::ClosedLoop,
            0x04 => FuelSystemState::OpenLoopDriving,
            0x08 => FuelSystemState::OpenLoopFault,
            0x10 => FuelSystemState::ClosedLoopFault,
            other => FuelSystemState::Invalid(other),
        }
    }

    /// A short English description.
    pub const fn text(self) -> &'static str {
        match self {
            FuelSystemState::NotPresent => "not present",
            FuelSystemState::OpenLoopCold => "open loop (engine not warm yet)",
            FuelSystemState::ClosedLoop => "closed loop",
            FuelSystemState::OpenLoopDriving => "open loop (load or deceleration)",
            FuelSystemState::OpenLoopFault => "open loop (system fault)",
            FuelSystemState::ClosedLoopFault => "closed loop (feedback sensor fault)",
            FuelSystemState::Invalid(_) => "invalid",
        }
    }
}

/// PID 03: both fuel systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct FuelSystemStatus {
    /// Fuel system 1.
    pub system1: FuelSystemState,
    /// Fuel system 2.
    pub system2: FuelSystemState,
}

/// PID 12: where the secondary air is commanded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum SecondaryAir {
    /// 0x01: upstream of the first catalytic converter.
    Upstream,
    /// 0x02: downstream of the first catalytic converter.
    Downstream,
    /// 0x04: to the atmosphere, or off.
    Atmosphere,
    /// 0x08: pump commanded on for diagnostics.
    PumpOnForDiagnostics,
    /// Any other value.
    Invalid(u8),
}

impl SecondaryAir {
    /// Decode the status byte.
    pub const fn from_byte(b: u8) -> Self {
        match b {
            0x01 => SecondaryAir::Upstream,
            0x02 => SecondaryAir::Downstream,
            0x04 => SecondaryAir::Atmosphere,
            0x08 => SecondaryAir::PumpOnForDiagnostics,
            other => SecondaryAir::Invalid(other),
        }
    }
}

/// A bank / sensor position of an oxygen sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct O2Location {
    /// Bank number, from 1.
    pub bank: u8,
    /// Sensor number in the bank, from 1 (1 = before the catalyst).
    pub sensor: u8,
}

/// PIDs 13 and 1D: which oxygen sensors are fitted.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct O2SensorsPresent {
    /// The raw bitmap.
    pub mask: u8,
    /// Every fitted sensor.
    pub present: heapless::Vec<O2Location, 8>,
}

impl O2SensorsPresent {
    /// Decode PID 13 (`four_banks == false`: bits 0-3 bank 1 sensors 1-4, bits 4-7 bank 2)
    /// or PID 1D (`four_banks == true`: two bits per bank, banks 1-4).
    pub fn from_byte(mask: u8, four_banks: bool) -> Self {
        let per_bank = if four_banks { 2 } else { 4 };
        let mut present = heapless::Vec::new();
        for bit in 0..8u8 {
            if mask & (1 << bit) != 0 {
                let _ = present.push(O2Location {
                    bank: bit / per_bank + 1,
                    sensor: bit % per_bank + 1,
                });
            }
        }
        O2SensorsPresent { mask, present }
    }
}

/// PID 1C: the OBD requirements the vehicle or engine is certified to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct ObdStandard(pub u8);

impl ObdStandard {
    /// The name of the standard, as commonly listed for PID 1C values.
    pub const fn name(self) -> &'static str {
        match self.0 {
            1 => "OBD-II (California ARB)",
            2 => "OBD (US EPA)",
            3 => "OBD and OBD-II",
            4 => "OBD-I",
            5 => "not OBD compliant",
            6 => "EOBD (Europe)",
            7 => "EOBD and OBD-II",
            8 => "EOBD and OBD",
            9 => "EOBD, OBD and OBD-II",
            10 => "JOBD (Japan)",
            11 => "JOBD and OBD-II",
            12 => "JOBD and EOBD",
            13 => "JOBD, EOBD and OBD-II",
            17 => "Engine Manufacturer Diagnostics (EMD)",
            18 => "EMD+",
            19 => "Heavy duty OBD (child/partial)",
            20 => "Heavy duty OBD",
            21 => "World-wide harmonised OBD (WWH-OBD)",
            23 => "Heavy duty EOBD stage I without NOx control",
            24 => "Heavy duty EOBD stage I with NOx control",
            25 => "Heavy duty EOBD stage II without NOx control",
            26 => "Heavy duty EOBD stage II with NOx control",
            28 => "Brazil OBD phase 1",
            29 => "Brazil OBD phase 2",
            30 => "Korean OBD",
            31 => "India OBD I",
            32 => "India OBD II",
            33 => "Heavy duty EOBD stage VI",
            _ => "reserved",
        }
    }
}

/// PID 51: the fuel the vehicle uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct FuelType(pub u8);

impl FuelType {
    /// The name of the fuel type.
    pub const fn name(self) -> &'static str {
        match self.0 {
            0 => "not available",
            1 => "gasoline",
            2 => "methanol",
            3 => "ethanol",
            4 => "diesel",
            5 => "LPG",
            6 => "CNG",
            7 => "propane",
            8 => "electric",
            9 => "bi-fuel gasoline",
            10 => "bi-fuel methanol",
            11 => "bi-fuel ethanol",
            12 => "bi-fuel LPG",
            13 => "bi-fuel CNG",
            14 => "bi-fuel propane",
            15 => "bi-fuel electricity",
            16 => "bi-fuel electric and combustion",
            17 => "hybrid gasoline",
            18 => "hybrid ethanol",
            19 => "hybrid diesel",
            20 => "hybrid electric",
            21 => "hybrid electric and combustion",
            22 => "hybrid regenerative",
            23 => "bi-fuel diesel",
            _ => "reserved",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn o2_layouts() {
        let p = O2SensorsPresent::from_byte(0b0011_0011, false);
        assert_eq!(
            p.present.as_slice(),
            &[
                O2Location { bank: 1, sensor: 1 },
                O2Location { bank: 1, sensor: 2 },
                O2Location { bank: 2, sensor: 1 },
                O2Location { bank: 2, sensor: 2 },
            ]
        );
        let p = O2SensorsPresent::from_byte(0b1000_0001, true);
        assert_eq!(
            p.present.as_slice(),
            &[
                O2Location { bank: 1, sensor: 1 },
                O2Location { bank: 4, sensor: 2 }
            ]
        );
    }

    #[test]
    fn states() {
        assert_eq!(FuelSystemState::from_byte(2), FuelSystemState::ClosedLoop);
        assert_eq!(FuelSystemState::from_byte(3), FuelSystemState::Invalid(3));
        assert_eq!(ObdStandard(6).name(), "EOBD (Europe)");
        assert_eq!(FuelType(4).name(), "diesel");
        assert_eq!(SecondaryAir::from_byte(4), SecondaryAir::Atmosphere);
    }
}
