//! Per-combustion-event misfire classifier.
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
//! rough road.
//!
//! Spill into the next window: at higher speed, and on a crank whose torsional mode rings
//! through the next window (a tone wheel on the crank nose), part of a misfire's loss shows in
//! the following stroke's window too, as a fixed fraction `r` of it (a linear system: the
//! stroke after a misfire reads `d' = m' + r d`). The classifier learns `r`, for each
//! cylinder's window into the next (the torsional mode's phase differs along the crank), as
//! the running median of `d' / d` over the strokes that follow an isolated flag (one whose
//! cylinder was not flagged the cycle before: a cylinder that misfires every cycle may have a
//! dead neighbour, whose own loss is no spill), within 0..1.5 in steps of 1/64 (with the
//! torsional mode's lag the next window can lose more than the misfire's own), and judges that stroke on its own part, `d' - r d`: a second misfire right after
//! the first still shows as `m'`, the spill alone as nothing.
//!
//! Size of a misfire: a missing combustion removes one stroke's whole work, so the metric of a
//! misfire is of the same size every time at a given operating point, and it scales as
//! `1 / w^2` (the work over the crank's kinetic energy). The classifier tracks a decaying peak
//! of the candidate losses (below the threshold), normalised by `w^2`, and flags only a loss
//! of at least a quarter of it: without combustion variation the spread,
//! and so the threshold, falls to the timer's noise, and the crank's ringing after a misfire
//! (a governor's or a load's answer, a few per cent of the misfire's loss) would cross it.
//!
//! Noise floor: the segment speeds are least-squares fits through every
//! tooth edge of a window ([`crate::stroke`]), and the threshold never falls below `k` times
//! the metric's quantisation noise predicted from the timer's resolution `q`: a window of
//! duration `T` fitted through `n` edges has a relative speed error of about
//! `q / (sqrt(n) T)`, and the metric (twice the relative speed change of two independent
//! windows) `sigma_q = 2 sqrt 2 q / (sqrt(n) T)`, which grows as `w` (the metric's misfire
//! signal falls as `1 / w^2`): the threshold follows speed at once, not only through the
//! running spread.
//!
//! Rough road (random load torque): a load step also moves the metric, but in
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
/// The spill ratio `r` in Q8 (module docs) before any misfire was seen: one half.
const SPILL_START_Q8: u16 = 128;
/// The spill ratio's step per observation, Q8 (1/64).
const SPILL_STEP_Q8: u16 = 4;
/// A next stroke that lost this share of the flagged one's loss or more (Q8, 1.6) lost it on
/// its own.
const SPILL_OWN_Q8: u16 = 410;
/// The largest spill ratio, Q8 (1.5: with the torsional mode's lag, the next window can lose
/// more than the misfire's own).
const SPILL_MAX_Q8: u16 = 384;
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
    /// The loss (the deviation, less the previous flagged stroke's spill) is at least a quarter
    /// of the size of a misfire at this speed (module docs, "Size of a misfire"); true while
    /// no misfire-sized loss was seen yet. A loss that is not cannot be a missing combustion.
    pub misfire_sized: bool,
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
    /// The profile's spread still has to be carried to the speed of the first stroke
    /// ([`Self::set_profile`]).
    spread_at_learned_speed: bool,
    /// Events left in a rough-road suspension.
    rough_hold: u16,
    /// Strokes since the last flagged one (saturating).
    since_flag: u8,
    /// Deviation of the last flagged stroke, ppm.
    last_flag_dev: i64,
    /// Cylinder index of the last flagged stroke.
    last_flag_ci: u8,
    /// By cylinder index (bit): its last stroke was flagged.
    flag_bits: u16,
    /// The last flagged stroke's cylinder was not flagged one cycle before it.
    last_flag_isolated: bool,
    /// By cylinder index (bit): its last stroke rebounded by more than 60 % of the loss of the
    /// stroke just before it.
    rebounds: u16,
    /// The learned spill ratio into the next window, Q8, by the flagged stroke's cylinder
    /// index (module docs).
    spill_q8: [u16; N],
    /// Decaying peak of the candidate losses times `w^2` (ppm deg^2/s^2), 0 before the
    /// first candidate (module docs, "Size of a misfire").
    misfire_size: u64,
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
            spread_at_learned_speed: false,
            rough_hold: 0,
            since_flag: u8::MAX,
            last_flag_dev: 0,
            last_flag_ci: 0,
            rebounds: 0,
            flag_bits: 0,
            last_flag_isolated: false,
            spill_q8: [SPILL_START_Q8; N],
            misfire_size: 0,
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
        self.spread_at_learned_speed = p.speed_mdeg_s > 0;
        self.profile = Some(p);
        self.gate = Gate::Filling;
    }

    /// Carries the profile's spread from the speed it was learned at to `speed_mdeg_s`, once,
    /// at the first stroke after [`Self::set_profile`]: the metric is a stroke's work over
    /// the crank's kinetic energy, so it and its spread from combustion variation scale as
    /// `1 / w^2` (module docs). The running spread then follows on its own, but only through
    /// events it judges healthy: started from a spread learned at 2000 rpm, an engine at
    /// 800 rpm (six times the spread) put nearly every event past the rough-road rule, which
    /// judged none of them and so never let the spread grow.
    fn carry_spread_to(&mut self, speed_mdeg_s: u32) {
        if !core::mem::take(&mut self.spread_at_learned_speed) || speed_mdeg_s == 0 {
            return;
        }
        let Some(learned) = self.profile.as_ref().map(|p| u64::from(p.speed_mdeg_s)) else {
            return;
        };
        let w = u64::from(speed_mdeg_s);
        // spread * (learned / w)^2, each ratio in Q16 and bounded to 1/16 .. 16.
        let r = ((learned << 16) / w).clamp(1 << 12, 1 << 20);
        let scaled = (((u64::from(self.spread_x16) * r) >> 16) * r) >> 16;
        self.spread_x16 = u32::try_from(scaled).unwrap_or(u32::MAX).max(1);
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

    /// The threshold's floor from the timer's resolution at the last stroke, ppm of the
    /// metric: `noise_floor_x10 / 10` times its predicted quantisation noise (module docs,
    /// "Noise floor").
    pub fn noise_floor_ppm(&self) -> u32 {
        self.noise_floor_ppm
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
        self.rebounds = 0;
        self.flag_bits = 0;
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
        self.carry_spread_to(s.segment_speed);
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
            misfire_sized: true,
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
        //
        // Engine-synchronous rebounds: with two dead cylinders of four the strokes after them
        // win back the whole loss in one stroke, every cycle. A rebound after a loss, of up to
        // one and a half times it, that the same cylinder also showed one cycle ago is such a
        // pattern, not a rough road (a road does not repeat with the engine's cycle).
        let rebound =
            self.since_loss < RECOVERY_STROKES && dev > 0 && dev * 10 > -self.loss_dev * 6;
        let bit = 1u16 << (ci % 16);
        let periodic = rebound && self.rebounds & bit != 0 && dev * 10 <= -self.loss_dev * 15;
        self.rebounds = if rebound {
            self.rebounds | bit
        } else {
            self.rebounds & !bit
        };
        let recovery =
            self.since_loss < RECOVERY_STROKES && (dev * 10 <= -self.loss_dev * 6 || periodic);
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
        // The stroke right after a flagged one is judged on its own part of the loss, without
        // the spill of the flagged one (module docs).
        let own = if next_to_flag {
            self.learn_spill(dev);
            let r = self.spill_q8.get(usize::from(self.last_flag_ci)).copied();
            dev - (i64::from(r.unwrap_or(0)) * self.last_flag_dev) / 256
        } else {
            dev
        };
        v.misfire_sized = self.misfire_sized(own, own < -thr);
        let misfire_like = own < -thr && v.misfire_sized;
        let bit = 1u16 << (ci % 16);
        if misfire_like {
            // Also while suspended: the strokes after a misfire-like loss are its recovery, so
            // a continuous misfire's own pattern does not keep the rough-road rule engaged.
            self.since_flag = 0;
            self.last_flag_dev = dev;
            self.last_flag_ci = ci as u8;
            self.last_flag_isolated = self.flag_bits & bit == 0;
        }
        self.flag_bits = if misfire_like {
            self.flag_bits | bit
        } else {
            self.flag_bits & !bit
        };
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

    /// One observation of the spill ratio: `dev` is the deviation of the stroke after a
    /// flagged one (deviation `last_flag_dev < 0`); the running median moves one step
    /// towards `dev / last_flag_dev`, within 0..1.5. Only an isolated flag teaches it (its
    /// cylinder was not flagged one cycle before): a cylinder that misfires every cycle may
    /// have a dead neighbour, whose own loss would be learned as spill; and a next stroke that
    /// lost 1.6 times the flagged one's loss or more lost it on its own.
    fn learn_spill(&mut self, dev: i64) {
        let lost = -dev;
        let flagged = -self.last_flag_dev;
        let Some(r) = self.spill_q8.get_mut(usize::from(self.last_flag_ci)) else {
            return;
        };
        if !self.last_flag_isolated
            || flagged <= 0
            || 256 * lost >= i64::from(SPILL_OWN_Q8) * flagged
        {
            return;
        }
        if 256 * lost > i64::from(*r) * flagged {
            *r = (*r + SPILL_STEP_Q8).min(SPILL_MAX_Q8);
        } else {
            *r = r.saturating_sub(SPILL_STEP_Q8);
        }
    }

    /// The learned spill ratio from `cylinder`'s window into the next one, 1/256 (module
    /// docs); `None` for a cylinder the engine does not have.
    pub fn spill_q8(&self, cylinder: u8) -> Option<u16> {
        let i = usize::from(cylinder).checked_sub(1)?;
        (i < usize::from(self.cylinders)).then(|| self.spill_q8[i])
    }

    /// Whether a loss `own` (ppm) is at least a quarter of the tracked size of a misfire at
    /// this stroke's speed (module docs). A `candidate` (a loss beyond the threshold) also
    /// updates the tracked size, a decaying peak of the candidates' losses times `w^2` (starting at the
    /// first one): a larger candidate raises it (at most to twice what it was, so one outlier
    /// cannot hide the misfires after it), every smaller one lowers it by 1/64.
    fn misfire_sized(&mut self, own: i64, candidate: bool) -> bool {
        let w = self.prev.map_or(0, |(_, _, w)| u64::from(w / 1000));
        let x = if own < 0 {
            own.unsigned_abs()
                .min(1 << 24)
                .saturating_mul(w.saturating_mul(w))
        } else {
            0
        };
        let m = self.misfire_size;
        if candidate {
            self.misfire_size = if m == 0 {
                x
            } else if x > m {
                x.min(m.saturating_mul(2)).max(m.saturating_add(1))
            } else {
                m - (m >> 6).max(1).min(m)
            };
        }
        m == 0 || x.saturating_mul(4) >= m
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
mod tests;
