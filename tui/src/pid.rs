//! Service 01 PIDs as the command line names them: by hex number (`0C`, `0x0C`) or by a short
//! name (`rpm`). Numbers and meanings are SAE J1979 Appendix B; the names are obdkit's.

use core::fmt;
use core::str::FromStr;

use crate::units::Unit;

/// A service 01 parameter identifier (SAE J1979 Appendix B).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct Pid(pub u8);

/// One entry of the short-name table: PID, CLI name, display name, unit.
#[derive(Clone, Copy, Debug)]
pub struct PidName {
    /// The PID number.
    pub pid: Pid,
    /// The name the command line accepts (`rpm`).
    pub short: &'static str,
    /// The name the screens show.
    pub long: &'static str,
    /// The SI unit J1979 defines for it.
    pub unit: Unit,
}

const fn n(pid: u8, short: &'static str, long: &'static str, unit: Unit) -> PidName {
    PidName {
        pid: Pid(pid),
        short,
        long,
        unit,
    }
}

/// The PIDs a mechanic asks for by name (SAE J1979 Appendix B numbering).
pub const PID_NAMES: &[PidName] = &[
    n(0x04, "load", "Calculated load", Unit::Percent),
    n(0x05, "coolant", "Coolant temperature", Unit::Celsius),
    n(0x06, "stft1", "Short term fuel trim B1", Unit::Percent),
    n(0x07, "ltft1", "Long term fuel trim B1", Unit::Percent),
    n(0x08, "stft2", "Short term fuel trim B2", Unit::Percent),
    n(0x09, "ltft2", "Long term fuel trim B2", Unit::Percent),
    n(0x0A, "fuel_pressure", "Fuel pressure", Unit::KiloPascal),
    n(0x0B, "map", "Intake manifold pressure", Unit::KiloPascal),
    n(0x0C, "rpm", "Engine speed", Unit::Rpm),
    n(0x0D, "speed", "Vehicle speed", Unit::KmPerHour),
    n(0x0E, "timing", "Timing advance", Unit::Degrees),
    n(0x0F, "iat", "Intake air temperature", Unit::Celsius),
    n(0x10, "maf", "Mass air flow", Unit::GramsPerSecond),
    n(0x11, "throttle", "Throttle position", Unit::Percent),
    n(0x1F, "runtime", "Run time since start", Unit::Seconds),
    n(
        0x21,
        "mil_distance",
        "Distance with MIL on",
        Unit::Kilometres,
    ),
    n(0x2F, "fuel_level", "Fuel level", Unit::Percent),
    n(
        0x31,
        "clear_distance",
        "Distance since codes cleared",
        Unit::Kilometres,
    ),
    n(0x33, "baro", "Barometric pressure", Unit::KiloPascal),
    n(0x3C, "cat_temp", "Catalyst temperature B1S1", Unit::Celsius),
    n(0x42, "voltage", "Control module voltage", Unit::Volts),
    n(0x43, "abs_load", "Absolute load", Unit::Percent),
    n(0x44, "lambda", "Commanded equivalence ratio", Unit::None),
    n(0x46, "ambient", "Ambient air temperature", Unit::Celsius),
    n(0x5C, "oil_temp", "Engine oil temperature", Unit::Celsius),
];

impl Pid {
    /// The table entry for this PID, if it has a short name.
    pub fn name(self) -> Option<&'static PidName> {
        PID_NAMES.iter().find(|e| e.pid == self)
    }

    /// The name the screens show (`PID 0x5A` for PIDs without a name).
    pub fn label(self) -> String {
        match self.name() {
            Some(e) => e.long.to_string(),
            None => format!("PID 0x{:02X}", self.0),
        }
    }
}

/// Why a PID argument was rejected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PidError(pub String);

impl fmt::Display for PidError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` is neither a hex PID (00-FF, e.g. 0C) nor a known name (",
            self.0
        )?;
        for (i, e) in PID_NAMES.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(e.short)?;
        }
        f.write_str(")")
    }
}

impl std::error::Error for PidError {}

impl FromStr for Pid {
    type Err = PidError;

    fn from_str(s: &str) -> Result<Self, PidError> {
        let t = s.trim();
        let lower = t.to_ascii_lowercase();
        if let Some(e) = PID_NAMES.iter().find(|e| e.short == lower) {
            return Ok(e.pid);
        }
        let hex = lower.strip_prefix("0x").unwrap_or(&lower);
        if (1..=2).contains(&hex.len()) && hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            if let Ok(v) = u8::from_str_radix(hex, 16) {
                return Ok(Pid(v));
            }
        }
        Err(PidError(s.to_string()))
    }
}

impl fmt::Display for Pid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:02X}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_and_names() {
        assert_eq!("0C".parse(), Ok(Pid(0x0C)));
        assert_eq!("0x0d".parse(), Ok(Pid(0x0D)));
        assert_eq!("c".parse(), Ok(Pid(0x0C)));
        assert_eq!("rpm".parse(), Ok(Pid(0x0C)));
        assert_eq!("RPM".parse(), Ok(Pid(0x0C)));
        assert_eq!("coolant".parse(), Ok(Pid(0x05)));
        assert!("100".parse::<Pid>().is_err());
        assert!("zz".parse::<Pid>().is_err());
        assert!("".parse::<Pid>().is_err());
        assert!("+1".parse::<Pid>().is_err());
    }

    #[test]
    fn names_are_unique_and_hex_free() {
        for (i, a) in PID_NAMES.iter().enumerate() {
            for b in &PID_NAMES[i + 1..] {
                assert_ne!(a.short, b.short);
                assert_ne!(a.pid, b.pid);
            }
            // A short name that also reads as hex would be ambiguous.
            assert!(a.short.len() > 2 || !a.short.bytes().all(|c| c.is_ascii_hexdigit()));
        }
    }

    #[test]
    fn error_lists_names() {
        let e = "revs".parse::<Pid>().unwrap_err().to_string();
        assert!(e.contains("rpm") && e.contains("coolant"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_input_never_panics(s in ".{0,12}") {
            let _ = s.parse::<Pid>();
        }

        #[test]
        fn every_byte_round_trips(b in 0u8..=255) {
            proptest::prop_assert_eq!(Pid(b).to_string().parse::<Pid>(), Ok(Pid(b)));
        }
    }
}
