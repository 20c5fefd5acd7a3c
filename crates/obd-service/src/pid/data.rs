//! Decoded PID data: scaled values with units, or the structured PIDs.

use super::states::{
    FuelSystemState, FuelSystemStatus, FuelType, O2SensorsPresent, ObdStandard, SecondaryAir,
};
use super::{PidInfo, PidKind};
use crate::dtc::Dtc;
use crate::error::DecodeError;
use crate::monitor::MonitorStatus;
use crate::unit::Unit;

/// One named, scaled value.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct Value {
    /// Human-readable name.
    pub name: &'static str,
    /// Short name (`rpm`).
    pub short: &'static str,
    /// The scaled value.
    pub value: f32,
    /// Its unit.
    pub unit: Unit,
}

impl Value {
    /// The same value in imperial units (unchanged where there is no imperial unit).
    pub fn imperial(&self) -> Value {
        let (value, unit) = self.unit.to_imperial(self.value);
        Value {
            value,
            unit,
            ..*self
        }
    }
}

/// The values of a linear PID (at most four, PID 4F).
pub type Values = heapless::Vec<Value, 4>;

/// What one PID's data bytes mean.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum PidData {
    /// One or more scaled values.
    Values(Values),
    /// A supported-PID bitmap for PIDs `base+1 ..= base+0x20`.
    Supported {
        /// The range PID (0x00, 0x20, ...).
        base: u8,
        /// The four bitmap bytes.
        bitmap: [u8; 4],
    },
    /// PID 01 or 41.
    Monitors(MonitorStatus),
    /// PID 02 in service 02: the DTC that stored the frame, `None` for `00 00` (no frame).
    FreezeDtc(Option<Dtc>),
    /// PID 03.
    FuelSystem(FuelSystemStatus),
    /// PID 12.
    SecondaryAir(SecondaryAir),
    /// PID 13 or 1D.
    O2Present(O2SensorsPresent),
    /// PID 1C.
    ObdStandard(ObdStandard),
    /// PID 1E: power take-off active.
    PowerTakeOff(bool),
    /// PID 51.
    FuelType(FuelType),
    /// A PID this crate does not know, alone in its message: the data bytes as sent.
    Raw(heapless::Vec<u8, MAX_RAW>),
}

/// The most data bytes kept for an unknown PID.
pub const MAX_RAW: usize = 32;

pub(super) fn decode(info: &PidInfo, data: &[u8]) -> Result<PidData, DecodeError> {
    let len = info.len as usize;
    if data.len() < len {
        return Err(DecodeError::TooShort {
            needed: len,
            found: data.len(),
        });
    }
    let d = &data[..len];
    Ok(match info.kind {
        PidKind::Linear(fields) => {
            let mut values = Values::new();
            for f in fields {
                let value = f.value(d).ok_or(DecodeError::TooShort {
                    needed: f.at as usize + f.width as usize,
                    found: d.len(),
                })?;
                values
                    .push(Value {
                        name: f.name,
                        short: f.short,
                        value,
                        unit: f.unit,
                    })
                    .map_err(|_| DecodeError::TooMany)?;
            }
            PidData::Values(values)
        }
        PidKind::Supported => PidData::Supported {
            base: info.pid,
            bitmap: [d[0], d[1], d[2], d[3]],
        },
        PidKind::MonitorStatus => {
            PidData::Monitors(MonitorStatus::from_bytes([d[0], d[1], d[2], d[3]], true))
        }
        PidKind::DriveCycle => {
            PidData::Monitors(MonitorStatus::from_bytes([d[0], d[1], d[2], d[3]], false))
        }
        PidKind::FreezeDtc => {
            let dtc = Dtc::from_bytes(d[0], d[1]);
            PidData::FreezeDtc((dtc.0 != 0).then_some(dtc))
        }
        PidKind::FuelSystem => PidData::FuelSystem(FuelSystemStatus {
            system1: FuelSystemState::from_byte(d[0]),
            system2: FuelSystemState::from_byte(d[1]),
        }),
        PidKind::SecondaryAir => PidData::SecondaryAir(SecondaryAir::from_byte(d[0])),
        PidKind::O2Present2 => PidData::O2Present(O2SensorsPresent::from_byte(d[0], false)),
        PidKind::O2Present4 => PidData::O2Present(O2SensorsPresent::from_byte(d[0], true)),
        PidKind::ObdStandard => PidData::ObdStandard(ObdStandard(d[0])),
        PidKind::AuxInput => PidData::PowerTakeOff(d[0] & 0x01 != 0),
        PidKind::FuelType => PidData::FuelType(FuelType(d[0])),
    })
}

impl PidData {
    /// The first scaled value, if this PID has any (`rpm` for PID 0C).
    pub fn first_value(&self) -> Option<&Value> {
        match self {
            PidData::Values(v) => v.first(),
            _ => None,
        }
    }
}
