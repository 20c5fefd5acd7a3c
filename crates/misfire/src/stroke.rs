//! One power stroke: the teeth whose interval midpoint falls in the window
//! `[TDC_c, TDC_c + 720/N)` of cylinder `c` (thesis section 7.3.1.2, de-multiplexing), and
//! the stroke's peaks: the highest speed (section 6.2.1) and the longest tooth period
//! (section 6.2.7). Integer only: periods are compared by cross-multiplying with the teeth's
//! nominal angles, and one division per stroke turns them into speeds.
//!
//! The stroke's mean (segment) speed is the least-squares slope of angle over time through
//! *every* tooth edge of the window (the classifier's noise floor), not the
//! window angle over the time between two interpolated boundary crossings: each edge's
//! timestamp carries the timer's quantisation error (uniform, `q / sqrt 12`), and the slope of a
//! fit through `n` edges spread over the window has a relative error `sqrt(12 / n)` times
//! smaller than a difference of two boundary times divided by the window (for `n = 18` edges of
//! a 36-1 wheel's 180-degree window: 0.8 instead of 1.4 timer quanta over the window, and the
//! errors of consecutive windows are independent instead of sharing the boundary). The
//! per-edge work is three 32 x 32 -> 64-bit multiply-accumulates (no division); the fit's
//! one division is per stroke.

/// Speed in millidegrees per second of `interval_mdeg` swept in `period_ns`, saturating.
pub fn speed_mdeg_per_s(interval_mdeg: u32, period_ns: u64) -> u32 {
    if period_ns == 0 {
        return u32::MAX;
    }
    let s = crate::fastdiv::div_u64(u64::from(interval_mdeg) * 1_000_000_000, period_ns);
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
    /// Mean speed over the window: the least-squares slope of angle over time through all the
    /// window's tooth edges (module docs; window angle / window time when the window has fewer
    /// than three edges): the segment speed part 2's per-event metrics build on.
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
    fit: Fit,
}

/// Time unit of the fit: 16 ns (the timers of interest quantise to 0.1 .. 1 us), so that a
/// window's times fit in 32 bits up to 68 s and their squares' sums in 64 bits.
const FIT_SHIFT: u32 = 4;

/// Least-squares sums of (angle, time) over a window's tooth edges: angles in mdeg from the
/// window's TDC, times in `2^FIT_SHIFT` ns from the window's first edge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Fit {
    t0_ns: u64,
    n: u32,
    st: u64,
    stt: u64,
    sa: u64,
    sat: u64,
}

impl Fit {
    #[inline(always)]
    fn add(&mut self, angle_mdeg: u32, time_ns: u64) {
        if self.n == 0 {
            self.t0_ns = time_ns;
        }
        // 32-bit time and angle, 64-bit products and sums (UMULL / ADDS+ADC on a Cortex-M3).
        // The sums cannot wrap for a window shorter than about 10 s (the decoder declares a
        // stall long before); a wrapped fit of a garbage stream is caught by `speed`.
        let t = u32::try_from(time_ns.wrapping_sub(self.t0_ns) >> FIT_SHIFT).unwrap_or(u32::MAX);
        let t64 = u64::from(t);
        self.n = self.n.wrapping_add(1);
        self.st = self.st.wrapping_add(t64);
        self.stt = self.stt.wrapping_add(t64 * t64);
        self.sa = self.sa.wrapping_add(u64::from(angle_mdeg));
        self.sat = self.sat.wrapping_add(u64::from(angle_mdeg) * t64);
    }

    /// The slope in mdeg/s, `None` with fewer than three edges, a degenerate fit or sums out
    /// of range. Two 64-bit divisions, exact on the 32-bit hardware divide (`crate::fastdiv`;
    /// `mdeg / 16 ns -> mdeg / s` is `* 15625 * 4000`).
    fn speed(&self) -> Option<u32> {
        if self.n < 3 {
            return None;
        }
        let n = i64::from(self.n);
        let (sat, sa, st, stt) = (
            i64::try_from(self.sat).ok()?,
            i64::try_from(self.sa).ok()?,
            i64::try_from(self.st).ok()?,
            i64::try_from(self.stt).ok()?,
        );
        let num = n.checked_mul(sat)?.checked_sub(sa.checked_mul(st)?)?;
        let den = n.checked_mul(stt)?.checked_sub(st.checked_mul(st)?)?;
        if den <= 0 || num <= 0 {
            return None;
        }
        // Both positive from here: the unsigned divisions are the signed ones.
        let den = crate::fastdiv::div_u64_u32(den as u64, 4000);
        if den == 0 {
            return None;
        }
        let v = crate::fastdiv::div_u64(num.checked_mul(15_625)? as u64, den);
        u32::try_from(v).ok()
    }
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
            fit: Fit::default(),
        }
    }

    /// Adds one tooth interval (`period_ns` over `interval_mdeg`). Only `regular` intervals
    /// (one nominal pitch) take part in the peaks: as the thesis's microcontroller algorithm
    /// ignores its double tooth (section 6.2.7), the reference gap or half teeth are skipped,
    /// because a real sensor's edge timing around them is biased.
    /// `edge_ns` is the time of the interval's closing edge (it joins the window's speed fit at
    /// the angle `rel + interval / 2`).
    #[inline(always)]
    pub fn add(
        &mut self,
        period_ns: u32,
        interval_mdeg: u32,
        rel: u32,
        regular: bool,
        edge_ns: u64,
    ) {
        self.last_rel = rel;
        self.fit.add(rel.saturating_add(interval_mdeg / 2), edge_ns);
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
            segment_speed: {
                let ends = speed_mdeg_per_s(window_mdeg, end_ns.saturating_sub(self.start_ns));
                // The fit, unless it is implausible next to the boundary estimate (a wrapped
                // sum or a garbage stream): within a factor of 2.
                match self.fit.speed() {
                    Some(v) if v / 2 <= ends && ends / 2 <= v => v,
                    _ => ends,
                }
            },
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
        s.add(2_000_000, 10_000, 1, true, 2_000_000); // 5000 deg/s
        s.add(3_000_000, 20_000, 2, true, 5_000_000); // 6666 deg/s (normalised by its angle)
        s.add(1_000_000, 20_000, 2, false, 6_000_000); // the gap: ignored
        s.add(2_500_000, 10_000, 3, true, 8_500_000); // 4000 deg/s
        let o = s.finish(3, 8_500_000, 180_000);
        assert_eq!(o.max_speed, 6_666_666);
        assert_eq!(o.min_speed, 4_000_000);
        assert_eq!(o.teeth, 4);
        assert_eq!(speed_mdeg_per_s(10_000, 0), u32::MAX);
    }

    /// Edges of a steady 6000 deg/s stroke (one tooth per 10 deg, 18 edges), each true edge time
    /// shifted by a pseudo-random jitter (up to 0.3 us) and read by a timer of resolution `q_ns`.
    /// Returns the fit's and the boundary-time estimate's speed.
    fn steady(q_ns: u64, seed: &mut u64) -> (u32, u32) {
        let mut s = StrokeAcc::new(0, 0, true, 0);
        let pitch_ns = 10_000_000_000 / 6_000; // 10 deg at 6000 deg/s, ns
        let mut rand = |m: u64| {
            *seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (*seed >> 33) % m
        };
        let base = 1_000_000 + rand(10_000);
        let mut quant = |t: u64| (t + rand(300)) / q_ns * q_ns;
        let first = quant(base);
        let mut prev = first;
        for k in 1..=18u64 {
            let t = quant(base + k * pitch_ns);
            s.add(
                (t - prev) as u32,
                10_000,
                (k as u32) * 10_000 - 5_000,
                true,
                t,
            );
            prev = t;
        }
        let o = s.finish(1, prev, 180_000);
        (o.segment_speed, speed_mdeg_per_s(180_000, prev - first))
    }

    #[test]
    fn the_segment_speed_is_a_fit_through_every_edge() {
        let mut seed = 1;
        // Exact timestamps: the fit is the true speed.
        let (fit, _) = steady(1, &mut seed);
        assert!((i64::from(fit) - 6_000_000).abs() <= 10, "{fit}");
        // Quantised timestamps (a 0.5 us timer at 6000 deg/s): the fit's RMS error is about
        // sqrt(6 / 18) = 0.58 of the boundary-time estimate's.
        let (mut fit_sq, mut ends_sq) = (0f64, 0f64);
        for _ in 0..400 {
            let (fit, ends) = steady(500, &mut seed);
            fit_sq += (f64::from(fit) - 6e6).powi(2);
            ends_sq += (f64::from(ends) - 6e6).powi(2);
        }
        let ratio = (fit_sq / ends_sq).sqrt();
        assert!((0.45..0.7).contains(&ratio), "{ratio}");
    }
}
