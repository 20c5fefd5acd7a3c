//! The simulated crank: `engine-sim`'s hybrid engine model (thesis chapter 5) run at the
//! car's operating point with the scenario's cylinder faults, its tone-wheel tooth events fed
//! to a real `misfire::Monitor` (thesis chapter 6), whose per-cycle verdicts, as
//! per-combustion-event flags ([`CycleVerdict::events`]), drive the engine ECU's
//! `misfire::RegulationMonitor` (Mode 06 and the misfire DTCs, [`crate::car`]).
//!
//! How the operating point is followed cheaply: the car's rpm is mapped to geometric bins
//! [`RPM_BIN_RATIO`] apart (with hysteresis), its calculated load to [`LOAD_LEVELS`], and
//! cylinder 3's misfire probability (scenario `misfire3`) to steps of
//! [`FAULT_STEP`]. Each operating point has its own cached [`Simulator`] (built once, about
//! 25 ms in a debug build), which carries on where it stopped when the car comes back to
//! that point. All simulators share one seed, so they share one tone wheel (the same
//! 0.05° spacing errors), as a real car would. Every `run_cycles` call ends at the same
//! crank angle, so switching simulators between calls keeps the crank angle continuous.
//!
//! The crank's speed is continuous too ([`CrankSim::drain_events`]): a band's simulator runs
//! at the band's centre speed, and its tooth intervals are stretched by the ratio of that
//! centre to the crank's mean speed ([`CrankSim::mean_rpm`]), a second-order lag
//! ([`crate::crank_speed`]) that follows the car's rpm, updated at every edge. The band is chosen
//! from that mean speed, so the stretch stays within the hysteresis (±4.7 %). At a band
//! switch the new simulator continues at the same crank angle (the cycle boundary) and at
//! the same mean speed, so the tooth period changes only by the difference between the two
//! bands' own fluctuation at that angle (a pure time scaling leaves the angle-domain
//! waveform alone). Without the stretch a switch was an instant step of one bin ratio
//! (about 7 %), which host-side misfire classifiers read as a misfire.
//!
//! The ECU's own monitor (below) reads each band's simulator in its own time base (its
//! intervals not stretched, shifted so that they stay monotonic), against that band's
//! calibration and rebuilt at each switch: a pure time scaling multiplies every speed of a
//! cycle alike, so this is the stretched crank read with a reference that follows the mean
//! speed.
//!
//! The monitor: 36-1 wheel, firing order 1-3-4-2, the crate's default longest-period peak
//! and half-stroke window shift. For the first [`LEARN_CYCLES`] evaluated cycles (all before
//! the misfire onset) the crank is healthy and the per-cylinder peaks, divided by the
//! nominal crank speed of the operating point, are averaged: the "reference tuned offline on
//! a healthy engine" of Eq 6.8, made relative so that it can be used at any rpm (tooth
//! spacing error biases the peaks in proportion to speed). After learning, the monitor runs
//! Eq 6.8 with `Reference::Fixed(ratio × nominal speed)` and is rebuilt with the rescaled
//! reference whenever the operating point changes (it re-synchronises within two cycles).
//!
//! The reference and the count threshold come from a calibration of each operating point
//! (rpm bin, load level) on the healthy model with the car's own wheel, computed the first
//! time any car of that seed reaches that band in the process, or ahead of time on a
//! real-time clock ([`crate::calibration_cache`]; as an ECU's misfire calibration maps are
//! rpm x load tables):
//! [`LEARN_CYCLES`] healthy cycles give the per-cylinder mean peak (Eq 6.8's reference
//! "tuned offline on a healthy engine") and the largest speed loss a healthy engine shows
//! there; the threshold is [`THRESHOLD_MARGIN`] times that loss. (A reference learned once on
//! the healthy idle at the start and rescaled with rpm was tried first: above about 1500 rpm
//! the per-cylinder bias is not proportional to speed, and a healthy engine then piles its
//! states on cylinders 1 and 4.)
//!
//! What counts as a misfire (`misfire::Detector`'s per-combustion-event classifier was tried
//! here and is not wired in, see `docs/conformance-vehicle.md`): a cycle whose
//! Eq 6.9 state cylinder `s` has a speed loss `r_s - mean(r_j, j != s)` (Eq 6.8 residuals,
//! as a fraction of nominal speed) of at least the point's threshold, and whose residual
//! exceeds the residual of the stroke fired just before it by at least [`DROP_FRACTION`] of
//! that loss (a fresh drop; not counted when that stroke was not evaluated, as for the first
//! cylinder in the first cycle after a band switch rebuilt the monitor), except that in the
//! cycle right after a counted misfire a cylinder firing *before* the one that misfired is
//! not counted. Both rules reject the
//! crank's recovery: the model's slow pole (about 0.19 s) keeps the crank slow for two to
//! three cycles at 1500 rpm, and in those cycles the first cylinder (1) is the slowest
//! relative to the others; without them cylinder 1 collected a third to all as many counts
//! as cylinder 3 in `misfire3` (P0300 and P0301 under the 90 % / 10 % rule), with them
//! about a tenth. At most one misfire is counted per cycle. Above about 1500 rpm the misfire signal on this
//! model is below the healthy noise, so the threshold is rarely crossed there: the counts
//! come mostly from idle and low-speed driving, as with a real monitor's reduced detection
//! at high speed and light load.
//!
//! The Markov counters exposed for the misfire screen ([`CrankSim::markov`]) record the
//! state of each counted misfire cycle; the thesis's chain over every cycle is
//! [`CrankSim::all_states`]. On this car every-cycle states are mostly noise at speed (the
//! car spends most cycles above 1500 rpm), and at idle the recovery rule above is needed
//! too, so its limiting probability for cylinder 3 does not stand out.

use std::collections::{HashMap, VecDeque};

use engine_sim::{CylinderFault, EngineConfig, FiringOrder, SimOutput, Simulator};
use misfire::{
    CycleObservation, MarkovCounters, Monitor, MonitorConfig, Reference, ResidualKind, ToothEvent,
    Wheel,
};

use crate::calibration_cache;
use crate::crank_speed::CrankSpeed;
use crate::scenario::{MISFIRE3_ONSET_S, Scenario};
use crate::vehicle::CYLINDERS;

/// Firing order of the simulated engine.
pub const FIRING_ORDER: [u8; CYLINDERS] = [1, 3, 4, 2];
/// Crank tone wheel.
pub const WHEEL: Wheel = Wheel::W36_1;
/// Cycle angle of cylinder 1's firing TDC, degrees (`EngineConfig::new`'s default).
pub const TDC_OFFSET_DEG: f64 = 90.0;
/// Largest RK4 step of the engine model, crank degrees (engine-sim's default is 0.25; the
/// model's fastest pole is below 0.1 per step at 2 degrees up to 2500 rpm, and the step
/// lands exactly on every TDC and pulse end, so 2 degrees costs a quarter of the time).
pub const MAX_STEP_DEG: f64 = 2.0;
/// Lowest rpm bin centre.
pub const RPM_BIN_BASE: f64 = 700.0;
/// Ratio between neighbouring rpm bin centres.
pub const RPM_BIN_RATIO: f64 = 1.08;
/// Highest rpm bin index.
pub const RPM_BINS: i32 = 24;
/// Engine-sim loads (fraction of Table 7.1 combustion power) for car loads below 30 %,
/// 30-50 % and above 50 %.
pub const LOAD_LEVELS: [f64; 3] = [0.7, 1.0, 1.3];
/// Cylinder 3's misfire probability once the `misfire3` fault is fully developed.
pub const MISFIRE3_PEAK: f64 = 0.20;
/// Seconds over which cylinder 3's misfire probability ramps up after the onset.
pub const MISFIRE3_RAMP_S: f64 = 30.0;
/// Quantisation step of the injected misfire probability.
pub const FAULT_STEP: f64 = 0.04;
/// Healthy cycles whose peaks are averaged into the relative reference.
pub const LEARN_CYCLES: u32 = 150;
/// The count threshold of an operating point is this times the largest speed loss of its
/// healthy calibration cycles.
pub const THRESHOLD_MARGIN: f64 = 1.3;
/// Lowest count threshold, fraction of nominal crank speed.
pub const MIN_THRESHOLD: f64 = 0.001;
/// A counted misfire must be a fresh drop: the state cylinder's residual exceeds the
/// residual of the stroke fired just before it (the previous cylinder in firing order, in
/// the previous cycle for the first) by at least this fraction of its speed loss. The
/// crank's recovery after a misfire lasts two to three cycles at 1500 rpm (the model's slow
/// pole, about 0.19 s); during it the first cylinder of each cycle is the slowest, but it is
/// faster than the stroke before it, so it is not counted.
pub const DROP_FRACTION: f64 = 0.5;
/// Tooth events kept for [`CrankSim::drain_events`] (about 230 engine cycles).
pub const RECENT_CAPACITY: usize = 16_384;
/// Largest ratio between the crank's mean speed and its band's centre speed (either way);
/// only reached below the lowest or above the highest bin.
pub const MAX_STRETCH: f64 = 1.25;

/// One operating point: rpm bin, load level, misfire-probability step of cylinder 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Point {
    pub(crate) rpm_bin: i32,
    pub(crate) load: u8,
    pub(crate) fault: u8,
}

impl Point {
    fn rpm(self) -> f64 {
        RPM_BIN_BASE * RPM_BIN_RATIO.powi(self.rpm_bin)
    }
    /// Nominal crank speed, millidegrees per second.
    fn nominal_mdeg_s(self) -> f64 {
        self.rpm() * 6.0 * 1000.0
    }
}

#[derive(Clone, Debug)]
struct Cached {
    sim: Simulator,
    /// The local time of the last tooth event this simulator emitted, ns.
    last_local_ns: u64,
}

/// Per-operating-point calibration from the healthy model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Calib {
    /// Mean healthy peak of each cylinder / nominal speed.
    ratios: [f64; CYLINDERS],
    /// Count threshold on the speed loss, fraction of nominal speed.
    threshold: f64,
}

fn fixed(ratios: [f64; CYLINDERS], nominal: f64) -> Reference<CYLINDERS> {
    Reference::Fixed(ratios.map(|x| (x * nominal).round().clamp(1.0, f64::from(u32::MAX)) as u32))
}

/// Firing position of cylinder index `i` (0-based).
fn position(i: usize) -> usize {
    FIRING_ORDER
        .iter()
        .position(|&c| usize::from(c) == i + 1)
        .unwrap_or(0)
}

/// The Eq 6.9 state cylinder (0-based) of a cycle and its speed loss: its Eq 6.8 residual
/// minus the mean residual of the other cylinders, as a fraction of `nominal` (mdeg/s).
fn loss_of(obs: &CycleObservation<CYLINDERS>, nominal: f64) -> Option<(usize, f64)> {
    let i = usize::from(obs.state?)
        .checked_sub(1)
        .filter(|&i| i < CYLINDERS)?;
    let others = (0..CYLINDERS)
        .filter(|&j| j != i)
        .map(|j| obs.residual[j] as f64)
        .sum::<f64>()
        / (CYLINDERS - 1) as f64;
    Some((i, (obs.residual[i] as f64 - others) / nominal))
}

/// The verdict on one cycle the monitor evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CycleVerdict {
    /// The misfiring cylinder (1-based) if the cycle counts as a misfire.
    pub misfire: Option<u8>,
}

impl CycleVerdict {
    /// The cycle as the per-combustion-event flags `misfire::RegulationMonitor::on_event`
    /// counts (windows of judged combustion events, `N / 2` per revolution):
    /// one `(cylinder, misfire)` per cylinder in firing order, the flagged cylinder's event
    /// a misfire, the others judged healthy.
    pub fn events(self) -> impl Iterator<Item = (u8, bool)> {
        FIRING_ORDER
            .into_iter()
            .map(move |c| (c, self.misfire == Some(c)))
    }
}

/// A snapshot of the crank monitor's results for a misfire screen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MisfireStatus {
    /// Chain of the counted misfire cycles' states ([`CrankSim::markov`]); its
    /// `limiting_q30` is the thesis's limiting probability per cylinder.
    pub markov: MarkovCounters<CYLINDERS>,
    /// The thesis's chain over every evaluated cycle ([`CrankSim::all_states`]).
    pub all_states: MarkovCounters<CYLINDERS>,
    /// Cycles counted as a misfire of each cylinder since engine start.
    pub counts: [u64; CYLINDERS],
    /// Combustions the engine model really misfired, per cylinder (ground truth).
    pub true_misfires: [u64; CYLINDERS],
    /// Cycles the monitor evaluated since engine start.
    pub evaluated_cycles: u64,
}

/// Engine model plus misfire monitor; see the module docs.
#[derive(Clone, Debug)]
pub struct CrankSim {
    scenario: Scenario,
    seed: u64,
    sims: HashMap<Point, Cached>,
    current: Option<Point>,
    /// The monitor's time base (band time, shifted): the last event time, ns.
    last_global_ns: u64,
    /// The crank's mean speed ([`CrankSim::mean_rpm`]).
    speed: Option<CrankSpeed>,
    /// The continuous time base of [`CrankSim::drain_events`]: the last event time, ns.
    export_ns: f64,
    owed_cycles: f64,
    monitor: Option<Monitor<CYLINDERS>>,
    calibrations: HashMap<(i32, u8), Calib>,
    last_misfire: Option<usize>,
    /// The previous evaluated cycle: its index and residuals.
    prev_cycle: Option<(u32, [i64; CYLINDERS])>,
    markov: MarkovCounters<CYLINDERS>,
    all_states: MarkovCounters<CYLINDERS>,
    flagged: [u64; CYLINDERS],
    truth: [u64; CYLINDERS],
    combustions: u64,
    evaluated: u64,
    simulators_built: u32,
    build_errors: u32,
    recent: VecDeque<ToothEvent>,
    dropped_events: u64,
    out: SimOutput,
}

/// Cylinder 3's injected misfire probability at engine run time `t` s.
pub fn misfire3_probability(scenario: Scenario, t: f64) -> f64 {
    if scenario == Scenario::Misfire3 && t > MISFIRE3_ONSET_S {
        MISFIRE3_PEAK * ((t - MISFIRE3_ONSET_S) / MISFIRE3_RAMP_S).min(1.0)
    } else {
        0.0
    }
}

/// The engine model of operating point `p` for the car of `seed` (its tone wheel).
fn engine_config(seed: u64, p: Point) -> Option<EngineConfig> {
    let order = FiringOrder::new(FIRING_ORDER.to_vec()).ok()?;
    let mut cfg = EngineConfig::new(order, WHEEL, p.rpm());
    cfg.load = LOAD_LEVELS[usize::from(p.load)];
    cfg.max_step_deg = MAX_STEP_DEG;
    cfg.tdc_offset_deg = TDC_OFFSET_DEG;
    cfg.seed = seed;
    cfg.set_fault(
        3,
        CylinderFault::misfiring((f64::from(p.fault) * FAULT_STEP).min(1.0)),
    );
    Some(cfg)
}

/// Calibration of operating point `p` (rpm bin and load; the same wheel) on the healthy
/// model at that point: the per-cylinder mean peak over [`LEARN_CYCLES`] cycles divided
/// by the nominal crank speed (Eq 6.8's reference "tuned offline on a healthy engine"),
/// then the largest speed loss those healthy cycles show with that reference.
pub(crate) fn calibrate(seed: u64, p: Point) -> Option<Calib> {
    let healthy = Point { fault: 0, ..p };
    let mut sim = Simulator::new(engine_config(seed, healthy)?).ok()?;
    let mut out = SimOutput::default();
    sim.run_cycles(u64::from(LEARN_CYCLES) + 3, &mut out);
    let mut m = Monitor::new(monitor_config(Reference::Uniform)).ok()?;
    let nominal = p.nominal_mdeg_s();
    let (mut sum, mut n) = ([0.0; CYLINDERS], 0u32);
    for e in &out.events {
        if let Some(obs) = m.handle(*e).cycle {
            if obs.peaks.iter().all(|&x| x > 0) {
                for (s, &x) in sum.iter_mut().zip(&obs.peaks) {
                    *s += f64::from(x) / nominal;
                }
                n += 1;
            }
        }
    }
    if n == 0 {
        return None;
    }
    let ratios = sum.map(|s| s / f64::from(n));
    let mut m = Monitor::new(monitor_config(fixed(ratios, nominal))).ok()?;
    let mut worst = 0.0f64;
    for e in &out.events {
        if let Some((_, loss)) = m
            .handle(*e)
            .cycle
            .as_ref()
            .and_then(|o| loss_of(o, nominal))
        {
            worst = worst.max(loss);
        }
    }
    Some(Calib {
        ratios,
        threshold: (THRESHOLD_MARGIN * worst).max(MIN_THRESHOLD),
    })
}

/// The simulated ECU's own monitor: the thesis's Eq 6.8 with the calibrated reference, on
/// windows half a stroke after TDC. The car's engine is engine-sim's thesis model, whose
/// crank-speed trough lags the TDC by about that much (its Eq 5.16 is a resonant second-order
/// response, not an energy balance), and the flag rules below are calibrated on it.
fn monitor_config(reference: Reference<CYLINDERS>) -> MonitorConfig<CYLINDERS> {
    let mut c = MonitorConfig::new(CYLINDERS as u8, WHEEL, (TDC_OFFSET_DEG * 1000.0) as u32)
        .with_firing_order(&FIRING_ORDER);
    c.residual = ResidualKind::ModelReference(reference);
    c.window_shift_mdeg = (misfire::config::CYCLE_MDEG / 2 / CYLINDERS as u32) as i32;
    c
}

impl CrankSim {
    /// A crank at rest; nothing is simulated until [`CrankSim::advance`].
    pub fn new(scenario: Scenario, seed: u64) -> Self {
        CrankSim {
            scenario,
            seed,
            sims: HashMap::new(),
            current: None,
            last_global_ns: 0,
            speed: None,
            export_ns: 0.0,
            owed_cycles: 0.0,
            monitor: None,
            calibrations: HashMap::new(),
            last_misfire: None,
            prev_cycle: None,
            markov: MarkovCounters::new(CYLINDERS as u8, true),
            all_states: MarkovCounters::new(CYLINDERS as u8, true),
            flagged: [0; CYLINDERS],
            truth: [0; CYLINDERS],
            combustions: 0,
            evaluated: 0,
            simulators_built: 0,
            build_errors: 0,
            recent: VecDeque::new(),
            dropped_events: 0,
            out: SimOutput::default(),
        }
    }

    fn point_for(&self, t: f64, rpm: f64, load_pct: f64) -> Point {
        let step = RPM_BIN_RATIO.ln();
        let ideal = |rpm: f64| ((rpm.max(1.0) / RPM_BIN_BASE).ln() / step).round() as i32;
        let rpm_bin = match self.current {
            // Hysteresis: stay in the bin until rpm is 0.6 bins away from its centre.
            Some(p) if ((rpm.max(1.0) / p.rpm()).ln() / step).abs() < 0.6 => p.rpm_bin,
            _ => ideal(rpm),
        }
        .clamp(0, RPM_BINS);
        let load = match load_pct {
            l if l < 30.0 => 0,
            l if l < 50.0 => 1,
            _ => 2,
        };
        let fault = (misfire3_probability(self.scenario, t) / FAULT_STEP).round() as u8;
        Point {
            rpm_bin,
            load,
            fault,
        }
    }

    fn build(&self, p: Point) -> Option<Cached> {
        let mut sim = Simulator::new(engine_config(self.seed, p)?).ok()?;
        // One cycle to reach the cycle boundary every later call ends on.
        let mut warm = SimOutput::default();
        sim.run_cycles(1, &mut warm);
        let last_local_ns = warm.events.last().map_or(0, |e| e.time_ns);
        Some(Cached { sim, last_local_ns })
    }

    fn new_monitor(&mut self, p: Point) {
        let key = (p.rpm_bin, p.load);
        if !self.calibrations.contains_key(&key) {
            if let Some(c) = calibration_cache::get_or_compute(self.seed, p) {
                self.calibrations.insert(key, c);
            }
        }
        let reference = match self.calibrations.get(&key) {
            Some(c) => fixed(c.ratios, p.nominal_mdeg_s()),
            None => Reference::Uniform,
        };
        self.monitor = Monitor::new(monitor_config(reference)).ok();
        self.all_states.break_chain();
        self.last_misfire = None;
        self.prev_cycle = None;
    }

    /// Make `p` the current operating point, building and calibrating it if new; false if
    /// its simulator cannot be built.
    fn enter(&mut self, p: Point) -> bool {
        if self.current == Some(p) {
            return true;
        }
        if !self.sims.contains_key(&p) {
            match self.build(p) {
                Some(c) => {
                    self.simulators_built += 1;
                    self.sims.insert(p, c);
                }
                None => {
                    self.build_errors += 1;
                    return false;
                }
            }
        }
        self.current = Some(p);
        self.new_monitor(p);
        true
    }

    /// Build and calibrate the operating point of (`t`, `rpm`, `load_pct`) now, without
    /// running the crank, so that the first [`CrankSim::advance`] there does not pay for it
    /// (a real-time ECU answering within P2 should not stall on it). Invalid values are
    /// ignored.
    pub fn prepare(&mut self, t: f64, rpm: f64, load_pct: f64) {
        if rpm.is_finite() && rpm > 0.0 && t.is_finite() {
            let p = self.point_for(t, rpm, load_pct);
            self.enter(p);
        }
    }

    /// Run the crank for `dt` s at the car's `rpm` and calculated `load_pct` at engine run
    /// time `t` s; returns the verdict on each cycle the monitor evaluated meanwhile.
    pub fn advance(&mut self, t: f64, dt: f64, rpm: f64, load_pct: f64) -> Vec<CycleVerdict> {
        let mut verdicts = Vec::new();
        if !(rpm.is_finite() && dt.is_finite()) || rpm <= 0.0 || dt <= 0.0 {
            return verdicts;
        }
        let top = RPM_BIN_BASE * RPM_BIN_RATIO.powi(RPM_BINS);
        let target = rpm.clamp(RPM_BIN_BASE / MAX_STRETCH, top * MAX_STRETCH);
        let mut speed = self.speed.unwrap_or(CrankSpeed::new(target));
        let mean0 = speed.mean();
        // Cycles owed: the mean speed's integral over this step, so that the continuous time
        // base stays on the engine run time.
        self.owed_cycles += speed.integral(target, dt) / 120.0;
        let n = self.owed_cycles.floor();
        if n < 1.0 {
            return verdicts;
        }
        self.owed_cycles -= n;
        let p = self.point_for(t, mean0, load_pct);
        if !self.enter(p) {
            return verdicts;
        }
        let Some(cached) = self.sims.get_mut(&p) else {
            return verdicts;
        };
        let offset = self.last_global_ns.saturating_sub(cached.last_local_ns);
        let mut prev_local = cached.last_local_ns;
        self.out.events.clear();
        self.out.combustions.clear();
        cached.sim.run_cycles(n as u64, &mut self.out);
        if let Some(e) = self.out.events.last() {
            cached.last_local_ns = e.time_ns;
        }
        let band = p.rpm();
        for c in &self.out.combustions {
            self.combustions += 1;
            if c.misfire {
                if let Some(x) = self.truth.get_mut(usize::from(c.cylinder).wrapping_sub(1)) {
                    *x += 1;
                }
            }
        }
        let events = core::mem::take(&mut self.out.events);
        for e in &events {
            let ev = ToothEvent {
                time_ns: e.time_ns.saturating_add(offset),
                channel: e.channel,
            };
            self.last_global_ns = self.last_global_ns.max(ev.time_ns);
            // The same edge on the continuous time base: the band's interval stretched from
            // its centre speed to the mean speed, which then follows the car's rpm.
            let local_dt = e.time_ns.saturating_sub(prev_local) as f64;
            prev_local = prev_local.max(e.time_ns);
            let mean = speed.mean().clamp(band / MAX_STRETCH, band * MAX_STRETCH);
            let export_dt = local_dt * band / mean;
            self.export_ns += export_dt;
            speed.step(target, export_dt * 1e-9);
            if self.recent.len() == RECENT_CAPACITY {
                self.recent.pop_front();
                self.dropped_events += 1;
            }
            self.recent.push_back(ToothEvent {
                time_ns: self.export_ns.round() as u64,
                channel: e.channel,
            });
            let obs = self.monitor.as_mut().and_then(|m| m.handle(ev).cycle);
            if let Some(obs) = obs {
                if let Some(v) = self.evaluate(&obs, p) {
                    verdicts.push(v);
                }
            }
        }
        self.out.events = events;
        self.speed = Some(speed);
        verdicts
    }

    fn evaluate(&mut self, obs: &CycleObservation<CYLINDERS>, p: Point) -> Option<CycleVerdict> {
        let (i, loss) = loss_of(obs, p.nominal_mdeg_s())?;
        self.evaluated += 1;
        self.all_states.record(i as u8);
        let threshold = self
            .calibrations
            .get(&(p.rpm_bin, p.load))
            .map_or(f64::INFINITY, |c| c.threshold);
        // The recovery from a misfire outlasts the cycle: in the next cycle the strokes that
        // fire before the misfired cylinder are still slow, so they are not counted.
        let recovering = self
            .last_misfire
            .is_some_and(|prev| position(i) < position(prev));
        let nominal = p.nominal_mdeg_s();
        let pos = position(i);
        let before = if pos > 0 {
            Some(obs.residual[usize::from(FIRING_ORDER[pos - 1]) - 1])
        } else {
            self.prev_cycle
                .filter(|(k, _)| k.wrapping_add(1) == obs.index)
                .map(|(_, r)| r[usize::from(FIRING_ORDER[CYLINDERS - 1]) - 1])
        };
        // No stroke before it in this monitor (the first cycle after a rebuild at a band
        // switch): whether the drop is fresh is unknown, so it is not counted.
        let drop = before.map(|b| (obs.residual[i] - b) as f64 / nominal);
        self.prev_cycle = Some((obs.index, obs.residual));
        let misfire =
            loss >= threshold && !recovering && drop.is_some_and(|d| d >= DROP_FRACTION * loss);
        self.last_misfire = misfire.then_some(i);
        if misfire {
            self.flagged[i] += 1;
            self.markov.record(i as u8);
        }
        Some(CycleVerdict {
            misfire: misfire.then_some(i as u8 + 1),
        })
    }

    /// The calibrated count threshold (fraction of nominal speed) at the current operating
    /// point, if calibrated.
    pub fn threshold(&self) -> Option<f64> {
        let p = self.current?;
        self.calibrations
            .get(&(p.rpm_bin, p.load))
            .map(|c| c.threshold)
    }

    /// The Markov counters (Eq 6.10 - 6.12, `F` seeded with ones, Eq 7.2) of the counted
    /// misfire cycles' states since start: the chain of which cylinder each detected misfire
    /// was in. Its limiting probability is what the misfire screen shows for the simulated
    /// car (see the module docs for why not every cycle).
    pub fn markov(&self) -> &MarkovCounters<CYLINDERS> {
        &self.markov
    }

    /// The thesis's chain over every evaluated cycle's state (Eq 6.9), the chain broken
    /// where the monitor was rebuilt. On this car it is dominated by healthy noise at speed.
    pub fn all_states(&self) -> &MarkovCounters<CYLINDERS> {
        &self.all_states
    }

    /// The monitor's results in one value.
    pub fn status(&self) -> MisfireStatus {
        MisfireStatus {
            markov: self.markov.clone(),
            all_states: self.all_states.clone(),
            counts: self.flagged,
            true_misfires: self.truth,
            evaluated_cycles: self.evaluated,
        }
    }

    /// Cycles counted as a misfire of each cylinder since start (not reset by service 04).
    pub fn flagged(&self) -> [u64; CYLINDERS] {
        self.flagged
    }

    /// Ground truth from the engine model: combustions that actually misfired, per cylinder.
    pub fn true_misfires(&self) -> [u64; CYLINDERS] {
        self.truth
    }

    /// Combustion events simulated since start.
    pub fn combustions(&self) -> u64 {
        self.combustions
    }

    /// Cycles the monitor evaluated (after learning) since start.
    pub fn evaluated_cycles(&self) -> u64 {
        self.evaluated
    }

    /// Operating points (rpm bin, load level) calibrated on the healthy model so far.
    pub fn calibrated_points(&self) -> usize {
        self.calibrations.len()
    }

    /// Engine simulators built so far (one per operating point visited).
    pub fn simulators_built(&self) -> u32 {
        self.simulators_built
    }

    /// Operating points whose simulator could not be built (none in practice).
    pub fn build_errors(&self) -> u32 {
        self.build_errors
    }

    /// The rpm the current band's simulator runs at (the bin's centre), if it has run.
    pub fn model_rpm(&self) -> Option<f64> {
        self.current.map(Point::rpm)
    }

    /// The crank's mean speed now, rpm, if it has run: the car's rpm through
    /// [`crate::crank_speed`]'s lag (the speed of [`CrankSim::drain_events`]'s crank).
    pub fn mean_rpm(&self) -> Option<f64> {
        self.speed.map(|s| s.mean())
    }

    /// Takes the buffered tooth events (crank, cam) in time order, oldest first, for a
    /// host-side monitor. Times are ns on the crank's own time base (monotonic, about the
    /// engine run time), continuous across operating-point switches (see the module docs).
    /// At most [`RECENT_CAPACITY`] are kept between calls.
    pub fn drain_events(&mut self) -> std::collections::vec_deque::Drain<'_, ToothEvent> {
        self.recent.drain(..)
    }

    /// Tooth events discarded because nobody drained them in time.
    pub fn dropped_events(&self) -> u64 {
        self.dropped_events
    }
}

#[cfg(test)]
mod tests;
