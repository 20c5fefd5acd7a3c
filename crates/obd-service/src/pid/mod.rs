//! Service 01 (and 02) parameter IDs: the table of names, units and formulas, and the
//! decoder of one PID's data bytes (ISO 15031-5 Annex B).

mod data;
mod iter;
pub mod states;
mod table;

pub use data::{MAX_RAW, PidData, Value, Values};
pub use iter::{PidItem, PidIter, current_data, current_data_for, freeze_frame_data};
pub use table::PIDS;

use crate::unit::Unit;

/// One scaled value inside a PID's data: `raw * scale + offset`, where `raw` is the
/// big-endian integer of `width` bytes starting at byte `at` (A = 0), two's complement if
/// `signed` (ISO 15031-5 Annex B scaling columns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// Human-readable name.
    pub name: &'static str,
    /// Short name for command lines and JSON keys (`rpm`, `coolant`).
    pub short: &'static str,
    /// Unit of the scaled value.
    pub unit: Unit,
    /// Index of the first data byte (A = 0).
    pub at: u8,
    /// Number of bytes (1, 2 or 4).
    pub width: u8,
    /// Two's complement raw value.
    pub signed: bool,
    /// Multiplier applied to the raw value.
    pub scale: f32,
    /// Added after scaling.
    pub offset: f32,
}

impl Field {
    /// The raw integer of this field in `data`, `None` if `data` is too short.
    pub fn raw(&self, data: &[u8]) -> Option<i64> {
        let start = self.at as usize;
        let bytes = data.get(start..start + self.width as usize)?;
        let mut v: u64 = 0;
        for &b in bytes {
            v = (v << 8) | u64::from(b);
        }
        if self.signed {
            let bits = 8 * u32::from(self.width);
            let shift = 64 - bits;
            Some(((v << shift) as i64) >> shift)
        } else {
            Some(v as i64)
        }
    }

    /// The scaled value of this field in `data`, `None` if `data` is too short.
    pub fn value(&self, data: &[u8]) -> Option<f32> {
        self.raw(data)
            .map(|raw| raw as f32 * self.scale + self.offset)
    }
}

/// How a PID's data bytes are decoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PidKind {
    /// One or more linear [`Field`]s.
    Linear(&'static [Field]),
    /// PIDs 00, 20, 40, ...: supported-PID bitmap.
    Supported,
    /// PID 01: MIL, DTC count, readiness since DTCs were cleared.
    MonitorStatus,
    /// PID 41: monitor status this drive cycle.
    DriveCycle,
    /// PID 02 (service 02 only): the DTC that stored the freeze frame.
    FreezeDtc,
    /// PID 03: fuel system 1 and 2 status.
    FuelSystem,
    /// PID 12: commanded secondary air status.
    SecondaryAir,
    /// PID 13: oxygen sensors present, 2 banks × 4 sensors.
    O2Present2,
    /// PID 1D: oxygen sensors present, 4 banks × 2 sensors.
    O2Present4,
    /// PID 1C: OBD requirements the vehicle is designed to.
    ObdStandard,
    /// PID 1E: auxiliary input status (power take-off).
    AuxInput,
    /// PID 51: fuel type.
    FuelType,
}

/// What the crate knows about one PID.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidInfo {
    /// The PID number.
    pub pid: u8,
    /// Human-readable name.
    pub name: &'static str,
    /// Short name for command lines (`rpm`, `speed`, `coolant`).
    pub short: &'static str,
    /// Number of data bytes in a response.
    pub len: u8,
    /// How the data bytes are decoded.
    pub kind: PidKind,
}

/// The table entry for `pid`, if this crate knows it.
pub fn pid_info(pid: u8) -> Option<&'static PidInfo> {
    PIDS.binary_search_by_key(&pid, |p| p.pid)
        .ok()
        .map(|i| &PIDS[i])
}

/// Find a PID by its short name (`rpm`) or the short name of one of its values
/// (`o2s1_v`), ASCII case-insensitive.
pub fn pid_by_short(name: &str) -> Option<&'static PidInfo> {
    PIDS.iter().find(|p| {
        p.short.eq_ignore_ascii_case(name)
            || matches!(p.kind, PidKind::Linear(fs) if fs.iter().any(|f| f.short.eq_ignore_ascii_case(name)))
    })
}

/// Parse a PID given as two hex digits (`0C`, `0x0c`) or a short name (`rpm`).
pub fn parse_pid(text: &str) -> Option<u8> {
    let t = text.trim();
    let hex = t
        .strip_prefix("0x")
        .or_else(|| t.strip_prefix("0X"))
        .unwrap_or(t);
    if !hex.is_empty() && hex.len() <= 2 {
        if let Ok(v) = u8::from_str_radix(hex, 16) {
            return Some(v);
        }
    }
    pid_by_short(t).map(|p| p.pid)
}

/// Decode the data bytes of one PID (the bytes after the PID, or after the frame number in
/// service 02). Extra bytes beyond the PID's length are ignored; use [`current_data`] to
/// decode whole messages strictly.
pub fn decode_pid(pid: u8, data: &[u8]) -> Result<PidData, crate::DecodeError> {
    let info = pid_info(pid).ok_or(crate::DecodeError::UnknownPid(pid))?;
    data::decode(info, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_sorted_and_names_unique() {
        for w in PIDS.windows(2) {
            assert!(w[0].pid < w[1].pid);
        }
        let linear = PIDS
            .iter()
            .filter(|p| matches!(p.kind, PidKind::Linear(_)))
            .count();
        assert!(linear >= 40, "{linear} linear PIDs");
        for p in PIDS {
            assert_eq!(pid_by_short(p.short).map(|q| q.pid), Some(p.pid));
            if let PidKind::Linear(fs) = p.kind {
                for f in fs {
                    assert!(
                        f.at as usize + f.width as usize <= p.len as usize,
                        "{:02X}",
                        p.pid
                    );
                }
            }
        }
    }

    #[test]
    fn parses_pid_names() {
        assert_eq!(parse_pid("0C"), Some(0x0C));
        assert_eq!(parse_pid("0x0d"), Some(0x0D));
        assert_eq!(parse_pid("rpm"), Some(0x0C));
        assert_eq!(parse_pid("Coolant"), Some(0x05));
        assert_eq!(parse_pid("o2s2_trim"), Some(0x15));
        assert_eq!(parse_pid("nonsense"), None);
        assert_eq!(parse_pid("123"), None);
    }

    #[test]
    fn signed_fields() {
        let f = Field {
            name: "x",
            short: "x",
            unit: Unit::Pascal,
            at: 0,
            width: 2,
            signed: true,
            scale: 0.25,
            offset: 0.0,
        };
        assert_eq!(f.raw(&[0xFF, 0xFC]), Some(-4));
        assert_eq!(f.value(&[0xFF, 0xFC]), Some(-1.0));
        assert_eq!(f.raw(&[0xFF]), None);
    }
}
