//! Per-combustion-event misfire classifier (issue 3, item 1).
//!
//! Each power stroke the monitor closes ([`StrokeObservation`], the window of cylinder `c`)
//! gets a metric: the relative kinetic-energy change from the previous stroke's window to this
//! one, `m = (w_c^2 - w_prev^2) / w_prev^2` (ppm), with both segment speeds corrected by the
//! learned [`Profile`]. The crank's kinetic energy is `J w^2 / 2`, so `m` is the net work of
//! that stroke over the energy stored: a missing combustion removes its work and shows as a
//! large negative `m` (the following stroke then shows a positive recovery).
//!
//! Reference (robust): the median of the last `2 N` metrics (two engine cycles, which removes
//! acceleration and deceleration common to all strokes; two cycles rather than one because a
//! misfire brings three outliers: its own loss and the two recovery strokes after it) plus a per-cylinder baseline (a slow
//! average of what is left on events judged healthy, which absorbs any bias the profile did not
//! remove). The deviation `d = m - median - baseline_c` is flagged as a misfire when
//! `d < -threshold`; the threshold is `k` times a running median of `|d|` over healthy events
//! (a median absolute deviation, tracked by a multiplicative up/down step so that up to half of
//! the samples may be outliers; started from the profile's spread), so it follows speed and
//! load: the metric shrinks as `1 / w^2` at high speed, and so does its spread from combustion
//! variation. The four strokes after a flagged one (the crank's recovery, when their positive
//! deviation stays below 60 % of the flagged loss) neither update the spread nor count as
//! rough road, and the stroke right after a flagged one is flagged only if
//! it lost at least half as much as that one (at higher speed part of a misfire's loss spills
//! into the next window).
//!
//! Noise floor (issue 3, part 2): the segment speeds are least-squares fits through every
//! tooth edge of a window ([`crate::stroke`]), and the threshold never falls below `k` times
//! the metric's quantisation noise predicted from the timer's resolution `q`: a window of
//! duration `T` fitted through `n` edges has a relative speed error of about
//! `q / (sqrt(n) T)`, and the metric (twice the relative speed change of two independent
//! windows) `sigma_q = 2 sqrt 2 q / (sqrt(n) T)`, which grows as `w` (the metric's misfire
//! signal falls as `1 / w^2`): the threshold follows speed at once, not only through the
//! running spread.
//!
//! Rough road (random load torque, issue 3 item 5): a load step also moves the metric, but in
//! both directions; a large *positive* deviation that does not follow a flagged misfire (the
//! recovery stroke) cannot come from a misfire, and neither can several mid-sized deviations
//! of either sign within two engine cycles (the dispersion of the metric across all cylinders:
//! a misfire is one large loss and its recovery, a rough road moves every stroke), so counting
//! is suspended for the next six engine cycles instead of flagging anything. An ECU that knows
//! of a rough road from elsewhere (ABS wheel speeds) suspends counting with
//! [`EventClassifier::set_rough_road`].
//!
//! Integer only, one division per stroke, no allocation (`no_std`).

use crate::config::MAX_CYLINDERS;
use crate::profile::{Profile, Q24_ONE};

/// Metrics the robust reference is the median of: two engine cycles' worth (`2 N`).
const RING: usize = 2 * MAX_CYLINDERS;
/// Strokes after a loss that count as its recovery.
const RECOVERY_STROKES: u8 = 6;
use crate::stroke::StrokeObservation;

/// Tuning of the classifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClassifierConfig {
    /// Threshold = `threshold_x10 / 10` times the running median absolute deviation.
    pub threshold_x10: u32,
    /// Smallest threshold, ppm.
    pub floor_ppm: u32,
    /// The running median moves by `2^-spread_shift` of itself per healthy event.
    pub spread_shift: u8,
    /// The per-cylinder baselines follow healthy events with weight `2^-baseline_shift`.
    pub baseline_shift: u8,
    /// A positive deviation above `rough_x10 / 10` times the threshold that is not a recovery
    /// stroke suspends counting (0 turns rough-road suspension off).
    pub rough_x10: u32,
    /// Engine cycles counting stays suspended after such a deviation.
    pub rough_hold_cycles: u8,
    /// A deviation of either sign above `rough_activity_x10 / 10` times the threshold (not a
    /// flagged event nor its recovery) is a rough-road excursion (0 turns this off).
    pub rough_activity_x10: u32,
    /// This many excursions within the last `2 N` strokes suspend counting.
    pub rough_excursions: u8,
    /// The timer's resolution, ns (0: no noise-model floor).
    pub timer_resolution_ns: u32,
    /// The threshold is at least `noise_floor_x10 / 10` times the predicted quantisation noise.
    pub noise_floor_x10: u32,
}

impl Default for ClassifierConfig {
    /// Threshold 18 median absolute deviations (about 12 sigma of a Gaussian: the healthy
    /// deviations have heavier tails than a Gaussian, from the engine's ringing), floor 200
    /// ppm, median step 1/64, baselines 1/64, rough road at 0.7 thresholds or two excursions
    /// above 0.4 thresholds in two cycles, held for 6 cycles (a rough road lasts; with a
    /// 2-cycle hold the gaps between bumps let load dips through as flags); a 0.5 us timer,
    /// the threshold at least 8 times its quantisation noise.
    fn default() -> Self {
        ClassifierConfig {
            threshold_x10: 180,
            floor_ppm: 200,
            spread_shift: 6,
            baseline_shift: 6,
            rough_x10: 7,
            rough_hold_cycles: 6,
            rough_activity_x10: 4,
            rough_excursions: 2,
            timer_resolution_ns: 500,
            noise_floor_x10: 80,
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
    /// Fewer than `2 N` consecutive strokes since the last break.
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
    /// The last `2 cylinders` metrics (ring) and how many are valid.
    recent: [i32; RING],
    filled: u8,
    head: u8,
    /// Per-cylinder baselines, ppm * 16.
    baseline_x16: [i32; N],
    /// Running median absolute deviation, ppm * 16.
    spread_x16: u32,
    /// Events left in a rough-road suspension.
    rough_hold: u16,
    /// Strokes since the last flagged one (saturating).
    since_flag: u8,
    /// Deviation of the last flagged stroke, ppm.
    last_flag_dev: i64,
    /// Strokes since the last loss of half a threshold or more (flagged or not), saturating.
    since_loss: u8,
    /// Deviation of that loss, ppm.
    loss_dev: i64,
    /// The last healthy stroke's spread and baseline update (|d| * 16, cylinder index,
    /// clamped reference * 16), applied one stroke late unless the next stroke is a loss: the
    /// stroke before a misfire already loses part of it (combustion starts before TDC).
    pending: Option<(u64, u8, i64)>,
    /// Rough-road excursions among the last `2 N` strokes (bit per stroke, newest in bit 0).
    excursions: u32,
    /// The noise-model floor of the last stroke, ppm.
    noise_floor_ppm: u32,
    /// Rough road reported from outside ([`Self::set_rough_road`]).
    external_rough: bool,
    gate: Gate,
}

/// Integer square root (floor), for the noise model.
pub(crate) fn isqrt(x: u64) -> u64 {
    if x < 2 {
        return x;
    }
    let mut r = 1u64 << (x.ilog2() / 2 + 1);
    loop {
        let n = (r + x / r) / 2;
        if n >= r {
            return r;
        }
        r = n;
    }
}

/// The metric's quantisation noise (one sigma, ppm) for a window of `duration_ns` fitted
/// through `edges` edges with a timer of resolution `q_ns`: `2 sqrt 2 q / (sqrt(n) T)` (module
/// docs).
pub fn quantisation_noise_ppm(q_ns: u32, edges: u16, duration_ns: u64) -> u32 {
    if duration_ns == 0 || edges == 0 {
        return 0;
    }
    // 2 sqrt 2 * 1e6, and sqrt(n) in Q8.
    let num = 2_828_427u64 * u64::from(q_ns) * 256;
    let den = isqrt(u64::from(edges) << 16).saturating_mul(duration_ns);
    u32::try_from(num / den.max(1)).unwrap_or(u32::MAX)
}

fn median_of(v: &[i32; RING], n: usize) -> i32 {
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
            recent: [0; RING],
            filled: 0,
            head: 0,
            baseline_x16: [0; N],
            spread_x16: 0,
            rough_hold: 0,
            since_flag: u8::MAX,
            last_flag_dev: 0,
            since_loss: u8::MAX,
            loss_dev: 0,
            pending: None,
            excursions: 0,
            noise_floor_ppm: 0,
            external_rough: false,
            gate: Gate::Unlearned,
        }
    }

    /// A rough road reported from outside the crank signal (an ECU's ABS wheel-speed
    /// dispersion): while on, every event is suspended ([`Gate::RoughRoad`]); after it ends,
    /// counting stays suspended for `rough_hold_cycles` more engine cycles.
    pub fn set_rough_road(&mut self, on: bool) {
        if self.external_rough && !on {
            self.rough_hold = u16::from(self.cfg.rough_hold_cycles) * u16::from(self.cylinders);
        }
        self.external_rough = on;
    }

    /// Whether a rough road is reported from outside.
    pub fn rough_road_reported(&self) -> bool {
        self.external_rough
    }

    /// Installs a profile (learned here or loaded); judging starts with the next strokes.
    pub fn set_profile(&mut self, p: Profile<N>) {
        // The profile holds a mean absolute deviation; the median of |d| of a Gaussian is
        // 0.845 of it.
        self.spread_x16 = p.metric_spread_ppm.saturating_mul(16) / 32 * 27;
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

    /// The threshold in force, ppm: the running spread's, at least the noise model's floor of
    /// the last stroke and `floor_ppm`.
    pub fn threshold_ppm(&self) -> u32 {
        let t = (u64::from(self.spread_x16) * u64::from(self.cfg.threshold_x10)) / 160;
        (t as u32).max(self.cfg.floor_ppm).max(self.noise_floor_ppm)
    }

    /// Forget the stroke history (after a sync or phase loss).
    pub fn reset_history(&mut self) {
        self.prev = None;
        self.filled = 0;
        self.head = 0;
        self.since_flag = u8::MAX;
        self.since_loss = u8::MAX;
        self.pending = None;
        self.excursions = 0;
        if self.profile.is_some() {
            self.gate = Gate::Filling;
        }
    }

    /// The metric of a stroke with the profile's correction, without judging it (used while
    /// learning the spread). Updates the stroke history.
    fn metric(&mut self, s: &StrokeObservation) -> Option<i32> {
        let n = usize::from(self.cylinders);
        let ci = usize::from(s.cylinder).checked_sub(1).filter(|&i| i < n)?;
        let q = self.profile.map_or(Q24_ONE, |p| p.segment_q24[ci]);
        let w = Profile::<N>::apply_q24(s.segment_speed, q);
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

    /// Pushes a metric into the ring; returns the median once `2 N` are known.
    fn push(&mut self, m: i32) -> Option<i32> {
        let n = 2 * usize::from(self.cylinders);
        self.recent[usize::from(self.head)] = m;
        self.head = ((usize::from(self.head) + 1) % n) as u8;
        self.filled = (usize::from(self.filled) + 1).min(n) as u8;
        (usize::from(self.filled) == n).then(|| median_of(&self.recent, n))
    }

    /// Judges one stroke (the monitor's [`crate::Output::stroke`]).
    pub fn on_stroke(&mut self, s: &StrokeObservation) -> EventVerdict {
        if self.cfg.timer_resolution_ns > 0 {
            let q = quantisation_noise_ppm(
                self.cfg.timer_resolution_ns,
                s.teeth,
                s.end_time_ns.saturating_sub(s.start_time_ns),
            );
            self.noise_floor_ppm = (u64::from(q) * u64::from(self.cfg.noise_floor_x10) / 10)
                .min(u64::from(u32::MAX)) as u32;
        }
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
            self.since_flag = u8::MAX;
            return v;
        };
        v.metric_ppm = m;
        let Some(med) = self.push(m) else {
            self.gate = Gate::Filling;
            self.since_flag = u8::MAX;
            return v;
        };
        let ci = usize::from(s.cylinder) - 1;
        let rel = i64::from(m) - i64::from(med);
        let dev = rel - i64::from(self.baseline_x16[ci] / 16);
        let dev = dev.clamp(i64::from(i32::MIN), i64::from(i32::MAX));
        v.deviation_ppm = dev as i32;
        let thr = i64::from(v.threshold_ppm);
        // The strokes after a misfire (or any loss of half a threshold) recover part of it (on
        // the simulators about a third each for the next two, and an idle governor makes it
        // ring for longer); a positive deviation larger than 60 % of the loss is no recovery
        // but a load change.
        let recovery = self.since_loss < RECOVERY_STROKES && dev * 10 <= -self.loss_dev * 6;
        let next_to_flag = self.since_flag == 0;
        self.since_flag = self.since_flag.saturating_add(1);
        self.since_loss = self.since_loss.saturating_add(1);
        let loss_like = 2 * dev < -thr;
        if loss_like {
            self.since_loss = 0;
            self.loss_dev = dev;
        }
        let rough_limit = thr * i64::from(self.cfg.rough_x10) / 10;
        let hold = u16::from(self.cfg.rough_hold_cycles) * u16::from(self.cylinders) + 1;
        if self.cfg.rough_x10 > 0 && !recovery && dev > rough_limit {
            self.rough_hold = hold;
        }
        // Dispersion: mid-sized deviations of either sign that are neither a misfire (below
        // the threshold) nor its recovery.
        let window = 2 * u32::from(self.cylinders);
        let mask = if window >= 32 {
            u32::MAX
        } else {
            (1 << window) - 1
        };
        let act = thr * i64::from(self.cfg.rough_activity_x10) / 10;
        let excursion =
            self.cfg.rough_activity_x10 > 0 && !recovery && dev.abs() > act && dev >= -thr;
        self.excursions = ((self.excursions << 1) | u32::from(excursion)) & mask;
        if self.cfg.rough_excursions > 0
            && self.excursions.count_ones() >= u32::from(self.cfg.rough_excursions)
        {
            self.rough_hold = hold;
        }
        // At higher speed part of a misfire's speed loss shows in the next window: the stroke
        // right after a flagged one is a misfire only if it lost at least half as much again.
        let misfire_like = dev < -thr && (!next_to_flag || 2 * dev < self.last_flag_dev);
        if misfire_like {
            // Also while suspended: the strokes after a misfire-like loss are its recovery, so
            // a continuous misfire's own pattern does not keep the rough-road rule engaged.
            self.since_flag = 0;
            self.last_flag_dev = dev;
        }
        if self.external_rough {
            self.gate = Gate::RoughRoad;
            return v;
        }
        if self.rough_hold > 0 {
            self.rough_hold -= 1;
            self.gate = Gate::RoughRoad;
            return v;
        }
        self.gate = Gate::Open;
        v.suspended = false;
        v.misfire = misfire_like;
        // The previous healthy stroke counts unless this one is a loss.
        let prev = self.pending.take();
        if !loss_like && let Some((a16, pci, r16)) = prev {
            self.learn_healthy(a16, usize::from(pci), r16);
        }
        if !v.misfire && !recovery && !loss_like {
            self.pending = Some((
                dev.unsigned_abs().saturating_mul(16),
                ci as u8,
                rel.clamp(-thr, thr) * 16,
            ));
        }
        v
    }

    /// A healthy event: the median of |d| moves one step towards it, the cylinder's baseline
    /// follows its reference-relative metric.
    fn learn_healthy(&mut self, a16: u64, ci: usize, r16: i64) {
        let s16 = self.spread_x16;
        let step = (s16 >> self.cfg.spread_shift).max(1);
        self.spread_x16 = if a16 > u64::from(s16) {
            s16.saturating_add(step)
        } else {
            s16.saturating_sub(step)
        };
        if let Some(b) = self.baseline_x16.get_mut(ci) {
            let b64 = i64::from(*b);
            *b = (b64 + ((r16 - b64) >> self.cfg.baseline_shift)) as i32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stroke(k: u64, n: u8, speed: u32) -> StrokeObservation {
        StrokeObservation {
            cylinder: (k % u64::from(n)) as u8 + 1,
            position: (k % u64::from(n)) as u8,
            // 180 deg at 4800 deg/s.
            tdc_time_ns: k * 37_500_000,
            start_time_ns: k * 37_500_000,
            end_time_ns: (k + 1) * 37_500_000,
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
        // The dispersion rule is off: this test's five-level noise pattern has a median
        // absolute deviation far below its extremes (most deviations are zero).
        let cfg = ClassifierConfig {
            rough_activity_x10: 0,
            ..ClassifierConfig::default()
        };
        let mut c = EventClassifier::<4>::new(4, cfg);
        c.set_profile(Profile::identity(4, 300));
        let mut flagged = 0;
        for k in 0..400u64 {
            // +-0.02 % noise pattern; cylinder 3 (k % 4 == 2) loses 1 % speed every 10th cycle,
            // and the crank recovers half of it in the next stroke, the rest in the one after.
            let mut s = 4_800_000 + ((k * 7919) % 5) as u32 * 200;
            let misfire = k % 40 == 2;
            if misfire {
                s -= 48_000;
            } else if k % 40 == 3 {
                s -= 24_000;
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
        // Held for six cycles, then judging again.
        for k in 41..65u64 {
            assert!(c.on_stroke(&stroke(k, 4, 4_900_000)).suspended);
        }
        assert!(!c.on_stroke(&stroke(65, 4, 4_900_000)).suspended);
    }

    #[test]
    fn scattered_mid_sized_deviations_suspend_counting() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        for k in 0..40u64 {
            c.on_stroke(&stroke(k, 4, 4_800_000));
        }
        let thr = c.threshold_ppm();
        // Two strokes each losing about half a threshold of energy (a load bump, no misfire:
        // neither passes the threshold), one cycle apart: the second suspends counting.
        let dip = 4_800_000 - (4_800_000u64 * u64::from(thr) / 2 / 2_000_000) as u32;
        let v = c.on_stroke(&stroke(40, 4, dip));
        assert!(!v.suspended && !v.misfire, "{v:?}");
        for k in 41..44u64 {
            c.on_stroke(&stroke(k, 4, 4_800_000));
        }
        let v = c.on_stroke(&stroke(44, 4, dip));
        assert!(v.suspended && !v.misfire, "{v:?}");
        assert_eq!(c.gate(), Gate::RoughRoad);
    }

    #[test]
    fn an_external_rough_road_suspends_counting_and_holds_after() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        for k in 0..20u64 {
            c.on_stroke(&stroke(k, 4, 4_800_000));
        }
        c.set_rough_road(true);
        assert!(c.rough_road_reported());
        for k in 20..40u64 {
            // Even a deep dip is not judged.
            let v = c.on_stroke(&stroke(k, 4, if k == 30 { 4_000_000 } else { 4_800_000 }));
            assert!(v.suspended && !v.misfire);
        }
        c.set_rough_road(false);
        for k in 40..64u64 {
            assert!(c.on_stroke(&stroke(k, 4, 4_800_000)).suspended, "{k}");
        }
        assert!(!c.on_stroke(&stroke(64, 4, 4_800_000)).suspended);
    }

    #[test]
    fn the_noise_floor_follows_the_window_duration() {
        // 0.5 us timer, 18 edges: 5 ms window (6000 rpm, 180 deg) ~ 67 ppm, 8 times shorter
        // windows 8 times more.
        let q = quantisation_noise_ppm(500, 18, 5_000_000);
        assert!((66..=68).contains(&q), "{q}");
        let q8 = quantisation_noise_ppm(500, 18, 625_000);
        assert!((8 * q..=8 * q + 8).contains(&q8), "{q8}");
        assert_eq!(quantisation_noise_ppm(500, 0, 1), 0);
        assert_eq!(quantisation_noise_ppm(500, 18, 0), 0);
        assert_eq!(isqrt(0), 0);
        assert_eq!(isqrt(99), 9);
        assert_eq!(isqrt(1 << 40), 1 << 20);
        // The classifier's threshold is at least 8 sigma of it.
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 1));
        let mut s = stroke(0, 4, 36_000_000);
        s.teeth = 18;
        s.end_time_ns = s.start_time_ns + 5_000_000;
        assert_eq!(q, 66);
        c.on_stroke(&s);
        assert_eq!(c.threshold_ppm(), 8 * q);
    }

    #[test]
    fn a_gap_in_the_strokes_refills_before_judging() {
        let mut c = EventClassifier::<4>::new(4, ClassifierConfig::default());
        c.set_profile(Profile::identity(4, 300));
        for k in 0..20u64 {
            c.on_stroke(&stroke(k, 4, 4_800_000));
        }
        assert_eq!(c.gate(), Gate::Open);
        // Stroke 21 is missing (sync loss): 22 does not follow, so it has no metric; 23 - 30
        // give eight metrics (two cycles), and 30 is the first judged again.
        for k in 22..30u64 {
            assert!(c.on_stroke(&stroke(k, 4, 4_800_000)).suspended, "{k}");
        }
        assert!(!c.on_stroke(&stroke(30, 4, 4_800_000)).suspended);
    }
}
