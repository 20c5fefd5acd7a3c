//! The J1939 parameters `obdkit live` reads from a truck, by name: which SPN, in which
//! parameter group (SAE J1939-71), with which unit, and how to decode it with
//! `obd_j1939::params`. The names are obdkit's; the J1979 names of the same quantities
//! (`rpm`, `coolant`, `odometer`, ...) and the SPN numbers are accepted too.

use core::fmt;
use core::str::FromStr;

use obd_j1939::Pgn;
use obd_j1939::params::{Eec1, EngineHours, Et1, FuelEconomy, Param, VehicleDistance};

/// One parameter obdkit reads from a J1939 engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum TruckParam {
    /// SPN 190 engine speed (EEC1).
    EngineSpeed,
    /// SPN 513 actual engine percent torque (EEC1).
    Torque,
    /// SPN 110 engine coolant temperature (ET1).
    Coolant,
    /// SPN 175 engine oil temperature 1 (ET1).
    OilTemp,
    /// SPN 247 engine total hours of operation (HOURS, on request).
    Hours,
    /// SPN 245 total vehicle distance (VD, on request).
    Distance,
    /// SPN 244 trip distance (VD, on request).
    TripDistance,
    /// SPN 183 engine fuel rate (LFE).
    FuelRate,
    /// SPN 184 instantaneous fuel economy (LFE).
    FuelEconomy,
    /// SPN 185 average fuel economy (LFE).
    AverageEconomy,
    /// SPN 51 throttle position (LFE).
    Throttle,
}

/// (parameter, name, other names accepted, SPN).
const TABLE: [(TruckParam, &str, &[&str], u32); 11] = [
    (
        TruckParam::EngineSpeed,
        "engine-speed",
        &["rpm", "0c", "speed-engine"],
        190,
    ),
    (TruckParam::Torque, "torque", &["actual-torque", "62"], 513),
    (TruckParam::Coolant, "coolant", &["coolant-temp", "05"], 110),
    (TruckParam::OilTemp, "oil-temp", &["oil_temp", "5c"], 175),
    (TruckParam::Hours, "hours", &["engine-hours"], 247),
    (
        TruckParam::Distance,
        "distance",
        &["odometer", "total-distance", "a6"],
        245,
    ),
    (TruckParam::TripDistance, "trip", &["trip-distance"], 244),
    (TruckParam::FuelRate, "fuel-rate", &["fuel_rate", "5e"], 183),
    (TruckParam::FuelEconomy, "fuel-economy", &["economy"], 184),
    (
        TruckParam::AverageEconomy,
        "average-economy",
        &["avg-economy"],
        185,
    ),
    (TruckParam::Throttle, "throttle", &["11"], 51),
];

impl TruckParam {
    /// Every parameter, in the order `obdkit live` lists them.
    pub const ALL: [TruckParam; 11] = [
        TruckParam::EngineSpeed,
        TruckParam::Torque,
        TruckParam::Coolant,
        TruckParam::OilTemp,
        TruckParam::Hours,
        TruckParam::Distance,
        TruckParam::TripDistance,
        TruckParam::FuelRate,
        TruckParam::FuelEconomy,
        TruckParam::AverageEconomy,
        TruckParam::Throttle,
    ];

    fn row(self) -> &'static (TruckParam, &'static str, &'static [&'static str], u32) {
        match TABLE.iter().find(|r| r.0 == self) {
            Some(r) => r,
            None => &TABLE[0],
        }
    }

    /// obdkit's name (`engine-speed`).
    pub fn name(self) -> &'static str {
        self.row().1
    }

    /// The SPN (SAE J1939-71).
    pub fn spn(self) -> u32 {
        self.row().3
    }

    /// The SPN's name from `obd_j1939`'s table (`data/spn.tsv`).
    pub fn description(self) -> &'static str {
        obd_j1939::Spn::new(self.spn())
            .and_then(|s| s.name())
            .unwrap_or("")
    }

    /// The parameter group that carries it (SAE J1939-71).
    pub fn pgn(self) -> Pgn {
        match self {
            TruckParam::EngineSpeed | TruckParam::Torque => Pgn::EEC1,
            TruckParam::Coolant | TruckParam::OilTemp => Pgn::ET1,
            TruckParam::Hours => Pgn::ENGINE_HOURS,
            TruckParam::Distance | TruckParam::TripDistance => Pgn::VEHICLE_DISTANCE,
            TruckParam::FuelRate
            | TruckParam::FuelEconomy
            | TruckParam::AverageEconomy
            | TruckParam::Throttle => Pgn::LFE,
        }
    }

    /// True when the group is sent only on request (SAE J1939-71: HOURS and VD), so the
    /// tool asks for it instead of waiting for a broadcast.
    pub fn on_request(self) -> bool {
        matches!(self.pgn(), Pgn::ENGINE_HOURS | Pgn::VEHICLE_DISTANCE)
    }

    /// The unit of the value.
    pub fn unit(self) -> &'static str {
        match self {
            TruckParam::EngineSpeed => "rpm",
            TruckParam::Coolant | TruckParam::OilTemp => "°C",
            TruckParam::Hours => "h",
            TruckParam::Distance | TruckParam::TripDistance => "km",
            TruckParam::FuelRate => "L/h",
            TruckParam::FuelEconomy | TruckParam::AverageEconomy => "km/L",
            TruckParam::Throttle | TruckParam::Torque => "%",
        }
    }

    /// The value in the group's 8 data bytes (`obd_j1939::params`); a group that does not
    /// decode is [`Param::Error`].
    pub fn decode(self, data: &[u8]) -> Param<f64> {
        let bad = Param::Error;
        match self {
            TruckParam::EngineSpeed => Eec1::decode(data).map_or(bad, |p| p.engine_speed),
            TruckParam::Torque => Eec1::decode(data).map_or(bad, |p| p.actual_torque),
            TruckParam::Coolant => Et1::decode(data).map_or(bad, |p| p.coolant_temp),
            TruckParam::OilTemp => Et1::decode(data).map_or(bad, |p| p.oil_temp),
            TruckParam::Hours => EngineHours::decode(data).map_or(bad, |p| p.hours),
            TruckParam::Distance => VehicleDistance::decode(data).map_or(bad, |p| p.total_km),
            TruckParam::TripDistance => VehicleDistance::decode(data).map_or(bad, |p| p.trip_km),
            TruckParam::FuelRate => FuelEconomy::decode(data).map_or(bad, |p| p.fuel_rate_l_h),
            TruckParam::FuelEconomy => {
                FuelEconomy::decode(data).map_or(bad, |p| p.instantaneous_km_l)
            }
            TruckParam::AverageEconomy => FuelEconomy::decode(data).map_or(bad, |p| p.average_km_l),
            TruckParam::Throttle => FuelEconomy::decode(data).map_or(bad, |p| p.throttle_percent),
        }
    }
}

impl fmt::Display for TruckParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is no J1939 parameter obdkit reads.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownParam(pub String);

impl fmt::Display for UnknownParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = TruckParam::ALL.iter().map(|p| p.name()).collect();
        write!(
            f,
            "{:?} is not a J1939 parameter obdkit reads (one of {}, or its SPN)",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownParam {}

impl FromStr for TruckParam {
    type Err = UnknownParam;

    /// A name, another accepted name (the J1979 short name or hex PID of the same
    /// quantity), or the SPN number (`spn190` or `190`, three digits or more).
    fn from_str(s: &str) -> Result<Self, UnknownParam> {
        let l = s.trim().to_ascii_lowercase().replace('_', "-");
        let raw = s.trim().to_ascii_lowercase();
        let digits = l.strip_prefix("spn").unwrap_or(&l);
        let spn = (digits.len() >= 2
            && digits.bytes().all(|b| b.is_ascii_digit())
            && (l.starts_with("spn") || digits.len() >= 3))
            .then(|| digits.parse::<u32>().ok())
            .flatten();
        TABLE
            .iter()
            .find(|r| r.1 == l || r.2.iter().any(|a| *a == raw || *a == l) || spn == Some(r.3))
            .map(|r| r.0)
            .ok_or_else(|| UnknownParam(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_aliases_and_spns() {
        for p in TruckParam::ALL {
            assert_eq!(p.name().parse::<TruckParam>(), Ok(p));
            assert_eq!(format!("spn{}", p.spn()).parse::<TruckParam>(), Ok(p));
            assert!(!p.description().is_empty(), "{p}");
        }
        assert_eq!("rpm".parse(), Ok(TruckParam::EngineSpeed));
        assert_eq!("0C".parse(), Ok(TruckParam::EngineSpeed));
        assert_eq!("odometer".parse(), Ok(TruckParam::Distance));
        assert_eq!("190".parse(), Ok(TruckParam::EngineSpeed));
        assert_eq!("fuel_rate".parse(), Ok(TruckParam::FuelRate));
        let e = "boost".parse::<TruckParam>().unwrap_err().to_string();
        assert!(e.contains("boost") && e.contains("hours"), "{e}");
    }

    #[test]
    fn decodes_the_groups() {
        // 1000 rpm = 8000 × 0.125.
        let eec1 = [0xF0, 125, 125, 0x40, 0x1F, 0, 0xFF, 125];
        assert_eq!(TruckParam::EngineSpeed.decode(&eec1), Param::Value(1000.0));
        assert_eq!(
            TruckParam::Coolant.decode(&[130, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF]),
            Param::Value(90.0)
        );
        assert_eq!(TruckParam::Coolant.decode(&[1, 2]), Param::Error);
    }
}
