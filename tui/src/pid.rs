//! Service 01 PIDs as the command line names them: by hex number (`0C`, `0x0C`) or by the
//! short name of obd-service's PID table (`rpm`, SAE J1979 Appendix B numbering).

use core::fmt;
use core::str::FromStr;

use obd_service::pid::{PIDS, pid_by_short, pid_info};

/// A service 01 parameter identifier (SAE J1979 Appendix B).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct Pid(pub u8);

/// The PIDs the Live screen offers before the car has said which it supports.
pub const COMMON_PIDS: &[u8] = &[
    0x04, 0x05, 0x06, 0x07, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F, 0x10, 0x11, 0x2F, 0x42,
];

impl Pid {
    /// The name the screens show (`PID 0x5A` for PIDs the table does not know).
    pub fn label(self) -> String {
        match pid_info(self.0) {
            Some(i) => i.name.to_string(),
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
        for (i, p) in COMMON_PIDS.iter().filter_map(|&p| pid_info(p)).enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(p.short)?;
        }
        write!(f, ", ... {} names in all)", PIDS.len())
    }
}

impl std::error::Error for PidError {}

impl FromStr for Pid {
    type Err = PidError;

    fn from_str(s: &str) -> Result<Self, PidError> {
        let t = s.trim();
        let hex = t
            .strip_prefix("0x")
            .or_else(|| t.strip_prefix("0X"))
            .unwrap_or(t);
        if (1..=2).contains(&hex.len()) && hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            if let Ok(v) = u8::from_str_radix(hex, 16) {
                return Ok(Pid(v));
            }
        }
        pid_by_short(t)
            .map(|p| Pid(p.pid))
            .ok_or_else(|| PidError(s.to_string()))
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
        assert_eq!("speed".parse(), Ok(Pid(0x0D)));
        assert!("100".parse::<Pid>().is_err());
        assert!("zz".parse::<Pid>().is_err());
        assert!("".parse::<Pid>().is_err());
        assert!("+1".parse::<Pid>().is_err());
    }

    #[test]
    fn common_pids_have_names() {
        for &p in COMMON_PIDS {
            let info = pid_info(p).expect("common PID in the table");
            assert_eq!(info.short.parse(), Ok(Pid(p)));
            assert!(!Pid(p).label().starts_with("PID 0x"));
        }
        assert_eq!(Pid(0xFE).label(), "PID 0xFE");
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
