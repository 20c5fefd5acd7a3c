//! Units of decoded values and the metric / imperial display conversion (SAE J1979 Appendix B
//! gives every PID in SI units; imperial is a display choice).

use serde::{Deserialize, Serialize};

/// The unit of a decoded value, as SAE J1979 defines it for the PID or Mode 06 test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Unit {
    /// No unit (counts, states).
    None,
    /// Revolutions per minute.
    Rpm,
    /// Kilometres per hour.
    KmPerHour,
    /// Degrees Celsius.
    Celsius,
    /// Percent.
    Percent,
    /// Kilopascal.
    KiloPascal,
    /// Grams per second (air flow).
    GramsPerSecond,
    /// Degrees (ignition timing, crank angle).
    Degrees,
    /// Volts.
    Volts,
    /// Seconds.
    Seconds,
    /// Kilometres.
    Kilometres,
    /// Minutes.
    Minutes,
    /// A count (misfires, warm-ups).
    Count,
}

/// Which system values are shown in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UnitSystem {
    /// SI units as the ECU reports them.
    #[default]
    Metric,
    /// Miles, mph, Fahrenheit, psi, lb/min.
    Imperial,
}

impl UnitSystem {
    /// The other system.
    pub fn toggled(self) -> Self {
        match self {
            UnitSystem::Metric => UnitSystem::Imperial,
            UnitSystem::Imperial => UnitSystem::Metric,
        }
    }
}

/// `value` in `unit` converted for display in `system`: the converted value and its symbol.
pub fn display(value: f64, unit: Unit, system: UnitSystem) -> (f64, &'static str) {
    match (unit, system) {
        (Unit::KmPerHour, UnitSystem::Imperial) => (value / 1.609_344, "mph"),
        (Unit::Celsius, UnitSystem::Imperial) => (value * 9.0 / 5.0 + 32.0, "°F"),
        (Unit::KiloPascal, UnitSystem::Imperial) => (value * 0.145_037_738, "psi"),
        (Unit::GramsPerSecond, UnitSystem::Imperial) => (value * 0.132_277_357, "lb/min"),
        (Unit::Kilometres, UnitSystem::Imperial) => (value / 1.609_344, "mi"),
        (u, _) => (value, symbol(u)),
    }
}

/// The SI symbol of a unit.
pub fn symbol(unit: Unit) -> &'static str {
    match unit {
        Unit::None | Unit::Count => "",
        Unit::Rpm => "rpm",
        Unit::KmPerHour => "km/h",
        Unit::Celsius => "°C",
        Unit::Percent => "%",
        Unit::KiloPascal => "kPa",
        Unit::GramsPerSecond => "g/s",
        Unit::Degrees => "°",
        Unit::Volts => "V",
        Unit::Seconds => "s",
        Unit::Kilometres => "km",
        Unit::Minutes => "min",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-3
    }

    #[test]
    fn imperial_conversions() {
        let (v, s) = display(100.0, Unit::Celsius, UnitSystem::Imperial);
        assert!(close(v, 212.0) && s == "°F");
        let (v, s) = display(100.0, Unit::KmPerHour, UnitSystem::Imperial);
        assert!(close(v, 62.137) && s == "mph");
        let (v, s) = display(101.325, Unit::KiloPascal, UnitSystem::Imperial);
        assert!(close(v, 14.696) && s == "psi");
        let (v, s) = display(1.609_344, Unit::Kilometres, UnitSystem::Imperial);
        assert!(close(v, 1.0) && s == "mi");
    }

    #[test]
    fn metric_is_identity() {
        assert_eq!(
            display(850.0, Unit::Rpm, UnitSystem::Metric),
            (850.0, "rpm")
        );
        assert_eq!(
            display(90.0, Unit::Celsius, UnitSystem::Metric),
            (90.0, "°C")
        );
        assert_eq!(
            display(850.0, Unit::Rpm, UnitSystem::Imperial),
            (850.0, "rpm")
        );
    }
}
