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
    /// Histogram of the absolute metric deviations (log scale, [`SPREAD_BINS`] bins).
    spread_hist: [u16; SPREAD_BINS],
    spread_n: u32,
    profile: Option<Profile<N>>,
}

/// Bins of the spread histogram: four per octave from 1 ppm to 2^24 ppm.
pub const SPREAD_BINS: usize = 96;

/// The histogram bin of `x` ppm: four per octave.
fn spread_bin(x: u32) -> usize {
    if x < 4 {
        return x as usize;
    }
    let l = x.ilog2();
    let frac = (x >> (l - 2)) & 3;
    ((4 * l + frac) as usize - 4).min(SPREAD_BINS - 1)
}

/// The middle of bin `k`, ppm.
fn spread_bin_mid(k: usize) -> u32 {
    if k < 4 {
        return k as u32;
    }
    let k = k as u32 + 4;
    let (l, frac) = (k / 4, k % 4);
    // [2^l (1 + frac/4), 2^l (1 + (frac + 1)/4)): the middle is 2^l (1 + (2 frac + 1) / 8).
    ((1u64 << l) * u64::from(8 + 2 * frac + 1) / 8).min(u64::from(u32::MAX)) as u32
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
            spread_hist: [0; SPREAD_BINS],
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
    ///
    /// The spread is taken from the lower quartile of the deviations, as the mean absolute
    /// deviation of a normal distribution with that quartile (`2.505 q25`): a run that is not
    /// healthy (the spread of `obdkit misfire analyze` without a profile is learned on the run
    /// itself) still gives the healthy spread while fewer than three quarters of its events are
    /// misfires and their recoveries. A mean would take the misfires in: with a dead cylinder
    /// the threshold rose above the misfires themselves, their recoveries were taken for a rough
    /// road, and nine in ten events went unjudged.
    pub fn add_metric_deviation(&mut self, abs_dev_ppm: u32) -> Option<Profile<N>> {
        let mut p = self.profile?;
        let b = spread_bin(abs_dev_ppm);
        self.spread_hist[b] = self.spread_hist[b].saturating_add(1);
        self.spread_n += 1;
        if self.spread_n < self.cycles.saturating_mul(u32::from(self.cylinders)) {
            return None;
        }
        let quarter = self.spread_n.div_ceil(4);
        let mut seen = 0u32;
        let mut q25 = 0;
        for (k, &c) in self.spread_hist.iter().enumerate() {
            seen += u32::from(c);
            if seen >= quarter {
                q25 = spread_bin_mid(k);
                break;
            }
        }
        p.metric_spread_ppm = (u64::from(q25) * 2505 / 1000).min(u64::from(u32::MAX)) as u32;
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
        // The spread needs cycles * cylinders deviations; it is read from the lower quartile
        // (2.505 q25, the mean absolute deviation of a normal law with that quartile), so a
        // quarter of outliers does not move it.
        for k in 0..39u32 {
            let d = if k % 4 == 0 { 50_000 } else { 100 };
            assert!(l.add_metric_deviation(d).is_none());
        }
        let spread = l.add_metric_deviation(100).unwrap().metric_spread_ppm;
        assert!((230..=270).contains(&spread), "{spread}");
    }

    #[test]
    fn spread_bins_cover_every_value_in_order() {
        let mut last = 0;
        for x in [0u32, 1, 3, 4, 5, 7, 8, 100, 1000, 65_535, 1 << 20, u32::MAX] {
            let b = spread_bin(x);
            assert!(b >= last && b < SPREAD_BINS, "{x} -> {b}");
            last = b;
        }
        for x in [10u32, 100, 1000, 12_345] {
            let mid = spread_bin_mid(spread_bin(x));
            assert!(mid * 10 >= x * 8 && mid * 10 <= x * 12, "{x}: {mid}");
        }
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
