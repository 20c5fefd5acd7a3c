//! The part-2 detector: the thesis's [`Monitor`] plus profile learning, the
//! per-event classifier, the regulation state machine and the per-cylinder CUSUM, fed one
//! tooth event at a time (sans-IO, `no_std`, no allocation).
//!
//! Gating: without a profile the detector first learns one on the running engine, which must
//! be healthy then (`learn_cycles` cycles for the corrections, as many again for the metric
//! spread); no event is judged or counted until the profile is in place. A profile learned
//! before (the CLI's `misfire learn`, or a dongle's stored one) skips that.
//!
//! What an ECU (e.g. `ecu-sim`) calls: [`Detector::handle`] for each crank / cam edge,
//! [`Detector::handle_timeout`] at [`Detector::poll_at`], [`Detector::end_trip`] at key off;
//! then [`Detector::regulation`] gives the codes ([`RegulationMonitor::codes`]: pending for
//! Mode 07, confirmed for Mode 03, [`RegulationMonitor::mil_on`] for PID 01) and Mode 06
//! ([`RegulationMonitor::mode06`] for OBDMIDs $A1 - $AD), and
//! [`RegulationMonitor::clear_codes`] is Mode 04.
//!
//! Also from the ECU: [`Detector::set_rough_road`] (a rough road known from ABS wheel speeds
//! suspends counting), [`Detector::set_load_permille`] (the load for the catalyst-damage table,
//! [`RegulationMonitor::set_catalyst_table`]; the speed comes from the crank itself) and
//! [`RegulationMonitor::end_warm_up_cycle`] through [`Detector::regulation_mut`].
//!
//! Continuous misfire ([`crate::continuous`]): when one cylinder's classifier flags or the
//! thesis's states and the classifier's mean deviation say it is dead, every judged event of it
//! counts as a misfire in the regulation windows and the CUSUM.

use crate::classify::{ClassifierConfig, EventClassifier, EventVerdict, Gate};
use crate::config::{ConfigError, MonitorConfig};
use crate::continuous::ContinuousMisfire;
use crate::cusum::{Cusum, CusumConfig};
use crate::event::ToothEvent;
use crate::monitor::{Monitor, Output, SyncEvent};
use crate::profile::{LoadProxy, OperatingPoint, Profile, ProfileLearner};
use crate::regulation::{MisfireCode, RegulationConfig, RegulationEvent, RegulationMonitor};
use crate::verdict::{CountEvidence, Evidence, Verdict};
use obd_wire::Instant;

/// Everything the detector needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DetectorConfig<const N: usize> {
    /// The thesis monitor (engine geometry, wheel, peak and residual).
    pub monitor: MonitorConfig<N>,
    /// The per-event classifier.
    pub classifier: ClassifierConfig,
    /// Regulation thresholds.
    pub regulation: RegulationConfig,
    /// The early-warning CUSUM.
    pub cusum: CusumConfig,
    /// Cycles to learn the profile over when none is given.
    pub learn_cycles: u32,
    /// Without a profile: learn the corrections too (the engine is healthy while learning), or
    /// only the metric spread with identity corrections (nothing is known about the engine).
    pub learn_corrections: bool,
    /// Engine cycles a judged event is held before it is counted (1 ..= [`MAX_HOLD_CYCLES`]):
    /// a rough-road suspension withdraws the events still on hold.
    pub hold_cycles: u8,
}

impl<const N: usize> DetectorConfig<N> {
    /// Defaults around a monitor configuration: default classifier and CUSUM, 0.5 % / 10 %
    /// regulation rates, 200 learning cycles.
    pub fn new(monitor: MonitorConfig<N>) -> Self {
        DetectorConfig {
            monitor,
            classifier: ClassifierConfig::default(),
            regulation: RegulationConfig::new(monitor.cylinders),
            cusum: CusumConfig::default(),
            learn_cycles: 200,
            learn_corrections: true,
            hold_cycles: 1,
        }
    }
}

/// What one edge did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DetectorOutput<const N: usize> {
    /// The thesis monitor's output (sync events, the stroke, the cycle and its state).
    pub monitor: Output<N>,
    /// The classifier's verdict on the stroke that ended here.
    pub verdict: Option<EventVerdict>,
    /// What the regulation windows did with the event counted at this edge (`committed`).
    pub regulation: Option<RegulationEvent>,
    /// A cylinder (1-based) whose CUSUM alarmed at the event counted at this edge.
    pub early_warning: Option<u8>,
    /// The profile, when learning finished at this edge (persist it).
    pub learned: Option<Profile<N>>,
    /// The judged event counted at this edge (cylinder, misfire): judged events are held for
    /// [`DetectorConfig::hold_cycles`] engine cycles before the regulation windows and the
    /// CUSUM count them, so that a rough-road suspension can withdraw them.
    pub committed: Option<(u8, bool)>,
    /// The TDC time (ns) of the event in `committed`.
    pub committed_tdc_ns: Option<u64>,
    /// The cylinder in continuous misfire after this edge ([`crate::continuous`]).
    pub continuous: Option<u8>,
}

/// Most engine cycles a judged event can be held before it is counted.
pub const MAX_HOLD_CYCLES: u8 = 2;
/// Capacity of the hold (two engine cycles of the largest engine).
const HOLD: usize = MAX_HOLD_CYCLES as usize * crate::config::MAX_CYLINDERS;

/// One held event.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Held {
    cylinder: u8,
    misfire: bool,
    /// The event lost speed (deviation below a quarter of the threshold's loss, and of a
    /// misfire's size, [`EventVerdict::misfire_sized`]): in continuous misfire such an event
    /// counts as a misfire even when it did not pass the threshold.
    loss: bool,
    tdc_ns: u64,
}

/// The detector for up to `N` cylinders.
#[derive(Clone, Debug)]
pub struct Detector<const N: usize> {
    monitor: Monitor<N>,
    classifier: EventClassifier<N>,
    learner: Option<ProfileLearner<N>>,
    regulation: RegulationMonitor<N>,
    cusum: Cusum<N>,
    misfires: [u32; N],
    judged: [u32; N],
    /// Judged events waiting before they are counted.
    hold: [Held; HOLD],
    hold_head: u8,
    hold_len: u8,
    continuous: ContinuousMisfire<N>,
    /// Load from the ECU, per mille (the catalyst table's load axis).
    load_permille: Option<u16>,
    hold_cycles: u8,
    /// Tooth-spacing corrections installed.
    corrected: bool,
    /// The learner (when there is one) learns corrections, not only the spread.
    learns_corrections: bool,
    /// The load proxy of the cycle in progress ([`crate::profile::OperatingPoint`]).
    load_proxy: LoadProxy,
    /// The last complete cycle's operating point.
    operating_point: Option<OperatingPoint>,
}

impl<const N: usize> Detector<N> {
    /// A detector that learns its profile first (`profile = None`) or uses a given one.
    pub fn new(cfg: DetectorConfig<N>, profile: Option<Profile<N>>) -> Result<Self, ConfigError> {
        let monitor = Monitor::new(cfg.monitor)?;
        let n = cfg.monitor.cylinders;
        let mut d = Detector {
            monitor,
            classifier: EventClassifier::new(n, cfg.classifier),
            learner: None,
            regulation: RegulationMonitor::new(cfg.regulation),
            cusum: Cusum::new(n, cfg.cusum),
            misfires: [0; N],
            judged: [0; N],
            hold: [Held::default(); HOLD],
            hold_head: 0,
            hold_len: 0,
            continuous: ContinuousMisfire::new(n),
            load_permille: None,
            hold_cycles: cfg.hold_cycles.clamp(1, MAX_HOLD_CYCLES),
            corrected: false,
            learns_corrections: cfg.learn_corrections,
            load_proxy: LoadProxy::default(),
            operating_point: None,
        };
        match profile {
            Some(p) if p.cylinders == n && p.is_plausible() => d.install(p),
            Some(_) => return Err(ConfigError::Reference),
            None if cfg.learn_corrections => {
                d.learner = Some(
                    ProfileLearner::new(n, cfg.learn_cycles)
                        .with_firing_order(&cfg.monitor.firing_order),
                )
            }
            None => {
                d.classifier.set_profile(Profile::identity(n, 0));
                d.learner = Some(ProfileLearner::spread_only(n, cfg.learn_cycles));
            }
        }
        Ok(d)
    }

    fn install(&mut self, p: Profile<N>) {
        self.monitor.set_peak_correction(p.peak_q16);
        self.monitor.set_segment_correction(p.segment_q24);
        self.corrected = true;
        self.classifier.set_profile(p);
        if let Some(op) = self.operating_point {
            self.apply_band(op);
        }
        self.set_states_floor();
    }

    /// Gives the continuous decision's thesis view the profile's error bound as its floor
    /// ([`ContinuousMisfire::set_states_floor_ppm`]; the metric is an energy, twice the
    /// speed's ppm).
    fn set_states_floor(&mut self) {
        let floor = self.profile_error_bound_ppm().saturating_mul(2);
        self.continuous.set_states_floor_ppm(floor);
    }

    /// The operating point of the last complete cycle (its mean segment speed and load proxy,
    /// each smoothed as `x += (new - x) / 4` over the cycles): the point a banded profile's
    /// corrections are read at for the next cycle, and the point a learning cycle is put at.
    pub fn operating_point(&self) -> Option<OperatingPoint> {
        self.operating_point
    }

    /// Sets a banded profile's segment corrections at `op` in the monitor (nothing without
    /// bands, or while the spread is learned: the global set stays). Only the thesis's chain
    /// (its states and mean losses) reads the bands: the per-event classifier keeps the global
    /// set, because its per-cylinder baselines already follow a slowly moving bias, and
    /// corrections that move under them from cycle to cycle made their deviations drift (on a
    /// healthy speed swing of the torsional crank a continuous-misfire decision held).
    fn apply_band(&mut self, op: OperatingPoint) {
        if self.learner.is_none()
            && let Some(p) = self.classifier.profile()
            && p.bands.is_some()
        {
            let q = p.segment_correction_at(op);
            self.monitor.set_segment_correction(q);
        }
    }

    /// Whether tooth-spacing corrections are in use (a profile was given or learned with
    /// them): without them the thesis's chain can be biased by the wheel
    /// ([`crate::verdict::tooth_error_allowance_ppm`]).
    pub fn corrected(&self) -> bool {
        self.corrected
    }

    /// The thesis monitor (Markov counters, sync counts, status).
    pub fn monitor(&self) -> &Monitor<N> {
        &self.monitor
    }

    /// The classifier (gate, threshold, baselines, profile).
    pub fn classifier(&self) -> &EventClassifier<N> {
        &self.classifier
    }

    /// The regulation state machine (windows, codes, MIL, Mode 06).
    pub fn regulation(&self) -> &RegulationMonitor<N> {
        &self.regulation
    }

    /// Mutable regulation state (Mode 04 clears codes).
    pub fn regulation_mut(&mut self) -> &mut RegulationMonitor<N> {
        &mut self.regulation
    }

    /// The early-warning CUSUMs.
    pub fn cusum(&self) -> &Cusum<N> {
        &self.cusum
    }

    /// A rough road known from outside the crank signal (an ECU's ABS wheel speeds): while on,
    /// nothing is judged or counted, and the events still on hold are withdrawn when it starts.
    pub fn set_rough_road(&mut self, on: bool) {
        if on && !self.classifier.rough_road_reported() {
            self.hold_len = 0;
        }
        self.classifier.set_rough_road(on);
    }

    /// The engine load (per mille of full load, e.g. from PID $04) for the catalyst-damage
    /// table; without it the table is read at full load (its strictest rates).
    pub fn set_load_permille(&mut self, load: u16) {
        self.load_permille = Some(load);
    }

    /// The cylinder (1-based) in continuous misfire, if any.
    pub fn continuous_misfire(&self) -> Option<u8> {
        self.continuous.active()
    }

    /// Still learning the profile.
    pub fn learning(&self) -> bool {
        self.learner.is_some()
    }

    /// Judged events and misfires per cylinder counted since the start (by cylinder number -
    /// 1; the last cycle's events are still on hold).
    pub fn counts(&self) -> (&[u32; N], &[u32; N]) {
        (&self.judged, &self.misfires)
    }

    /// Every view of the run so far, for [`crate::verdict::decide`]: the regulation codes, the
    /// continuous decision, the counts, the CUSUM alarms and the thesis's chain (with the
    /// tooth-error allowance when no profile corrects the wheel).
    pub fn evidence(&self) -> Evidence<N> {
        let n = usize::from(self.monitor.config().cylinders).min(N);
        let (mut codes, mut multiple) = (0u16, false);
        for (code, status) in self.regulation.codes() {
            if !(status.pending || status.confirmed) {
                continue;
            }
            match code {
                MisfireCode::Multiple => multiple = true,
                MisfireCode::Cylinder(c) if c >= 1 && usize::from(c) <= n => codes |= 1 << (c - 1),
                MisfireCode::Cylinder(_) => {}
            }
        }
        Evidence {
            cylinders: self.monitor.config().cylinders,
            counts: Some(CountEvidence {
                judged: self.judged,
                misfires: self.misfires,
                codes,
                multiple,
                continuous: self.continuous.active(),
                early_warning: self.cusum.alarms(),
            }),
            chain: {
                let mut chain = self
                    .monitor
                    .chain_evidence(!self.corrected, self.chain_loss_floor_ppm());
                chain.outside_profile = self.corrected
                    && self
                        .classifier
                        .profile()
                        .is_some_and(|p| !p.covers_speed(self.monitor.mean_speed_mdeg_s()));
                if chain.outside_profile {
                    chain.allowance_ppm = Some(crate::verdict::tooth_error_allowance_ppm(
                        self.monitor.config(),
                    ));
                }
                chain
            },
        }
    }

    /// The smallest mean loss the chain may call a weak cylinder, ppm of the speed: the
    /// largest of three bounds on what a healthy cylinder may show, each known to the monitor:
    /// - 3.3 standard errors of the mean loss ([`crate::Monitor::mean_loss_bound_ppm`]);
    /// - when a profile corrects the wheel, what its own error may leave on a healthy cylinder
    ///   ([`Profile::correction_error_bound_ppm`]): a profile learned at idle and used at
    ///   2500 rpm leaves a mean loss of a few hundred ppm on some cylinder, which one depending
    ///   on the learning log's draw (`docs/misfire-verdict-matrix.md`);
    /// - the timer's resolution where the quantisation repeats: one sigma of a window's speed
    ///   quantisation ([`EventClassifier::noise_floor_ppm`] over 16), when the losses vary by
    ///   less than a quarter of it. Losses that vary less than the timer alone would make them
    ///   mean that the edges keep their place on the timer's grid from cycle to cycle (an
    ///   engine without combustion variation), so the quantisation's bias does not average
    ///   out; otherwise the edges wander across the grid and it does.
    ///
    /// A sixteenth of the classifier's threshold, the floor before the profile's error was
    /// known, kept the thesis's model at 6500 rpm from naming its dead cylinder (mean loss
    /// 45 ppm above the others, about 45 standard errors).
    pub fn chain_loss_floor_ppm(&self) -> u32 {
        let bound = self.monitor.mean_loss_bound_ppm();
        // One sigma of a window's speed quantisation, ppm of the speed (the noise floor is
        // `noise_floor_x10 / 10` = 8 sigma of the metric, which is twice the speed's change
        // of two windows).
        let quantisation = self.classifier.noise_floor_ppm() / 16;
        // The losses' own spread, from the bound: 3.3 of it over the root of the cycles.
        let cycles = u64::from(self.monitor.markov().cycles()).max(1);
        let spread = u64::from(bound) * crate::classify::isqrt(cycles) * 10 / 33;
        let resolution = if spread < u64::from(quantisation / 4) {
            quantisation
        } else {
            0
        };
        bound.max(self.profile_error_bound_ppm()).max(resolution)
    }

    /// What the profile's own error may leave on a healthy cylinder, ppm of the speed
    /// ([`Profile::correction_error_bound_ppm`]); 0 while no profile corrects the wheel.
    pub fn profile_error_bound_ppm(&self) -> u32 {
        if !self.corrected {
            return 0;
        }
        self.classifier
            .profile()
            .map_or(0, Profile::correction_error_bound_ppm)
    }

    /// The one verdict now ([`crate::verdict`]).
    pub fn verdict(&self) -> Verdict {
        crate::verdict::decide(&self.evidence())
    }

    /// When to call [`Self::handle_timeout`] (the monitor's stall deadline).
    pub fn poll_at(&self) -> Option<Instant> {
        self.monitor.poll_at()
    }

    /// No edge by `now`.
    pub fn handle_timeout(&mut self, now: Instant) -> Output<N> {
        let out = self.monitor.handle_timeout(now);
        if out.sync.is_some() {
            self.classifier.reset_history();
            self.continuous.reset();
        }
        out
    }

    /// Key off: ends the regulation trip.
    pub fn end_trip(&mut self) {
        self.regulation.end_trip();
    }

    /// Feeds one edge.
    pub fn handle(&mut self, ev: ToothEvent) -> DetectorOutput<N> {
        let m = self.monitor.handle(ev);
        let mut out = DetectorOutput {
            monitor: m,
            verdict: None,
            regulation: None,
            early_warning: None,
            learned: None,
            committed: None,
            committed_tdc_ns: None,
            continuous: None,
        };
        if matches!(m.sync, Some(SyncEvent::Lost(_) | SyncEvent::PhaseError)) {
            self.classifier.reset_history();
            self.continuous.reset();
            self.load_proxy = LoadProxy::default();
            self.operating_point = None;
        }
        if let Some(s) = m.stroke.as_ref() {
            self.load_proxy
                .on_stroke(s.position, s.max_speed, s.min_speed, s.segment_speed);
        }
        // The cycle's operating point; the next cycle's corrections are read there (after
        // this stroke was judged with the corrections of its own cycle).
        // The operating point is smoothed over about four cycles (the load proxy in its
        // logarithm): a band chosen by one cycle's speed or ripple follows that cycle's noise,
        // which correlates with the next cycle's per-window pattern and biased the cells (a
        // steady engine on a band boundary split into two cells that learned different
        // factors).
        let before = self.operating_point;
        let op = m.cycle.as_ref().map(|c| {
            let n = usize::from(self.monitor.config().cylinders).max(1);
            let s: u64 = c.segment_speeds[..n].iter().map(|&v| u64::from(v)).sum();
            let load = i32::from(self.load_proxy.load_log_q8());
            let load = match before {
                Some(b) => {
                    let l = i32::from(b.load_log_q8);
                    l + (load - l) / 4
                }
                None => load,
            };
            let speed = (s / n as u64) as i64;
            let speed = match before {
                Some(b) => {
                    let x = i64::from(b.speed_mdeg_s);
                    x + (speed - x) / 4
                }
                None => speed,
            };
            OperatingPoint {
                speed_mdeg_s: speed.clamp(0, i64::from(u32::MAX)) as u32,
                load_log_q8: load.clamp(0, i32::from(u16::MAX)) as u16,
            }
        });
        if op.is_some() {
            self.operating_point = op;
        }
        if let Some(learner) = self.learner.as_mut() {
            // A cycle is learned at the operating point its corrections will be read at: the
            // cycle before it (its own speed and ripple hold its own noise, which would bias a
            // band chosen by them).
            if let (Some(c), Some(at)) = (m.cycle.as_ref(), before.or(op))
                && learner.corrections().is_none()
                && let Some(p) = learner.add_cycle_at(c, at)
            {
                self.classifier.set_profile(p);
            }
            if let Some(s) = m.stroke.as_ref()
                && learner.corrections().is_some()
                && let Some(d) = self.classifier.learning_deviation(s)
                && let Some(p) = learner.add_metric_deviation(d)
            {
                self.learner = None;
                let was = self.corrected;
                self.install(p);
                // A spread-only learner keeps the identity corrections: still uncorrected.
                self.corrected = was || self.learns_corrections;
                self.set_states_floor();
                out.learned = Some(p);
            }
            if let Some(op) = op {
                self.apply_band(op);
            }
            return out;
        }
        if let Some(c) = m.cycle.as_ref()
            && let Some(state) = c.state
        {
            self.continuous.on_state(state);
        }
        if let Some(s) = m.stroke.as_ref() {
            // Speed from the crank (mdeg/s -> rpm), load from the ECU (full load if unknown).
            let rpm = (s.segment_speed / 6000).min(u32::from(u16::MAX)) as u16;
            self.regulation
                .set_operating_point(rpm, self.load_permille.unwrap_or(1000));
            let v = self.classifier.on_stroke(s);
            out.verdict = Some(v);
            if v.suspended && self.classifier.gate() == Gate::RoughRoad {
                // A rough-road suspension also withdraws the judged events still on hold:
                // a load dip just before the bump is not a misfire either.
                self.hold_len = 0;
            } else if !v.suspended {
                self.continuous
                    .on_event(v.cylinder, v.misfire, v.deviation_ppm, v.threshold_ppm);
                let cap =
                    usize::from(self.hold_cycles) * usize::from(self.monitor.config().cylinders);
                if usize::from(self.hold_len) == cap {
                    let h = self.hold[usize::from(self.hold_head)];
                    self.hold_head = ((usize::from(self.hold_head) + 1) % HOLD) as u8;
                    self.hold_len -= 1;
                    self.commit(h, &mut out);
                }
                let tail = (usize::from(self.hold_head) + usize::from(self.hold_len)) % HOLD;
                let quarter = i64::from(v.threshold_ppm / 4);
                self.hold[tail] = Held {
                    cylinder: v.cylinder,
                    misfire: v.misfire,
                    loss: i64::from(v.deviation_ppm) < -quarter && v.misfire_sized,
                    tdc_ns: v.tdc_time_ns,
                };
                self.hold_len += 1;
            }
        }
        if let Some(op) = op {
            self.apply_band(op);
        }
        out.continuous = self.continuous.active();
        out
    }

    /// Counts one judged event that survived its hold: a misfire when flagged, or when its
    /// cylinder is in continuous misfire and the event lost speed (a dead cylinder whose single
    /// events drown in the timer noise at high speed is still counted, but a cylinder that
    /// misfires at random -- which may pass the continuous decision's flag view -- is not
    /// credited with the events it fired).
    fn commit(&mut self, h: Held, out: &mut DetectorOutput<N>) {
        let cylinder = h.cylinder;
        let misfire = h.misfire || (h.loss && self.continuous.active() == Some(cylinder));
        out.committed_tdc_ns = Some(h.tdc_ns);
        let ci = usize::from(cylinder) - 1;
        self.judged[ci] = self.judged[ci].saturating_add(1);
        if misfire {
            self.misfires[ci] = self.misfires[ci].saturating_add(1);
        }
        out.regulation = Some(self.regulation.on_event(cylinder, misfire));
        if self.cusum.on_event(cylinder, misfire) {
            out.early_warning = Some(cylinder);
        }
        out.committed = Some((cylinder, misfire));
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::event::ToothEvent;
    use crate::wheel::Wheel;

    #[test]
    fn a_detector_learns_first_and_judges_nothing_before() {
        let mc = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
        let mut cfg = DetectorConfig::new(mc);
        cfg.learn_cycles = 5;
        let mut d = Detector::new(cfg, None).unwrap();
        assert!(d.learning());
        // A steady 36-1 wheel at 1000 rpm (6 deg/ms): teeth every 10 deg, cam once per cycle.
        let tooth_ns = 10_000_000 / 6;
        let mut t = 1_000_000u64;
        let mut learned = None;
        let mut verdicts = 0;
        for k in 0..(36 * 2 * 40u64) {
            let pos = k % 36;
            if k % 72 == 60 {
                d.handle(ToothEvent::cam(t + 1));
            }
            if pos != 35 {
                let o = d.handle(ToothEvent::crank(t));
                if let Some(p) = o.learned {
                    learned = Some(p);
                }
                if let Some(v) = o.verdict {
                    assert!(learned.is_some());
                    assert!(!v.misfire);
                    verdicts += 1;
                }
            }
            t += tooth_ns;
        }
        let p = learned.unwrap_or_else(|| {
            panic!(
                "profile learned: {} cycles, {:?}",
                d.monitor().complete_cycles(),
                d.monitor().status()
            )
        });
        assert!(!d.learning());
        assert_eq!(p.cycles, 5);
        assert!(verdicts > 20, "{verdicts}");
        assert_eq!(d.regulation().trip_counts(), &[0; 4]);
        // A given profile must fit the engine.
        assert!(Detector::new(cfg, Some(Profile::identity(3, 0))).is_err());
        assert!(Detector::new(cfg, Some(p)).is_ok());
    }

    #[test]
    fn a_banded_profile_is_read_at_the_measured_speed() {
        use crate::profile::{Bands, MIN_BAND_CYCLES, Q24_ONE};
        let mc = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
        let cfg = DetectorConfig::new(mc);
        let mut p = Profile::<4>::identity(4, 300);
        // Bands centred on 750 and 1250 rpm; an ideal wheel has no ripple (load proxy 0).
        let mut b = Bands::<4>::centred_on(0);
        b.cycles[1][0] = MIN_BAND_CYCLES;
        b.segment_q24[1][0] = [Q24_ONE, Q24_ONE + 1000, Q24_ONE, Q24_ONE];
        b.cycles[2][0] = MIN_BAND_CYCLES;
        b.segment_q24[2][0] = [Q24_ONE, Q24_ONE + 3000, Q24_ONE, Q24_ONE];
        b.borrow(&p.segment_q24);
        p.bands = Some(b);
        let mut d = Detector::new(cfg, Some(p)).unwrap();
        assert_eq!(
            d.monitor().segment_correction()[1],
            Q24_ONE,
            "the global set first"
        );
        // A steady 36-1 wheel at 1000 rpm: half way between the two centres.
        let tooth_ns = 10_000_000 / 6;
        let mut t = 1_000_000u64;
        for k in 0..(36 * 2 * 20u64) {
            if k % 72 == 60 {
                d.handle(ToothEvent::cam(t + 1));
            }
            if k % 36 != 35 {
                d.handle(ToothEvent::crank(t));
            }
            t += tooth_ns;
        }
        let op = d.operating_point().expect("cycles seen");
        assert!(op.speed_mdeg_s.abs_diff(6_000_000) < 6_000, "{op:?}");
        let q = d.monitor().segment_correction()[1];
        assert!(q.abs_diff(Q24_ONE + 2000) <= 40, "{q}");
        // The classifier keeps the global set.
        assert_eq!(d.classifier().profile().unwrap().segment_q24[1], Q24_ONE);
    }
}
