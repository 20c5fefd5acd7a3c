//! The misfire monitor core: tooth decoder -> 720-degree phase -> stroke windows -> per-stroke
//! peaks -> residual -> one state per cycle -> Markov counters (thesis chapter 6, Figure 6.3).
//!
//! Sans-IO: [`Monitor::handle`] takes one [`ToothEvent`] and returns what happened
//! ([`Output`]: a sync event, a finished stroke, a finished cycle). [`Monitor::poll_at`] says
//! when to call [`Monitor::handle_timeout`] if no edge arrives (engine stalled). No clock,
//! no allocation, integers only.

use crate::config::{
    CYCLE_MDEG, ConfigError, MonitorConfig, PeakKind, PhaseSource, Reference, ResidualKind,
};
use crate::decoder::{Decoded, SyncLossReason, ToothDecoder};
use crate::event::{Channel, ToothEvent};
use crate::fastdiv::{div_i64_u32, div_u64_u32};
use crate::loss_scale::LossScale;
use crate::markov::MarkovCounters;
use crate::phase::{PhaseChange, PhaseTracker};
use crate::residual::{residual, state_of, trend_free};
use crate::stroke::{StrokeAcc, StrokeObservation};
use obd_wire::Instant;

/// A synchronisation or phase event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SyncEvent {
    /// The crank sync was lost (counted when it had been confirmed).
    Lost(SyncLossReason),
    /// The 720-degree phase became known.
    PhaseAcquired,
    /// A cam or igniter input contradicted the phase; it was re-set and the cycle dropped.
    PhaseError,
}

/// One complete engine cycle (all N strokes seen in firing order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CycleObservation<const N: usize> {
    /// Complete cycles before this one (learning cycles included).
    pub index: u32,
    /// Per-cylinder peaks `w` (the configured [`PeakKind`], with the profile's peak correction
    /// applied when one is set), mdeg/s, by cylinder number - 1.
    pub peaks: [u32; N],
    /// Per-cylinder segment (mean window) speeds, mdeg/s, by cylinder number - 1.
    pub segment_speeds: [u32; N],
    /// Per-cylinder firing TDC times, ns, by cylinder number - 1.
    pub tdc_time_ns: [u64; N],
    /// Residual (Eq 6.8, Eq 6.18 or the trend-free loss), mdeg/s, positive = lost speed, by
    /// cylinder number - 1.
    pub residual: [i64; N],
    /// The cycle's state (Eq 6.9) as a cylinder number, or `None` while learning the reference
    /// (or, with the trend-free residual, when the stroke before the cycle was not seen: the
    /// first cycle after a sync or phase loss).
    pub state: Option<u8>,
}

/// What one input did. Most crank edges produce nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Output<const N: usize> {
    /// A sync or phase event.
    pub sync: Option<SyncEvent>,
    /// A power stroke that ended at this edge (the per-combustion-event hook).
    pub stroke: Option<StrokeObservation>,
    /// A cycle that ended at this edge.
    pub cycle: Option<CycleObservation<N>>,
}

/// What one edge does inside the monitor: the sync event, whether a stroke ended (its
/// observation is kept in the monitor until [`Monitor::handle`] copies it out) and the slot for
/// a cycle that ended (in the caller's frame). The per-tooth path never writes a whole
/// [`Output`]: a consumer's `Output` is written with three tags on most edges.
struct Step<'a, const N: usize> {
    sync: Option<SyncEvent>,
    stroke: bool,
    cycle: &'a mut Option<CycleObservation<N>>,
}

/// Where the monitor is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Looking for the wheel's reference.
    Searching,
    /// Crank synced, waiting for the cam or an igniter pulse ("no phase").
    NoPhase,
    /// Phased, learning the model reference.
    Learning,
    /// Producing states.
    Running,
}

/// The monitor for up to `N` cylinders (the configured count may be smaller).
#[derive(Clone, Debug)]
pub struct Monitor<const N: usize> {
    cfg: MonitorConfig<N>,
    decoder: ToothDecoder,
    phase: PhaseTracker,
    /// Crank angle of the last confirmed tooth.
    last_crank: Option<u32>,
    /// Cycle angle of the last edge when phased.
    last_cycle: Option<u32>,
    stroke: Option<StrokeAcc>,
    peaks: [u32; N],
    segments: [u32; N],
    tdc: [u64; N],
    mask: u16,
    reference: [u32; N],
    learn_sum: [u64; N],
    learned: u16,
    complete: u32,
    markov: MarkovCounters<N>,
    /// The wheel's regular tooth pitch, mdeg.
    pitch_mdeg: u32,
    /// Window start (cycle angle, mdeg) of each firing position.
    starts: [u32; N],
    /// Profile correction of the peaks (Q16, by cylinder number - 1), see [`crate::profile`].
    peak_q16: [u32; N],
    /// Profile correction of the segment speeds (Q24, by cylinder number - 1), for the
    /// trend-free state.
    seg_q24: [u32; N],
    /// Corrected segment speeds of the cycle in progress, by cylinder number - 1.
    seg_corrected: [u32; N],
    /// The first half interval beside an extra tooth (cycle angle, start time, period,
    /// interval), waiting for its second half.
    half: Option<(u32, u64, u32, u32)>,
    /// The last finished stroke: its firing position and raw segment speed (corrected when it
    /// is compared, with the corrections of the cycle it is compared in).
    last_stroke: Option<(u8, u32)>,
    /// The corrected segment speed of the stroke before this cycle's first one.
    before: Option<u32>,
    /// Sums over the cycles that produced a state: each cylinder's trend-free loss and the
    /// cycle's mean corrected segment speed (mdeg/s), for [`Self::mean_loss_ppm`].
    loss_sum: [i64; N],
    speed_sum: u64,
    /// Per-cylinder spreads of the trend-free loss: the state is the largest loss on each
    /// cylinder's own scale ([`crate::loss_scale`]).
    scale: LossScale<N>,
    /// The stroke that ended at the last edge that ended one (copied out by `handle`).
    stroke_obs: Option<StrokeObservation>,
}

impl<const N: usize> Monitor<N> {
    /// A monitor for a checked configuration, `F` seeded with ones (Eq 7.2).
    pub fn new(cfg: MonitorConfig<N>) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let decoder = ToothDecoder::with_tolerance(cfg.wheel, cfg.tolerance_permille)
            .map_err(|_| ConfigError::Wheel)?;
        let reference = match cfg.residual {
            ResidualKind::ModelReference(Reference::Fixed(r)) => r,
            _ => [0; N],
        };
        Ok(Monitor {
            cfg,
            decoder,
            phase: PhaseTracker::new(),
            last_crank: None,
            last_cycle: None,
            stroke: None,
            peaks: [0; N],
            segments: [0; N],
            tdc: [0; N],
            mask: 0,
            reference,
            learn_sum: [0; N],
            learned: 0,
            complete: 0,
            markov: MarkovCounters::new(cfg.cylinders, true),
            starts: {
                let mut st = [0u32; N];
                for (k, x) in st.iter_mut().enumerate().take(usize::from(cfg.cylinders)) {
                    *x = cfg.window_start_mdeg(k);
                }
                st
            },
            peak_q16: [crate::profile::Q16_ONE; N],
            seg_q24: [crate::profile::Q24_ONE; N],
            seg_corrected: [0; N],
            half: None,
            last_stroke: None,
            before: None,
            loss_sum: [0; N],
            speed_sum: 0,
            scale: LossScale::new(),
            stroke_obs: None,
            pitch_mdeg: match cfg.wheel {
                crate::wheel::Wheel::MissingTooth { positions, .. }
                | crate::wheel::Wheel::ExtraTooth { positions } => {
                    crate::wheel::REV_MDEG / u32::from(positions)
                }
            },
        })
    }

    /// Applies a learned profile's peak corrections (Q16, by cylinder number - 1) to every
    /// later cycle's peaks before the residual: the thesis's states then no
    /// longer pile onto the cylinders a tooth-spacing error favours.
    pub fn set_peak_correction(&mut self, q16: [u32; N]) {
        self.peak_q16 = q16;
    }

    /// Applies a learned profile's segment-speed corrections (Q24, by cylinder number - 1) to
    /// the trend-free state ([`ResidualKind::TrendFree`]): a tone wheel's tooth-spacing error
    /// makes some windows read fast and others slow, which the state would otherwise pile
    /// onto one cylinder.
    pub fn set_segment_correction(&mut self, q24: [u32; N]) {
        self.seg_q24 = q24;
    }

    /// The segment-speed corrections in force (Q24, by cylinder number - 1): the profile's, or
    /// its bands' at the last cycle's operating point ([`crate::profile::Bands`]).
    pub fn segment_correction(&self) -> &[u32; N] {
        &self.seg_q24
    }

    /// Each cylinder's mean speed loss against the stroke before it in firing order (the
    /// trend-free comparison, on corrected segment speeds) over the cycles whose preceding
    /// stroke was seen, ppm of the mean speed (positive = the cylinder loses speed on average;
    /// by cylinder number - 1).
    /// A weak cylinder shows as a positive mean loss; so does an uncorrected tooth-spacing
    /// error, which [`crate::verdict::tooth_error_allowance_ppm`] bounds.
    pub fn mean_loss_ppm(&self) -> [i32; N] {
        let mut out = [0i32; N];
        if self.speed_sum == 0 {
            return out;
        }
        for c in 0..usize::from(self.cfg.cylinders).min(N) {
            let v = i128::from(self.loss_sum[c]) * 1_000_000 / i128::from(self.speed_sum);
            out[c] = v.clamp(i128::from(i32::MIN), i128::from(i32::MAX)) as i32;
        }
        out
    }

    /// The mean speed of the chain's cycles, mdeg/s; 0 before any cycle.
    pub fn mean_speed_mdeg_s(&self) -> u32 {
        let cycles = u64::from(self.markov.cycles());
        if cycles == 0 {
            return 0;
        }
        u32::try_from(self.speed_sum / cycles).unwrap_or(u32::MAX)
    }

    /// Three point three standard errors of a cylinder's mean loss (ppm, the largest over the
    /// cylinders): the loss's spread from [`crate::loss_scale`] (a median absolute deviation,
    /// times 1.4826 for one sigma) over the square root of the cycles, in ppm of the mean
    /// speed. A mean loss below it is not evidence of a weak cylinder (one-sided, z = 3.3, as
    /// the chain's share test in [`crate::verdict`]). 0 before any cycle.
    pub fn mean_loss_bound_ppm(&self) -> u32 {
        let cycles = u64::from(self.markov.cycles());
        if self.speed_sum == 0 || cycles == 0 {
            return 0;
        }
        let n = usize::from(self.cfg.cylinders).min(N);
        let spread = (0..n)
            .map(|c| self.scale.spread(c).max(0) as u64)
            .max()
            .unwrap_or(0);
        // 3.3 * 1.4826 = 4.893; mean speed = speed_sum / cycles.
        let v = u128::from(spread) * 4_893_000 * u128::from(crate::classify::isqrt(cycles))
            / u128::from(self.speed_sum);
        u32::try_from(v).unwrap_or(u32::MAX)
    }

    /// The chain's evidence for [`crate::verdict::decide`]: state counts, cycles and mean
    /// losses (trend-free, whatever residual gives the states), with the tooth-error allowance
    /// when `uncorrected` (no profile corrects the wheel).
    /// `min_loss_ppm` is the smallest mean loss that counts as a weak cylinder (0: any).
    pub fn chain_evidence(
        &self,
        uncorrected: bool,
        min_loss_ppm: u32,
    ) -> crate::verdict::ChainEvidence<N> {
        crate::verdict::ChainEvidence {
            state_counts: *self.markov.state_counts(),
            cycles: self.markov.cycles(),
            mean_loss_ppm: self.mean_loss_ppm(),
            min_loss_ppm,
            outside_profile: false,
            allowance_ppm: uncorrected
                .then(|| crate::verdict::tooth_error_allowance_ppm(&self.cfg)),
        }
    }

    /// The peak corrections in use (Q16; all `Q16_ONE` = none).
    pub fn peak_correction(&self) -> &[u32; N] {
        &self.peak_q16
    }

    /// The configuration.
    pub fn config(&self) -> &MonitorConfig<N> {
        &self.cfg
    }

    /// The Markov counters (F, state counts, cycle counter, decisions).
    pub fn markov(&self) -> &MarkovCounters<N> {
        &self.markov
    }

    /// Confirmed crank syncs lost.
    pub fn sync_losses(&self) -> u32 {
        self.decoder.sync_losses()
    }

    /// Crank syncs confirmed (first sync and re-syncs).
    pub fn syncs(&self) -> u32 {
        self.decoder.syncs()
    }

    /// Phase inputs that contradicted the phase.
    pub fn phase_errors(&self) -> u32 {
        self.phase.errors()
    }

    /// Complete cycles seen (learning cycles included).
    pub fn complete_cycles(&self) -> u32 {
        self.complete
    }

    /// The model reference in use (learned or fixed), by cylinder number - 1.
    pub fn reference(&self) -> &[u32; N] {
        &self.reference
    }

    /// Where the monitor is.
    pub fn status(&self) -> Status {
        if !self.decoder.is_confirmed() {
            Status::Searching
        } else if self.phase.revolution().is_none() {
            Status::NoPhase
        } else if self.learning() {
            Status::Learning
        } else {
            Status::Running
        }
    }

    fn learning(&self) -> bool {
        matches!(self.cfg.residual, ResidualKind::ModelReference(Reference::Learn { cycles }) if self.learned < cycles)
    }

    /// When to call [`Self::handle_timeout`] if no edge arrives before (the stall deadline).
    pub fn poll_at(&self) -> Option<Instant> {
        self.decoder
            .stall_deadline_ns()
            .map(|ns| Instant(ns.div_ceil(1000)))
    }

    /// Time passed without an edge: declares a stall once the deadline is reached.
    pub fn handle_timeout(&mut self, now: Instant) -> Output<N> {
        match self.decoder.handle_timeout(now.0.saturating_mul(1000)) {
            Some(Decoded::Lost { reason, .. }) => {
                self.drop_all();
                Output {
                    sync: Some(SyncEvent::Lost(reason)),
                    stroke: None,
                    cycle: None,
                }
            }
            _ => Output {
                sync: None,
                stroke: None,
                cycle: None,
            },
        }
    }

    /// Feeds one edge.
    #[inline(always)]
    pub fn handle(&mut self, ev: ToothEvent) -> Output<N> {
        // The `Output` (about 160 bytes for four cylinders) is made here, in the caller's frame,
        // from the few bytes the per-edge work reports ([`Step`]): three tags on most edges,
        // the observations copied only when a stroke or a cycle ended. (Written in place
        // through a pointer, or returned from a function that is not inlined, the whole
        // `Output` would be copied once more per edge.)
        let mut cycle = None;
        let mut step = Step {
            sync: None,
            stroke: false,
            cycle: &mut cycle,
        };
        self.step(ev, &mut step);
        let (sync, stroke) = (step.sync, step.stroke);
        let mut out = Output {
            sync,
            stroke: None,
            cycle: None,
        };
        if stroke {
            out.stroke = self.stroke_obs;
        }
        if cycle.is_some() {
            out.cycle = cycle;
        }
        out
    }

    #[inline(never)]
    fn step(&mut self, ev: ToothEvent, out: &mut Step<'_, N>) {
        match ev.channel {
            Channel::Crank => self.on_crank(ev.time_ns, out),
            Channel::Cam => {
                if self.cfg.phase != PhaseSource::Ignition {
                    self.phase.on_cam();
                }
            }
            Channel::Ignition(c) => out.sync = self.on_ignition(c),
        }
    }

    fn drop_cycle(&mut self) {
        self.stroke = None;
        self.mask = 0;
        self.last_stroke = None;
        self.before = None;
        self.markov.break_chain();
    }

    fn drop_all(&mut self) {
        self.drop_cycle();
        self.phase.reset();
        self.last_crank = None;
        self.last_cycle = None;
        self.half = None;
    }

    fn on_ignition(&mut self, c: u8) -> Option<SyncEvent> {
        if self.cfg.phase == PhaseSource::Cam || !self.decoder.is_confirmed() {
            return None;
        }
        let (Some(pos), Some(crank)) = (self.cfg.firing_position(c), self.last_crank) else {
            return None;
        };
        let tdc = self.cfg.tdc_angle_mdeg(pos);
        let sync = match self.phase.on_ignition(crank, tdc) {
            PhaseChange::None => None,
            PhaseChange::Acquired => Some(SyncEvent::PhaseAcquired),
            PhaseChange::Error => {
                self.drop_cycle();
                Some(SyncEvent::PhaseError)
            }
        };
        if sync.is_some() {
            self.last_cycle = self
                .phase
                .revolution()
                .map(|r| crank + u32::from(r) * crate::wheel::REV_MDEG);
        }
        sync
    }

    fn on_crank(&mut self, time_ns: u64, out: &mut Step<'_, N>) {
        let prev_time = self.decoder.last_time_ns();
        let tooth = match self.decoder.on_edge(time_ns) {
            Decoded::Searching => return,
            Decoded::Lost { reason, .. } => {
                self.drop_all();
                out.sync = Some(SyncEvent::Lost(reason));
                return;
            }
            Decoded::Tooth(t) if !t.confirmed => return,
            Decoded::Tooth(t) => t,
        };
        self.last_crank = Some(tooth.angle_mdeg);
        let (change, cycle_angle) = self.phase.on_tooth(tooth.angle_mdeg, tooth.index == 0);
        match change {
            PhaseChange::None => {}
            PhaseChange::Acquired => out.sync = Some(SyncEvent::PhaseAcquired),
            PhaseChange::Error => {
                self.drop_cycle();
                self.last_cycle = None;
                out.sync = Some(SyncEvent::PhaseError);
            }
        }
        let Some(c) = cycle_angle else {
            self.last_cycle = None;
            return;
        };
        if let Some(c_prev) = self.last_cycle {
            self.on_tooth_interval(c_prev, prev_time, tooth.period_ns, tooth.interval_mdeg, out);
        }
        self.last_cycle = Some(c);
    }

    /// Hands one decoded tooth interval to the stroke windows as whole pitches, so that every
    /// window's speed fit sees the same pattern of edges whatever the wheel's reference: a
    /// missing-tooth gap of `k` pitches becomes `k` intervals with the missing edges' times
    /// interpolated linearly, and the two half intervals beside an extra tooth become one
    /// interval (the extra tooth's edge is left out). Without this, the least-squares speed of
    /// a window that holds the gap differs from the others' by the curvature of the speed
    /// within the stroke (about 90 ppm at idle), a fixed bias the trend-free state would pile
    /// onto the cylinder after it. None of these intervals takes part in the thesis's peaks,
    /// which skip the reference as before.
    fn on_tooth_interval(
        &mut self,
        c_prev: u32,
        t_prev: u64,
        period: u32,
        interval: u32,
        out: &mut Step<'_, N>,
    ) {
        let pitch = self.pitch_mdeg.max(1);
        if interval == pitch {
            self.half = None;
            self.on_interval(c_prev, t_prev, period, interval, true, out);
        } else if interval > pitch {
            self.half = None;
            let k = (interval / pitch).max(1);
            let (mut c, mut t) = (c_prev, t_prev);
            for j in 1..=k {
                let end = t_prev + div_u64_u32(u64::from(period) * u64::from(j), k);
                let p = u32::try_from(end - t).unwrap_or(u32::MAX);
                self.on_interval(c, t, p, pitch, false, out);
                c = wrap_cycle(c + pitch);
                t = end;
            }
        } else {
            match self.half.take() {
                Some((c0, t0, p0, i0)) if i0 + interval == pitch => {
                    self.on_interval(c0, t0, p0.saturating_add(period), pitch, false, out);
                }
                _ => self.half = Some((c_prev, t_prev, period, interval)),
            }
        }
    }

    /// One whole-pitch interval: into the stroke in progress (the per-tooth path, inlined), or
    /// across a window boundary ([`Self::on_boundary`], once per stroke).
    #[inline(always)]
    fn on_interval(
        &mut self,
        c_prev: u32,
        t_prev: u64,
        period: u32,
        interval: u32,
        regular: bool,
        out: &mut Step<'_, N>,
    ) {
        // Per-tooth path: 32-bit arithmetic only (a 64-bit division is a library call on a
        // Cortex-M3); angles are below 2 * 720 000 mdeg, so wrapping is a compare-subtract.
        let mid = wrap_cycle(c_prev + interval / 2);
        let rel0 = wrap_cycle(mid + CYCLE_MDEG - self.starts[0]);
        // Window index: one 32-bit division (rel0 * 12 < 2^24).
        let k = (rel0 * u32::from(self.cfg.cylinders) / CYCLE_MDEG) as usize;
        let tdc_k = self.starts[k.min(N - 1)];
        let rel = wrap_cycle(mid + CYCLE_MDEG - tdc_k);
        if let Some(s) = self.stroke.as_mut()
            && usize::from(s.position) == k
            && rel >= s.last_rel
        {
            s.add(period, interval, rel, regular, t_prev + u64::from(period));
            return;
        }
        self.on_boundary(
            c_prev, t_prev, period, interval, regular, out, k, tdc_k, rel,
        );
    }

    /// An interval whose midpoint starts window `k` (TDC `tdc_k`, relative angle `rel`): closes
    /// the stroke in progress and starts the next.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn on_boundary(
        &mut self,
        c_prev: u32,
        t_prev: u64,
        period: u32,
        interval: u32,
        regular: bool,
        out: &mut Step<'_, N>,
        k: usize,
        tdc_k: u32,
        rel: u32,
    ) {
        // A window boundary (TDC of firing position k) inside or near this interval.
        let mut d = i64::from(wrap_cycle(tdc_k + CYCLE_MDEG - c_prev));
        if d > i64::from(CYCLE_MDEG / 2) {
            d -= i64::from(CYCLE_MDEG);
        }
        let t_cross = (t_prev as i64)
            .saturating_add(div_i64_u32(i64::from(period) * d, interval.max(1)))
            .max(0) as u64;
        let n = usize::from(self.cfg.cylinders);
        if let Some(s) = self.stroke.take() {
            let follows = (usize::from(s.position) + 1) % n == k;
            if s.valid && follows {
                self.finish_stroke(&s, t_cross, out);
            } else {
                self.mask = 0;
                self.last_stroke = None;
            }
            if k == 0 {
                self.mask = 0;
            }
            let mut acc = StrokeAcc::new(k as u8, t_cross, follows, rel);
            acc.add(period, interval, rel, regular, t_prev + u64::from(period));
            self.stroke = Some(acc);
        } else {
            self.mask = 0;
            self.last_stroke = None;
            let mut acc = StrokeAcc::new(k as u8, t_cross, false, rel);
            acc.add(period, interval, rel, regular, t_prev + u64::from(period));
            self.stroke = Some(acc);
        }
    }

    fn finish_stroke(&mut self, s: &StrokeAcc, end_ns: u64, out: &mut Step<'_, N>) {
        let n = usize::from(self.cfg.cylinders);
        let pos = usize::from(s.position);
        let cyl = self.cfg.firing_order[pos];
        let window = CYCLE_MDEG / u32::from(self.cfg.cylinders);
        let mut obs = s.finish(cyl, end_ns, window);
        // With a window shift, the TDC time is extrapolated at the window's mean speed.
        let shift = i64::from(self.cfg.window_shift_mdeg);
        if shift != 0 {
            let dur = end_ns.saturating_sub(s.start_ns) as i64;
            let back = div_i64_u32(shift.saturating_mul(dur), window.max(1));
            obs.tdc_time_ns = (s.start_ns as i64).saturating_sub(back).max(0) as u64;
        }
        self.stroke_obs = Some(obs);
        out.stroke = true;
        let ci = usize::from(cyl) - 1;
        let raw = match self.cfg.peak {
            PeakKind::MaxSpeed => obs.max_speed,
            PeakKind::LongestPeriod => obs.min_speed,
        };
        self.peaks[ci] = crate::profile::Profile::<N>::apply(raw, self.peak_q16[ci]);
        self.segments[ci] = obs.segment_speed;
        let corrected =
            crate::profile::Profile::<N>::apply_q24(obs.segment_speed, self.seg_q24[ci]);
        self.seg_corrected[ci] = corrected;
        self.tdc[ci] = obs.tdc_time_ns;
        if pos == 0 {
            self.mask = 0;
            // The stroke before the cycle is corrected with this cycle's corrections: a banded
            // profile may have changed them at the cycle boundary, and the comparison must
            // use one set.
            self.before = match self.last_stroke {
                Some((p, w)) if usize::from(p) == n - 1 => {
                    let cl = usize::from(self.cfg.firing_order[n - 1])
                        .saturating_sub(1)
                        .min(N - 1);
                    Some(crate::profile::Profile::<N>::apply_q24(w, self.seg_q24[cl]))
                }
                _ => None,
            };
        }
        self.last_stroke = Some((s.position, obs.segment_speed));
        self.mask |= 1 << pos;
        if pos == n - 1 {
            let all = if n >= 16 { u16::MAX } else { (1u16 << n) - 1 };
            if self.mask == all {
                *out.cycle = Some(self.finish_cycle());
            }
            self.mask = 0;
        }
    }

    fn finish_cycle(&mut self) -> CycleObservation<N> {
        let n = usize::from(self.cfg.cylinders);
        let index = self.complete;
        self.complete = self.complete.saturating_add(1);
        let mut state = None;
        let r;
        if let ResidualKind::ModelReference(Reference::Learn { cycles }) = self.cfg.residual
            && self.learned < cycles
        {
            for c in 0..n {
                self.learn_sum[c] += u64::from(self.peaks[c]);
            }
            self.learned += 1;
            if self.learned == cycles {
                for c in 0..n {
                    self.reference[c] = (self.learn_sum[c] / u64::from(cycles)) as u32;
                }
            }
            r = [0; N];
        } else {
            // The trend-free losses, whatever residual gives the state: their means are the
            // chain's evidence of a weak cylinder ([`Self::mean_loss_ppm`]).
            let losses = self
                .before
                .map(|b| trend_free(&self.cfg, b, &self.seg_corrected));
            if let Some(mut prev) = self.before {
                // The mean loss is taken on the speed differences, not the energy form: the
                // mean of `w_prev^2 - w^2` also holds each window's speed variance, which
                // differs between cylinders on a ringing crank.
                for k in 0..n {
                    let c = usize::from(self.cfg.firing_order[k])
                        .saturating_sub(1)
                        .min(N - 1);
                    let d = i64::from(prev) - i64::from(self.seg_corrected[c]);
                    self.loss_sum[c] = self.loss_sum[c].saturating_add(d);
                    prev = self.seg_corrected[c];
                }
                let total: u64 = self.seg_corrected[..n].iter().map(|&x| u64::from(x)).sum();
                self.speed_sum = self.speed_sum.saturating_add(div_u64_u32(total, n as u32));
            }
            let trend_free_state = self.cfg.residual == ResidualKind::TrendFree;
            let r_state = if trend_free_state {
                losses
            } else {
                Some(residual(&self.cfg, &self.peaks, &self.reference))
            };
            match r_state {
                Some(x) => {
                    r = x;
                    // The thesis's residuals keep Eq 6.9 as written; the trend-free losses
                    // are compared on each cylinder's own scale.
                    let s = if trend_free_state {
                        self.scale.state_and_learn(&r, n)
                    } else {
                        state_of(&r, n)
                    };
                    self.markov.record(s);
                    state = Some(s + 1);
                }
                None => {
                    r = [0; N];
                    self.markov.break_chain();
                }
            }
        }
        CycleObservation {
            index,
            peaks: self.peaks,
            segment_speeds: self.segments,
            tdc_time_ns: self.tdc,
            residual: r,
            state,
        }
    }
}

/// `a mod 720 000` for `a < 2 * 720 000` (every caller: a cycle angle plus at most one
/// cycle): one compare-subtract.
#[inline(always)]
fn wrap_cycle(a: u32) -> u32 {
    debug_assert!(a < 2 * CYCLE_MDEG, "{a}");
    if a >= CYCLE_MDEG { a - CYCLE_MDEG } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wheel::Wheel;

    #[test]
    fn size_of_the_monitor_state_for_four_cylinders() {
        extern crate std;
        let markov = core::mem::size_of::<MarkovCounters<4>>();
        let total = core::mem::size_of::<Monitor<4>>();
        let decoder = core::mem::size_of::<ToothDecoder>();
        let config = core::mem::size_of::<MonitorConfig<4>>();
        std::println!(
            "size_of: MarkovCounters<4> = {markov} B, ToothDecoder = {decoder} B, \
             MonitorConfig<4> = {config} B, Monitor<4> total = {total} B"
        );
        assert!(markov <= 128);
        // 640 B before the per-cylinder loss spreads (`crate::loss_scale`, 8 B a cylinder).
        assert!(total <= 704, "{total}");
    }

    #[test]
    fn no_phase_without_cam_or_igniter() {
        let cfg = MonitorConfig::<4>::new(4, Wheel::W36_1, 0);
        let mut m = Monitor::new(cfg).unwrap();
        assert_eq!(m.status(), Status::Searching);
        for k in 0..35 * 4u64 {
            let i = k % 35;
            let out = m.handle(ToothEvent::crank((k / 35) * 36_000_000 + i * 1_000_000 + 1));
            assert_eq!(out.stroke, None);
            assert_eq!(out.cycle, None);
        }
        assert_eq!(m.status(), Status::NoPhase);
        m.handle(ToothEvent::cam(140_500_000));
        for k in 4 * 35..4 * 35 + 36u64 {
            let i = k % 35;
            m.handle(ToothEvent::crank((k / 35) * 36_000_000 + i * 1_000_000 + 1));
        }
        assert_eq!(m.status(), Status::Running);
        // The virtual clock: the stall deadline is 8 (M + 1) = 16 times the last period after
        // the last edge; the last edge ended the 2 ms gap.
        let last = m.decoder.last_time_ns();
        assert_eq!(
            m.poll_at(),
            Some(Instant((last + 16 * 2_000_000).div_ceil(1000)))
        );
        let out = m.handle_timeout(m.poll_at().unwrap());
        assert_eq!(out.sync, Some(SyncEvent::Lost(SyncLossReason::Stall)));
        assert_eq!(m.status(), Status::Searching);
        assert_eq!(m.sync_losses(), 1);
    }
}
