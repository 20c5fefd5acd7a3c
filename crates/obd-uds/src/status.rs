//! The DTC status byte of ISO 14229-1 Annex D.2: eight bits, each with its own meaning.

/// A DTC status byte (ISO 14229-1 D.2, `DTCStatusMask` / `statusOfDTC`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct DtcStatus(pub u8);

/// The eight bits, bit 0 first, with their ISO 14229-1 D.2 names and a mechanic's words.
pub const BITS: [(&str, &str); 8] = [
    ("testFailed", "failing now"),
    ("testFailedThisOperationCycle", "failed this drive"),
    ("pendingDTC", "pending"),
    ("confirmedDTC", "confirmed (stored)"),
    (
        "testNotCompletedSinceLastClear",
        "test not run since clearing",
    ),
    ("testFailedSinceLastClear", "failed since clearing"),
    (
        "testNotCompletedThisOperationCycle",
        "test not run this drive",
    ),
    ("warningIndicatorRequested", "warning lamp on"),
];

impl DtcStatus {
    /// Bit 0 testFailed: the most recent test failed (D.2.2).
    pub const fn test_failed(self) -> bool {
        self.0 & 0x01 != 0
    }
    /// Bit 1 testFailedThisOperationCycle (D.2.3).
    pub const fn failed_this_cycle(self) -> bool {
        self.0 & 0x02 != 0
    }
    /// Bit 2 pendingDTC: failed in the current or last operation cycle (D.2.4).
    pub const fn pending(self) -> bool {
        self.0 & 0x04 != 0
    }
    /// Bit 3 confirmedDTC: stored after the ECU's confirmation threshold (D.2.5).
    pub const fn confirmed(self) -> bool {
        self.0 & 0x08 != 0
    }
    /// Bit 4 testNotCompletedSinceLastClear (D.2.6).
    pub const fn not_completed_since_clear(self) -> bool {
        self.0 & 0x10 != 0
    }
    /// Bit 5 testFailedSinceLastClear (D.2.7).
    pub const fn failed_since_clear(self) -> bool {
        self.0 & 0x20 != 0
    }
    /// Bit 6 testNotCompletedThisOperationCycle (D.2.8).
    pub const fn not_completed_this_cycle(self) -> bool {
        self.0 & 0x40 != 0
    }
    /// Bit 7 warningIndicatorRequested: the ECU asks for its warning lamp (D.2.9).
    pub const fn warning_indicator(self) -> bool {
        self.0 & 0x80 != 0
    }
    /// The set bits' ISO names and words, bit 0 first.
    pub fn set_bits(self) -> impl Iterator<Item = (&'static str, &'static str)> {
        BITS.into_iter()
            .enumerate()
            .filter(move |(i, _)| self.0 & (1 << i) != 0)
            .map(|(_, b)| b)
    }
    /// One short word for a list: `confirmed`, `pending`, or `history` (failed since clear
    /// only), `inactive` otherwise.
    pub const fn summary(self) -> &'static str {
        if self.confirmed() {
            "confirmed"
        } else if self.pending() {
            "pending"
        } else if self.failed_since_clear() {
            "history"
        } else {
            "inactive"
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_decode() {
        let s = DtcStatus(0x2F);
        assert!(s.test_failed() && s.failed_this_cycle() && s.pending() && s.confirmed());
        assert!(!s.not_completed_since_clear() && s.failed_since_clear());
        assert!(!s.not_completed_this_cycle() && !s.warning_indicator());
        assert_eq!(s.set_bits().count(), 5);
        assert_eq!(s.summary(), "confirmed");
        assert_eq!(DtcStatus(0x04).summary(), "pending");
        assert_eq!(DtcStatus(0x20).summary(), "history");
        assert_eq!(DtcStatus(0x50).summary(), "inactive");
        assert!(DtcStatus(0x80).warning_indicator());
        assert_eq!(DtcStatus(0x80).set_bits().next(), Some(BITS[7]));
    }
}
