//! Crank tone wheels: missing-tooth wheels (36-1, 60-2, any N-M) and the thesis's 12+1 wheel
//! (12 teeth every 30 degrees plus one extra reference tooth midway between two of them,
//! thesis section 7.2).
//!
//! Angle convention (the tooth-event CSV's): crank angle 0 is the reference tooth — the extra
//! tooth of a `12+1` wheel, the first tooth after the gap of an `N-M` wheel. Angles are in
//! millidegrees so that the monitor's per-tooth path stays in integers.

/// Millidegrees in one crank revolution.
pub const REV_MDEG: u32 = 360_000;

/// Largest number of tooth positions a wheel may have.
pub const MAX_POSITIONS: u16 = 360;

/// A crank tone wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wheel {
    /// `positions` equally spaced tooth positions of which `missing` consecutive ones have no
    /// tooth (the gap), e.g. 36-1 or 60-2. Tooth 0 is the first tooth after the gap.
    MissingTooth {
        /// Tooth positions around the wheel (36 for a 36-1 wheel).
        positions: u16,
        /// Consecutive missing teeth forming the gap (1 for a 36-1 wheel).
        missing: u16,
    },
    /// `positions` equally spaced teeth plus one extra tooth midway between two of them
    /// (the thesis's 12+1 wheel). Tooth 0 is the extra tooth.
    ExtraTooth {
        /// Regular teeth around the wheel (12 for the thesis's wheel).
        positions: u16,
    },
}

/// Why a wheel description was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WheelError {
    /// Not of the form `N-M` or `N+1`.
    Syntax,
    /// Fewer than 2 or more than [`MAX_POSITIONS`] positions, no tooth left, or a gap so
    /// large that it cannot be told from a single missing edge.
    OutOfRange,
}

impl core::fmt::Display for WheelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            WheelError::Syntax => f.write_str(
                "not a tone wheel: write N-M (N tooth positions, M missing: 36-1, 60-2) or \
                 N+1 (N teeth and one extra: 12+1)",
            ),
            WheelError::OutOfRange => write!(
                f,
                "no such tone wheel: N-M needs 4 to {MAX_POSITIONS} positions and fewer than \
                 half of them missing, N+1 needs 2 to {MAX_POSITIONS} teeth"
            ),
        }
    }
}

impl Wheel {
    /// The thesis's wheel: 12 teeth every 30 degrees and one extra tooth.
    pub const THESIS_12_PLUS_1: Wheel = Wheel::ExtraTooth { positions: 12 };
    /// The common 36-1 wheel.
    pub const W36_1: Wheel = Wheel::MissingTooth {
        positions: 36,
        missing: 1,
    };
    /// The common 60-2 wheel.
    pub const W60_2: Wheel = Wheel::MissingTooth {
        positions: 60,
        missing: 2,
    };

    /// Parses `"36-1"`, `"60-2"`, `"12+1"` (any `N-M` or `N+1`).
    pub fn parse(s: &str) -> Result<Wheel, WheelError> {
        let s = s.trim();
        let (n, rest, extra) = if let Some((n, m)) = s.split_once('-') {
            (n, m, false)
        } else if let Some((n, m)) = s.split_once('+') {
            (n, m, true)
        } else {
            return Err(WheelError::Syntax);
        };
        // A number too large for a wheel is out of range, not a syntax error.
        let number = |t: &str| -> Result<u16, WheelError> {
            let v: u64 = t.trim().parse().map_err(|_| WheelError::Syntax)?;
            u16::try_from(v).map_err(|_| WheelError::OutOfRange)
        };
        let n = number(n)?;
        let m = number(rest)?;
        let wheel = if extra {
            if m != 1 {
                return Err(WheelError::OutOfRange);
            }
            Wheel::ExtraTooth { positions: n }
        } else {
            Wheel::MissingTooth {
                positions: n,
                missing: m,
            }
        };
        wheel.validate()?;
        Ok(wheel)
    }

    /// Checks the ranges documented on [`WheelError::OutOfRange`].
    pub fn validate(&self) -> Result<(), WheelError> {
        let ok = match *self {
            Wheel::MissingTooth { positions, missing } => {
                (4..=MAX_POSITIONS).contains(&positions)
                    && missing >= 1
                    && missing.saturating_mul(2) < positions
            }
            Wheel::ExtraTooth { positions } => (2..=MAX_POSITIONS).contains(&positions),
        };
        if ok {
            Ok(())
        } else {
            Err(WheelError::OutOfRange)
        }
    }

    /// Real teeth per revolution (edges the sensor sees per turn).
    pub const fn teeth(&self) -> u16 {
        match *self {
            Wheel::MissingTooth { positions, missing } => positions - missing,
            Wheel::ExtraTooth { positions } => positions + 1,
        }
    }

    /// Angle swept by the interval that ends at tooth `i` (from tooth `i - 1`, or from the
    /// last tooth for `i == 0`), in millidegrees: the pitch, `(M + 1)` pitches across the
    /// gap of an `N-M` wheel, half a pitch on both sides of the extra tooth of an `N+1`
    /// wheel. Returns `None` for `i >= teeth()`.
    pub const fn interval_mdeg(&self, i: u16) -> Option<u32> {
        let Some(here) = self.tooth_angle_mdeg(i) else {
            return None;
        };
        let prev_index = if i == 0 { self.teeth() - 1 } else { i - 1 };
        let Some(prev) = self.tooth_angle_mdeg(prev_index) else {
            return None;
        };
        Some(if here > prev {
            here - prev
        } else {
            here + REV_MDEG - prev
        })
    }

    /// Teeth missing from the gap (`M` of an `N-M` wheel; 0 for an `N+1` wheel).
    pub const fn missing(&self) -> u16 {
        match *self {
            Wheel::MissingTooth { missing, .. } => missing,
            Wheel::ExtraTooth { .. } => 0,
        }
    }

    /// Angle of tooth `i` (0-based from the reference, `i < teeth()`) in millidegrees.
    /// Returns `None` for `i >= teeth()`.
    pub const fn tooth_angle_mdeg(&self, i: u16) -> Option<u32> {
        if i >= self.teeth() {
            return None;
        }
        // 32-bit arithmetic where it cannot overflow (a 64-bit division is a library call on
        // a Cortex-M3, and this runs for every tooth).
        const SAFE: u16 = (u32::MAX / REV_MDEG) as u16;
        if let Wheel::ExtraTooth { positions: 0 } | Wheel::MissingTooth { positions: 0, .. } = *self
        {
            return None;
        }
        Some(match *self {
            Wheel::MissingTooth { positions, .. } if i <= SAFE => {
                (i as u32 * REV_MDEG) / positions as u32
            }
            Wheel::MissingTooth { positions, .. } => {
                ((i as u64 * REV_MDEG as u64) / positions as u64) as u32
            }
            Wheel::ExtraTooth { positions } => {
                let pitch = REV_MDEG / positions as u32;
                if i == 0 {
                    0
                } else {
                    pitch / 2 + (i as u32 - 1) * pitch
                }
            }
        })
    }
}

impl core::fmt::Display for Wheel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Wheel::MissingTooth { positions, missing } => write!(f, "{positions}-{missing}"),
            Wheel::ExtraTooth { positions } => write!(f, "{positions}+1"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_common_wheels() {
        assert_eq!(Wheel::parse("36-1"), Ok(Wheel::W36_1));
        assert_eq!(Wheel::parse("60-2"), Ok(Wheel::W60_2));
        assert_eq!(Wheel::parse("12+1"), Ok(Wheel::THESIS_12_PLUS_1));
        assert_eq!(Wheel::parse("12+2"), Err(WheelError::OutOfRange));
        assert_eq!(Wheel::parse("4-2"), Err(WheelError::OutOfRange));
        assert_eq!(Wheel::parse("x"), Err(WheelError::Syntax));
        assert_eq!(Wheel::parse("99999-1"), Err(WheelError::OutOfRange));
        assert_eq!(Wheel::parse("36-99999"), Err(WheelError::OutOfRange));
        assert_eq!(Wheel::parse("36--1"), Err(WheelError::Syntax));
    }

    #[test]
    fn wheel_errors_say_what_is_wrong_in_words() {
        use std::string::ToString;
        let e = Wheel::parse("99999-1").unwrap_err().to_string();
        assert!(
            e.contains("no such tone wheel") && e.contains("positions"),
            "{e}"
        );
        let e = Wheel::parse("36").unwrap_err().to_string();
        assert!(e.contains("N-M") && e.contains("36-1"), "{e}");
    }

    #[test]
    fn tooth_angles() {
        let w = Wheel::W36_1;
        assert_eq!(w.teeth(), 35);
        assert_eq!(w.tooth_angle_mdeg(1), Some(10_000));
        assert_eq!(w.tooth_angle_mdeg(34), Some(340_000));
        assert_eq!(w.tooth_angle_mdeg(35), None);
        let t = Wheel::THESIS_12_PLUS_1;
        assert_eq!(t.teeth(), 13);
        assert_eq!(t.tooth_angle_mdeg(0), Some(0));
        assert_eq!(t.tooth_angle_mdeg(1), Some(15_000));
        assert_eq!(t.tooth_angle_mdeg(12), Some(345_000));
        assert_eq!(w.interval_mdeg(0), Some(20_000));
        assert_eq!(w.interval_mdeg(1), Some(10_000));
        assert_eq!(t.interval_mdeg(0), Some(15_000));
        assert_eq!(t.interval_mdeg(1), Some(15_000));
        assert_eq!(t.interval_mdeg(2), Some(30_000));
        assert_eq!(Wheel::W60_2.interval_mdeg(0), Some(18_000));
    }
}
