//! Per-combustion-event misfire classifier (issue 3, item 1).
//!
//! Each power stroke the monitor closes ([`StrokeObservation`], the window of cylinder `c`)
//! gets a metric: the relative kinetic-energy change from the previous stroke's window to this
//! one, `m = (w_c^2 - w_prev^2) / w_prev^2` (ppm), with both segment speeds corrected by the
//! learned [`Profile`]. The crank's kinetic energy is `J w^2 / 2`, so `m` is the net work of
//! that stroke over the energy stored: a missing combustion removes its work and shows as a
//! large negative `m` (the following stroke then shows a positive recovery).
//!
//! Reference (robust): the median of the last `N` metrics (one engine cycle, which removes
//! acceleration and deceleration common to all strokes) plus a per-cylinder baseline (a slow
//! average of what is left on events judged healthy, which absorbs any bias the profile did not
//! remove). The deviation `d = m - median - baseline_c` is flagged as a misfire when
//! `d < -threshold`; the threshold is `k` times a running mean absolute deviation of healthy
//! events (started from the profile's), so it follows speed and load: the metric shrinks as
//! `1 / w^2` at high speed, and so does its spread from combustion variation.
//!
//! Rough road (random load torque, issue 3 item 5): a load step also moves the metric, but in
//! both directions; a large *positive* deviation that does not follow a flagged misfire (the
//! recovery stroke) cannot come from a misfire, so counting is suspended for the next two
//! engine cycles instead of flagging anything.
//!
//! Integer only, one division per stroke, no allocation (`no_std`).

use crate::profile::{Profile, Q16_ONE};
use crate::stroke::StrokeObservation;

/// Tuning of the classifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClassifierConfig {
    /// Threshold = `threshold_x10 / 10` times the running mean absolute deviation.
    pub threshold_x10: u32,
    /// Smallest threshold, ppm.
    pub floor_ppm: u32,
    /// The running spread follows healthy events with weight `2^-spread_shift`.
    pub spread_shift: u8,
    /// The per-cylinder baselines follow healthy events with weight `2^-baseline_shift`.
    pub baseline_shift: u8,
    /// A positive deviation above `rough_x10 / 10` times the threshold that is not a recovery
    /// stroke suspends counting (0 turns rough-road suspension off).
    pub rough_x10: u32,
    /// Engine cycles counting stays suspended after such a deviation.
    pub rough_hold_cycles: u8,
}

impl Default for ClassifierConfig {
    /// Threshold 6 mean absolute deviations (about 7.5 sigma of a Gaussian), floor 200 ppm,
    /// spread weight 1/256, baselines 1/64, rough road at 1.5 thresholds held for 2 cycles.
    fn default() -> Self {
        ClassifierConfig {
            threshold_x10: 150,
            floor_ppm: 200,
            spread_shift: 8,
            baseline_shift: 6,
            rough_x10: 15,
            rough_hold_cycles: 2,
        }
    }
}

/// The classifier's judgement of one combustion event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct EventVerdict {
    /// Cylinder number (1-based).
    pub cylinder: u8,
    /// The cylinder's firing TDC time, ns (the monitor's time base).
    pub tdc_time_ns: u64,
    /// The metric `m`, ppm of kinetic energy.
    pub metric_ppm: i32,
    /// `m - median - baseline`, ppm.
    pub deviation_ppm: i32,
    /// The threshold in force, ppm (a misfire is `deviation < -threshold`).
    pub threshold_ppm: u32,
    /// Judged a misfire.
    pub misfire: bool,
    /// Not judged (no profile yet, too few consecutive strokes, or rough road): regulation
    /// counters must not count it.
    pub suspended: bool,
}

/// Why an event was not judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gate {
    /// Judging.
    Open,
    /// No profile yet.
    Unlearned,
    /// Fewer than `N` consecutive strokes since the last break.
    Filling,
    /// Rough road suspension.
    RoughRoad,
}

/// The per-event classifier for up to `N` cylinders.
#[derive(Clone, Debug)]
pub struct EventClassifier<const N: usize> {
    cfg: ClassifierConfig,
    cylinders: u8,
    profile: Option<Profile<N>>,
    /// Position, end time and corrected speed of the previous stroke.
    prev: Option<(u8, u64, u32)>,
    /// The last `cylinders` metrics (ring) and how many are valid.
    recent: [i32; N],
    filled: u8,
    head: u8,
    /// Per-cylinder baselines, ppm * 16.
    baseline_x16: [i32; N],
    /// Running mean absolute deviation, ppm * 16.
    spread_x16: u32,
    /// Events left in a rough-road suspension.
    rough_hold: u16,
    last_flagged: bool,
    gate: Gate,
}

fn median_of<const N: usize>(v: &[i32; N], n: usize) -> i32 {
    let mut s = *v;
    let s = &mut s[..n];
    s.sort_unstable();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        ((i64::from(s[n / 2 - 1]) + i64::from(s[n / 2])) / 2) as i32
    }
}

/// The metric of Eq (module docs): `(w^2 - w_prev^2) / w_prev^2` in ppm, `None` below 1 deg/s.
pub fn energy_change_ppm(w: u32, w_prev: u32) -> Option<i32> {
    let w = i64::from(w.min(i32::MAX as u32));
    let p = i64::from(w_prev.min(i32::MAX as u32));
    let denom = p * p / 1_000_000;
    if p < 1000 || denom == 0 {
        return None;
    }
    let num = (w - p) * (w + p);
    Some((num / denom).clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32)
}

impl<const N: usize> EventClassifier<N> {
    /// A classifier for `cylinders` cylinders; it judges nothing until it has a profile.
    pub fn new(cylinders: u8, cfg: ClassifierConfig) -> Self {
        EventClassifier {
            cfg,
            cylinders: cylinders.clamp(1, N as u8),
            profile: None,
            prev: None,
            recent: [0; N],
            filled: 0,
            head: 0,
            baseline_x16: [0; N],
            spread_x16: 0,
            rough_hold: 0,
            last_flagged: false,
            gate: Gate::Unlearned,
        }
    }

    /// Installs a profile (learned here or loaded); judging starts with the next strokes.
    pub fn set_profile(&mut self, p: Profile<N>) {
        self.spread_x16 = p.metric_spread_ppm.saturating_mul(16);
        self.profile = Some(p);
        self.gate = Gate::Filling;
    }

    /// The profile in use.
    pub fn profile(&self) -> Option<&Profile<N>> {
        self.profile.as_ref()
    }

    /// Why events are (not) judged now.
    pub fn gate(&self) -> Gate {
        self.gate
    }

    /// The per-cylinder baseline (ppm, by cylinder number - 1): a cylinder that is weak but not
    /// misfiring shows as a persistently negative baseline.
    pub fn baseline_ppm(&self, cylinder: u8) -> Option<i32> {
        let i = usize::from(cylinder).checked_sub(1)?;
        (i < usize::from(self.cylinders)).then(|| self.baseline_x16[i] / 16)
    }

    /// The threshold in force, ppm.
    pub fn threshold_ppm(&self) -> u32 {
        let t = (u64::from(self.spread_x16) * u64::from(self.cfg.threshold_x10)) / 160;
        (t as u32).max(self.cfg.floor_ppm)
    }

    /// Forget the stroke history (after a sync or phase loss).
    pub fn reset_history(&mut self) {
        self.prev = None;
        self.filled = 0;
        self.head = 0;
        self.last_flagged = false;
        if self.profile.is_some() {
            self.gate = Gate::Filling;
        }
    }

    /// The metric of a stroke with the profile's correction, without judging it (used while
    /// learning the spread). Updates the stroke history.
    fn metric(&mut self, s: &StrokeObservation) -> Option<i32> {
        let n = usize::from(self.cylinders);
        let ci = usize::from(s.cylinder).checked_sub(1).filter(|&i| i < n)?;
        let q = self.profile.map_or(Q16_ONE, |p| p.segment_q16[ci]);
        let w = Profile::<N>::apply(s.segment_speed, q);
        let prev = self.prev.replace((s.position, s.end_time_ns, w));
        let follows = matches!(prev, Some((pp, end, _))
            if (usize::from(pp) + 1) % n == usize::from(s.position) && end == s.start_time_ns);
        if !follows {
            self.filled = 0;
            self.head = 0;
            return None;
        }
        let (_, _, wp) = prev?;
        let m = energy_change_ppm(w, wp);
        if m.is_none() {
            self.filled = 0;
            self.head = 0;
        }
        m
    }

    /// The metric of a stroke for learning: `|m - median|` once a cycle of metrics is known.
    pub fn learning_deviation(&mut self, s: &StrokeObservation) -> Option<u32> {
        let m = self.metric(s)?;
        let med = self.push(m)?;
        Some(m.saturating_sub(med).unsigned_abs())
    }

    /// Pushes a metric into the ring; returns the median once `N` are known.
    fn push(&mut self, m: i32) -> Option<i32> {
        let n = usize::from(self.cylinders);
        self.recent[usize::from(self.head)] = m;
        self.head = ((usize::from(self.head) + 1) % n) as u8;
        self.filled = (self.filled + 1).min(self.cylinders);
        (usize::from(self.filled) == n).then(|| median_of(&self.recent, n))
    }

    /// Judges one stroke (the monitor's [`crate::Output::stroke`]).
    pub fn on_stroke(&mut self, s: &StrokeObservation) -> EventVerdict {
        let mut v = EventVerdict {
            cylinder: s.cylinder,
            tdc_time_ns: s.tdc_time_ns,
            metric_ppm: 0,
            deviation_ppm: 0,
            threshold_ppm: self.threshold_ppm(),
            misfire: false,
            suspended: true,
        };
        if self.profile.is_none() {
            self.gate = Gate::Unlearned;
            return v;
        }
        let Some(m) = self.metric(s) else {
            self.gate = Gate::Filling;
            self.last_flagged = false;
            return v;
        };
        v.metric_ppm = m;
        let Some(med) = self.push(m) else {
            self.gate = Gate::Filling;
            self.last_flagged = false;
            return v;
        };
        let ci = usize::from(s.cylinder) - 1;
        let rel = i64::from(m) - i64::from(med);
        let dev = rel - i64::from(self.baseline_x16[ci] / 16);
        let dev = dev.clamp(i64::from(i32::MIN), i64::from(i32::MAX));
        v.deviation_ppm = dev as i32;
        let thr = i64::from(v.threshold_ppm);
        let recovery = self.last_flagged;
        let rough_limit = thr * i64::from(self.cfg.rough_x10) / 10;
        if self.cfg.rough_x10 > 0 && !recovery && dev > rough_limit {
            self.rough_hold = u16::from(self.cfg.rough_hold_cycles) * u16::from(self.cylinders) + 1;
        }
        if self.rough_hold > 0 {
            self.rough_hold -= 1;
            self.gate = Gate::RoughRoad;
            self.last_flagged = false;
            return v;
        }
        self.gate = Gate::Open;
        v.suspended = false;
        v.misfire = dev < -thr;
        self.last_flagged = v.misfire;
        if !v.misfire && !recovery {
            // Healthy event: follow it (clipped so that outliers do not inflate the spread).
            let a = dev.unsigned_abs().min(thr as u64) as u32;
            let sh = self.cfg.spread_shift;
            let s16 = i64::from(self.spread_x16);
            let next = s16 + ((i64::from(a) * 16 - s16) >> sh);
            self.spread_x16 = next.max(0) as u32;
            let b = i64::from(self.baseline_x16[ci]);
            let r = rel.clamp(-thr, thr) * 16;
            self.baseline_x16[ci] = (b + ((r - b) >> self.cfg.baseline_shift)) as i32;
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stroke(k: u64, n: u8, speed: u32) -> StrokeObservation {
        StrokeObservation {
            cylinder: (k % u64::from(n)) as u8 + 1,
            position: (k % u64::from(n)) as u8,
            tdc_time_ns: k * 1000,
            start_time_ns: k * 1000,
            end_time_ns: (k + 1) * 1000,
            max_speed: speed,
            min_speed: speed,
            segment_speed: speed,
            teeth: 9,
        }
    }

    #[test]
    fn the_metric_is_the_relative_energy_change() {
        assert_eq!(energy_change_ppm(1_010_000, 1_000_000), Some(20_100));
        assert_eq!(energy_change_ppm(990_000, 1_000_000), Some(-19_900));
        assert_eq!(energy_change_ppm(5, 999), None);
        assert!(energy_change_ppm(u32::MAX, 1000).is_some());
    }

    #[test]
    fn nothing_is_judged_without_a_profile() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        for k in 0..20 {
            let v = c.on_stroke(&stroke(k, 4, 4_800_000));
            assert!(v.suspended && !v.misfire);
        }
        assert_eq!(c.gate(), Gate::Unlearned);
    }

    #[test]
    fn a_slow_stroke_is_flagged_and_its_recovery_is_not_rough_road() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        let mut flagged = 0;
        for k in 0..400u64 {
            // +-0.02 % noise pattern; cylinder 3 (k % 4 == 2) loses 1 % speed every 10th cycle.
            let mut s = 4_800_000 + ((k * 7919) % 5) as u32 * 200;
            let misfire = k % 40 == 2;
            if misfire {
                s -= 48_000;
            }
            let v = c.on_stroke(&stroke(k, 4, s));
            if k >= 8 {
                assert!(!v.suspended, "{k}: {v:?} {:?}", c.gate());
                assert_eq!(v.misfire, misfire, "{k}: {v:?}");
            }
            flagged += u32::from(v.misfire);
        }
        // The first misfire (k = 2) falls in the first cycle, before a median is known.
        assert_eq!(flagged, 9);
    }

    #[test]
    fn an_unexplained_speed_jump_suspends_counting() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        for k in 0..40u64 {
            c.on_stroke(&stroke(k, 4, 4_800_000));
        }
        let v = c.on_stroke(&stroke(40, 4, 4_900_000));
        assert!(v.suspended && !v.misfire);
        assert_eq!(c.gate(), Gate::RoughRoad);
        // Held for two cycles, then judging again.
        for k in 41..49u64 {
            assert!(c.on_stroke(&stroke(k, 4, 4_900_000)).suspended);
        }
        assert!(!c.on_stroke(&stroke(49, 4, 4_900_000)).suspended);
    }

    #[test]
    fn a_gap_in_the_strokes_refills_before_judging() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        for k in 0..20u64 {
            c.on_stroke(&stroke(k, 4, 4_800_000));
        }
        assert_eq!(c.gate(), Gate::Open);
        // Stroke 21 is missing (sync loss): 22 does not follow, so it has no metric; 23 - 26
        // give four metrics, and 26 is the first judged again.
        for k in 22..26u64 {
            assert!(c.on_stroke(&stroke(k, 4, 4_800_000)).suspended, "{k}");
        }
        assert!(!c.on_stroke(&stroke(26, 4, 4_800_000)).suspended);
    }
}
