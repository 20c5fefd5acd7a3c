//! One power stroke: the teeth whose interval midpoint falls in the window
//! `[TDC_c, TDC_c + 720/N)` of cylinder `c` (thesis section 7.3.1.2, de-multiplexing), and
//! the stroke's peaks: the highest speed (section 6.2.1) and the longest tooth period
//! (section 6.2.7). Integer only: periods are compared by cross-multiplying with the teeth's
//! nominal angles, and one division per stroke turns them into speeds.

/// Speed in millidegrees per second of `interval_mdeg` swept in `period_ns`, saturating.
pub fn speed_mdeg_per_s(interval_mdeg: u32, period_ns: u64) -> u32 {
    if period_ns == 0 {
        return u32::MAX;
    }
    let s = u64::from(interval_mdeg) * 1_000_000_000 / period_ns;
    u32::try_from(s).unwrap_or(u32::MAX)
}

/// What the monitor observed over one power stroke. Speeds are in mdeg/s (1 rpm = 6000).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct StrokeObservation {
    /// Cylinder number (1-based).
    pub cylinder: u8,
    /// Position of the cylinder in the firing order (0 = first).
    pub position: u8,
    /// Time of the cylinder's firing TDC, ns, interpolated between teeth (the window start;
    /// extrapolated from it when the windows are shifted).
    pub tdc_time_ns: u64,
    /// Time of the window's start, ns (equal to `tdc_time_ns` without a window shift; the
    /// previous window's `end_time_ns` when the strokes are consecutive).
    pub start_time_ns: u64,
    /// Time of the window's end (the next window's start), ns.
    pub end_time_ns: u64,
    /// Highest instantaneous (tooth) speed in the window.
    pub max_speed: u32,
    /// Lowest instantaneous speed = the longest normalised tooth period (section 6.2.7).
    pub min_speed: u32,
    /// Mean speed over the window (window angle / window time): the segment speed part 2's
    /// per-event metrics build on.
    pub segment_speed: u32,
    /// Tooth intervals that fell in the window.
    pub teeth: u16,
}

/// The accumulator of the stroke in progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct StrokeAcc {
    pub position: u8,
    pub start_ns: u64,
    /// Whether the window's start was seen (otherwise the stroke is not used).
    pub valid: bool,
    /// Relative angle (from this window's TDC) of the last interval midpoint.
    pub last_rel: u32,
    fast: (u32, u32),
    slow: (u32, u32),
    teeth: u16,
    peaks: u16,
}

impl StrokeAcc {
    pub fn new(position: u8, start_ns: u64, valid: bool, rel: u32) -> Self {
        StrokeAcc {
            position,
            start_ns,
            valid,
            last_rel: rel,
            fast: (u32::MAX, 1),
            slow: (0, 1),
            teeth: 0,
            peaks: 0,
        }
    }

    /// Adds one tooth interval (`period_ns` over `interval_mdeg`). Only `regular` intervals
    /// (one nominal pitch) take part in the peaks: as the thesis's microcontroller algorithm
    /// ignores its double tooth (section 6.2.7), the reference gap or half teeth are skipped,
    /// because a real sensor's edge timing around them is biased.
    pub fn add(&mut self, period_ns: u32, interval_mdeg: u32, rel: u32, regular: bool) {
        self.last_rel = rel;
        self.teeth = self.teeth.saturating_add(1);
        if !regular {
            return;
        }
        self.peaks = self.peaks.saturating_add(1);
        let p = u64::from(period_ns);
        let a = u64::from(interval_mdeg.max(1));
        // period / angle < fast.0 / fast.1  <=>  period * fast.1 < fast.0 * angle
        if p * u64::from(self.fast.1) < u64::from(self.fast.0) * a {
            self.fast = (period_ns, interval_mdeg.max(1));
        }
        if p * u64::from(self.slow.1) > u64::from(self.slow.0) * a {
            self.slow = (period_ns, interval_mdeg.max(1));
        }
    }

    /// Closes the stroke at `end_ns`.
    pub fn finish(&self, cylinder: u8, end_ns: u64, window_mdeg: u32) -> StrokeObservation {
        let max_speed = if self.peaks == 0 {
            0
        } else {
            speed_mdeg_per_s(self.fast.1, u64::from(self.fast.0))
        };
        let min_speed = if self.peaks == 0 {
            0
        } else {
            speed_mdeg_per_s(self.slow.1, u64::from(self.slow.0))
        };
        StrokeObservation {
            cylinder,
            position: self.position,
            tdc_time_ns: self.start_ns,
            start_time_ns: self.start_ns,
            end_time_ns: end_ns,
            max_speed,
            min_speed,
            segment_speed: speed_mdeg_per_s(window_mdeg, end_ns.saturating_sub(self.start_ns)),
            teeth: self.teeth,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_are_normalised_by_tooth_angle() {
        let mut s = StrokeAcc::new(0, 0, true, 0);
        s.add(2_000_000, 10_000, 1, true); // 5000 deg/s
        s.add(3_000_000, 20_000, 2, true); // 6666 deg/s (normalised by its angle)
        s.add(1_000_000, 20_000, 2, false); // the gap: ignored
        s.add(2_500_000, 10_000, 3, true); // 4000 deg/s
        let o = s.finish(3, 8_500_000, 180_000);
        assert_eq!(o.max_speed, 6_666_666);
        assert_eq!(o.min_speed, 4_000_000);
        assert_eq!(o.segment_speed, 21_176_470);
        assert_eq!(o.teeth, 4);
        assert_eq!(speed_mdeg_per_s(10_000, 0), u32::MAX);
    }
}
