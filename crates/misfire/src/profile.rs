//! Profile correction (issue 3, item 2): per-cylinder corrections of the segment speeds and of
//! the thesis's per-stroke peaks, learned on a healthy (or fuel-cut) stretch.
//!
//! A tone wheel's tooth-spacing error makes each stroke window span a slightly different true
//! angle than its nominal `720/N` degrees, so its mean (segment) speed is biased by a fixed
//! factor; the peaks (one tooth interval) are biased by that tooth's error. On a healthy engine
//! every cylinder does the same work, so the learned factor of cylinder `c` is the mean over
//! the learning cycles of `mean_of_cycle / value_c` (Q24 for the segment speeds: at high speed
//! a stroke's healthy spread is a few tens of ppm, and Q16's 15 ppm step would itself bias the
//! trend-free state; Q16 for the peaks). The same factors absorb any other
//! fixed per-window bias (the engine's own pattern, a window placement error). The learner
//! then measures, with the corrections applied, the healthy spread of the event metric of
//! [`crate::classify`] (the starting point of its adaptive threshold).

use crate::monitor::CycleObservation;

/// One in the Q16 fixed point of the peak corrections.
pub const Q16_ONE: u32 = 1 << 16;
/// One in the Q24 fixed point of the segment-speed corrections.
pub const Q24_ONE: u32 = 1 << 24;

/// A learned profile for up to `N` cylinders. All arrays are indexed by cylinder number - 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Profile<const N: usize> {
    /// Cylinders the profile was learned for.
    pub cylinders: u8,
    /// Multiplicative correction of each cylinder's segment speed, Q24 (`Q24_ONE` = none).
    pub segment_q24: [u32; N],
    /// Multiplicative correction of each cylinder's thesis peak `w_i`, Q16.
    pub peak_q16: [u32; N],
    /// Mean absolute deviation of the event metric on the learning stretch, ppm of kinetic
    /// energy (with the corrections applied).
    pub metric_spread_ppm: u32,
    /// Mean segment speed of the learning stretch, mdeg/s.
    pub speed_mdeg_s: u32,
    /// Cycles the corrections were averaged over.
    pub cycles: u32,
}

impl<const N: usize> Profile<N> {
    /// The identity profile (no correction) with a given metric spread.
    pub fn identity(cylinders: u8, metric_spread_ppm: u32) -> Self {
        Profile {
            cylinders,
            segment_q24: [Q24_ONE; N],
            peak_q16: [Q16_ONE; N],
            metric_spread_ppm,
            speed_mdeg_s: 0,
            cycles: 0,
        }
    }

    /// `value * q16 / 2^16`, saturating.
    pub fn apply(value: u32, q16: u32) -> u32 {
        let v = (u64::from(value) * u64::from(q16)) >> 16;
        u32::try_from(v).unwrap_or(u32::MAX)
    }

    /// `value * q24 / 2^24`, saturating (the segment-speed corrections).
    pub fn apply_q24(value: u32, q24: u32) -> u32 {
        let v = (u64::from(value) * u64::from(q24)) >> 24;
        u32::try_from(v).unwrap_or(u32::MAX)
    }

    /// A profile is usable when every factor is within 0.5 .. 2 (a sanity bound: tooth errors
    /// of a real wheel move a window by far less).
    pub fn is_plausible(&self) -> bool {
        let n = usize::from(self.cylinders).min(N);
        n > 0
            && self.segment_q24[..n]
                .iter()
                .all(|&q| (Q24_ONE / 2..=Q24_ONE * 2).contains(&q))
            && self.peak_q16[..n]
                .iter()
                .all(|&q| (Q16_ONE / 2..=Q16_ONE * 2).contains(&q))
    }
}

/// Sums the per-cylinder ratios of one cycle into `acc` (in `Q<shift>`); false when the cycle
/// is unusable.
fn add_ratios<const N: usize>(values: &[u32; N], n: usize, shift: u32, acc: &mut [u64; N]) -> bool {
    let sum: u64 = values[..n].iter().map(|&v| u64::from(v)).sum();
    if n == 0 || values[..n].contains(&0) {
        return false;
    }
    for c in 0..n {
        // (sum / n) / v_c in Q<shift>; sum < 12 * 2^32, so sum << 24 < 2^64.
        acc[c] += (sum << shift) / (n as u64 * u64::from(values[c]));
    }
    true
}

/// Learns a [`Profile`] from complete cycles: `cycles` cycles for the corrections, then as many
/// events again for the metric spread (the classifier's metric with the new corrections).
#[derive(Clone, Debug)]
pub struct ProfileLearner<const N: usize> {
    cylinders: u8,
    cycles: u32,
    seen: u32,
    seg_acc: [u64; N],
    peak_acc: [u64; N],
    speed_acc: u64,
    spread_acc: u64,
    spread_n: u32,
    profile: Option<Profile<N>>,
}

impl<const N: usize> ProfileLearner<N> {
    /// A learner over `cycles` (at least 1) healthy cycles of `cylinders` cylinders.
    pub fn new(cylinders: u8, cycles: u32) -> Self {
        ProfileLearner {
            cylinders: cylinders.min(N as u8),
            cycles: cycles.max(1),
            seen: 0,
            seg_acc: [0; N],
            peak_acc: [0; N],
            speed_acc: 0,
            spread_acc: 0,
            spread_n: 0,
            profile: None,
        }
    }

    /// A learner that keeps the identity corrections and only measures the metric spread
    /// (`cycles * cylinders` events): for a run that cannot be assumed healthy, where learning
    /// corrections would teach the monitor to ignore a dead cylinder.
    pub fn spread_only(cylinders: u8, cycles: u32) -> Self {
        let mut l = Self::new(cylinders, cycles);
        l.profile = Some(Profile::identity(l.cylinders, 0));
        l
    }

    /// Feeds one complete cycle. Returns the corrections once `cycles` usable cycles were seen
    /// (the spread is still 0 then; see [`Self::add_metric_deviation`]).
    pub fn add_cycle(&mut self, cyc: &CycleObservation<N>) -> Option<Profile<N>> {
        let n = usize::from(self.cylinders);
        if self.profile.is_some() {
            return None;
        }
        let mut seg = self.seg_acc;
        let mut peak = self.peak_acc;
        if !add_ratios(&cyc.segment_speeds, n, 24, &mut seg)
            || !add_ratios(&cyc.peaks, n, 16, &mut peak)
        {
            return None;
        }
        self.seg_acc = seg;
        self.peak_acc = peak;
        let s: u64 = cyc.segment_speeds[..n].iter().map(|&v| u64::from(v)).sum();
        self.speed_acc += s / n as u64;
        self.seen += 1;
        if self.seen < self.cycles {
            return None;
        }
        let k = u64::from(self.seen);
        let mut p = Profile::identity(self.cylinders, 0);
        for c in 0..n {
            p.segment_q24[c] = u32::try_from(self.seg_acc[c] / k).unwrap_or(u32::MAX);
            p.peak_q16[c] = u32::try_from(self.peak_acc[c] / k).unwrap_or(u32::MAX);
        }
        p.speed_mdeg_s = u32::try_from(self.speed_acc / k).unwrap_or(u32::MAX);
        p.cycles = self.seen;
        self.profile = Some(p);
        Some(p)
    }

    /// The corrections, once learned.
    pub fn corrections(&self) -> Option<Profile<N>> {
        self.profile
    }

    /// Feeds the absolute deviation of one event metric (ppm) measured with the corrections.
    /// Returns the finished profile after `cycles * cylinders` deviations.
    pub fn add_metric_deviation(&mut self, abs_dev_ppm: u32) -> Option<Profile<N>> {
        let mut p = self.profile?;
        self.spread_acc += u64::from(abs_dev_ppm);
        self.spread_n += 1;
        if self.spread_n < self.cycles.saturating_mul(u32::from(self.cylinders)) {
            return None;
        }
        p.metric_spread_ppm =
            u32::try_from(self.spread_acc / u64::from(self.spread_n)).unwrap_or(u32::MAX);
        Some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(seg: [u32; 4], peaks: [u32; 4]) -> CycleObservation<4> {
        CycleObservation {
            index: 0,
            peaks,
            segment_speeds: seg,
            tdc_time_ns: [0; 4],
            residual: [0; 4],
            state: None,
        }
    }

    #[test]
    fn a_fixed_window_bias_is_learned_and_removed() {
        let mut l = ProfileLearner::<4>::new(4, 10);
        let mut got = None;
        for k in 0..10u32 {
            // cylinder 2's window is 1 % long (it reads 1 % fast), cylinder 4's 1 % short.
            let base = 4_800_000 + 1000 * k;
            let seg = [base, base + base / 100, base, base - base / 100];
            got = l.add_cycle(&cycle(seg, seg));
        }
        let p = got.expect("learned after 10 cycles");
        let base = 5_000_000;
        let seg = [base, base + base / 100, base, base - base / 100];
        let corrected: [u32; 4] =
            core::array::from_fn(|c| Profile::<4>::apply_q24(seg[c], p.segment_q24[c]));
        for c in 0..4 {
            assert!(
                (corrected[c] as i64 - base as i64).abs() < 200,
                "{corrected:?}"
            );
        }
        assert!(p.is_plausible());
        assert_eq!(p.cycles, 10);
        // The spread needs cycles * cylinders deviations.
        for _ in 0..39 {
            assert!(l.add_metric_deviation(100).is_none());
        }
        assert_eq!(l.add_metric_deviation(140).unwrap().metric_spread_ppm, 101);
    }

    #[test]
    fn zero_speeds_are_skipped_and_implausible_profiles_detected() {
        let mut l = ProfileLearner::<4>::new(4, 1);
        assert!(l.add_cycle(&cycle([0, 1, 1, 1], [1, 1, 1, 1])).is_none());
        assert!(l.corrections().is_none());
        let p = l.add_cycle(&cycle([1, 1, 1, 10], [1, 1, 1, 1])).unwrap();
        assert!(!p.is_plausible());
        assert!(Profile::<4>::identity(4, 0).is_plausible());
        assert!(!Profile::<4>::identity(0, 0).is_plausible());
    }
}
