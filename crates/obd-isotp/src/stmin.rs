//! Separation time STmin, the minimum gap between consecutive frames (ISO 15765-2 §9.6.5.4).

use obd_wire::Duration;

/// The raw STmin byte of a flow control frame (ISO 15765-2 §9.6.5.4, Table 20).
///
/// `0x00..=0x7F` are milliseconds, `0xF1..=0xF9` are 100-900 µs; every other value is
/// reserved and a sender that receives it uses the longest defined value, 127 ms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct StMin(pub u8);

impl StMin {
    /// No separation time: consecutive frames back to back.
    pub const ZERO: StMin = StMin(0);

    /// STmin of `ms` milliseconds (`ms <= 127`), or `None` (ISO 15765-2 Table 20, 0x00-0x7F).
    pub const fn from_millis(ms: u8) -> Option<StMin> {
        if ms <= 0x7F { Some(StMin(ms)) } else { None }
    }

    /// STmin of `n * 100` µs for `n` in `1..=9` (ISO 15765-2 Table 20, 0xF1-0xF9).
    pub const fn from_hundred_micros(n: u8) -> Option<StMin> {
        if n >= 1 && n <= 9 {
            Some(StMin(0xF0 + n))
        } else {
            None
        }
    }

    /// True for the reserved codes 0x80-0xF0 and 0xFA-0xFF (ISO 15765-2 Table 20).
    pub const fn is_reserved(self) -> bool {
        !matches!(self.0, 0x00..=0x7F | 0xF1..=0xF9)
    }

    /// The separation time a sender must honour; reserved codes give 127 ms
    /// (ISO 15765-2 §9.6.5.4).
    pub const fn duration(self) -> Duration {
        match self.0 {
            ms @ 0x00..=0x7F => Duration::from_millis(ms as u64),
            us @ 0xF1..=0xF9 => Duration::from_micros((us - 0xF0) as u64 * 100),
            _ => Duration::from_millis(0x7F),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_20_values() {
        assert_eq!(StMin(0x00).duration(), Duration::ZERO);
        assert_eq!(StMin(0x01).duration(), Duration::from_millis(1));
        assert_eq!(StMin(0x7F).duration(), Duration::from_millis(127));
        assert_eq!(StMin(0xF1).duration(), Duration::from_micros(100));
        assert_eq!(StMin(0xF9).duration(), Duration::from_micros(900));
        for reserved in [0x80u8, 0xA0, 0xF0, 0xFA, 0xFF] {
            assert!(StMin(reserved).is_reserved());
            assert_eq!(StMin(reserved).duration(), Duration::from_millis(127));
        }
        assert_eq!(StMin::from_millis(128), None);
        assert_eq!(StMin::from_hundred_micros(10), None);
        assert_eq!(StMin::from_hundred_micros(3), Some(StMin(0xF3)));
    }
}
