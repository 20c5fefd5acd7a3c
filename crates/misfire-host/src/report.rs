//! A whole event stream through the monitor, summarised for the CLI
//! (`obdkit misfire analyze FILE ... [--json] [--events]`): the Markov counters, the
//! transition matrix (Eq 6.15), the limiting probability (Eq 6.17), `p(n)` for n = 2 and 10
//! (Eq 6.16), eigenvalues, the data-based decision (section 6.2.7), the threshold decision
//! (section 6.2.5) and one row per combustion event. Every per-cylinder array is indexed by
//! cylinder number 1..N ascending.

use crate::analysis::{Complex, eigenvalues, limiting_distribution, n_step, transition_matrix};
use crate::io::event_csv::Metadata;
use misfire::config::{
    ConfigError, MAX_CYLINDERS, MonitorConfig, PeakKind, PhaseSource, Reference, ResidualKind,
};
use misfire::detector::{Detector, DetectorConfig};
use misfire::event::ToothEvent;
use misfire::profile::Profile;
use misfire::verdict::DecidedBy;
use misfire::wheel::Wheel;
use std::collections::BTreeMap;
use std::fmt;

mod events_file;
mod verdict_words;
pub use events_file::{
    write_event_row, write_events_csv, write_events_detail_csv, write_events_header,
};
pub use verdict_words::verdict_words;

/// Which residual the analysis uses (see [`ResidualKind`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum ResidualChoice {
    /// The trend-free state ([`ResidualKind::TrendFree`]): the default.
    TrendFree,
    /// Eq 6.7/6.8 with the uniform reference (the state is the lowest peak).
    ModelUniform,
    /// Eq 6.8 with the per-cylinder reference learned over the first `cycles` cycles.
    ModelLearned {
        /// Cycles to learn over.
        cycles: u16,
    },
    /// Eq 6.8 with a given reference, deg/s, by cylinder number.
    ModelFixed(Vec<f64>),
    /// Eq 6.18, consecutive differences in firing order.
    ConsecutiveDifference,
}

/// Settings of one analysis.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AnalyzeConfig {
    /// Cylinders (1..=12).
    pub cylinders: u8,
    /// Firing order (cylinder numbers).
    pub firing_order: Vec<u8>,
    /// The tone wheel.
    #[serde(serialize_with = "ser_wheel")]
    pub wheel: Wheel,
    /// Cycle angle of cylinder 1's firing TDC, degrees (0 <= x < 720).
    pub tdc_offset_deg: f64,
    /// Per-stroke observation.
    pub peak: PeakKind,
    /// Residual.
    pub residual: ResidualChoice,
    /// Phase source.
    pub phase: PhaseSource,
    /// Limiting-probability threshold; `None` = `1/N + 0.1`.
    pub threshold: Option<f64>,
    /// Decoder ratio tolerance, permille.
    pub tolerance_permille: u32,
    /// Stroke windows start this many degrees after each TDC (see
    /// [`MonitorConfig::window_shift_mdeg`]); 0 = the thesis's power stroke, default 40.
    pub window_shift_deg: f64,
}

fn ser_wheel<S: serde::Serializer>(w: &Wheel, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&w.to_string())
}

impl AnalyzeConfig {
    /// The defaults of [`MonitorConfig::new`] (the trend-free state; longest tooth period per
    /// stroke for the thesis's residuals, phase from cam or igniter, windows half a stroke after TDC) for an engine.
    pub fn new(cylinders: u8, firing_order: Vec<u8>, wheel: Wheel, tdc_offset_deg: f64) -> Self {
        AnalyzeConfig {
            cylinders,
            firing_order,
            wheel,
            tdc_offset_deg,
            peak: PeakKind::LongestPeriod,
            residual: ResidualChoice::TrendFree,
            phase: PhaseSource::Auto,
            threshold: None,
            tolerance_permille: misfire::decoder::DEFAULT_TOLERANCE_PERMILLE,
            window_shift_deg: f64::from(
                MonitorConfig::<MAX_CYLINDERS>::new(cylinders.max(1), wheel, 0).window_shift_mdeg,
            ) / 1000.0,
        }
    }

    /// The thesis's own method, literally (`obdkit misfire reproduce`): Eq 6.7 / 6.8 with the
    /// uniform reference, the longest tooth period of each stroke (section 6.2.7), and the
    /// windows half a stroke after TDC under which the thesis's simulated tables were
    /// reproduced on engine-sim.
    pub fn thesis(cylinders: u8, firing_order: Vec<u8>, wheel: Wheel, tdc_offset_deg: f64) -> Self {
        AnalyzeConfig {
            residual: ResidualChoice::ModelUniform,
            window_shift_deg: 360.0 / f64::from(cylinders.max(1)),
            ..Self::new(cylinders, firing_order, wheel, tdc_offset_deg)
        }
    }

    /// From a tooth-event file's metadata line; each setting the file lacks must be given by
    /// the caller (`Err(Missing(key))` names the first one missing). Flags override later by
    /// assigning the fields.
    pub fn from_metadata(meta: &Metadata) -> Result<Self, AnalyzeError> {
        let cylinders = meta.cylinders.ok_or(AnalyzeError::Missing("cylinders"))?;
        let firing_order = meta
            .firing_order
            .clone()
            .ok_or(AnalyzeError::Missing("firing_order"))?;
        let wheel = meta.wheel.ok_or(AnalyzeError::Missing("wheel"))?;
        let tdc = meta
            .tdc_offset_deg
            .ok_or(AnalyzeError::Missing("tdc_offset_deg"))?;
        Ok(Self::new(cylinders, firing_order, wheel, tdc))
    }

    /// Flags over metadata (metadata comment keys are defaults; flags override
    /// them): each `Some` argument wins over the file's key; a setting in neither gives
    /// `Err(Missing(key))`.
    pub fn resolve(
        meta: &Metadata,
        cylinders: Option<u8>,
        firing_order: Option<Vec<u8>>,
        wheel: Option<Wheel>,
        tdc_offset_deg: Option<f64>,
    ) -> Result<Self, AnalyzeError> {
        let merged = Metadata {
            cylinders: cylinders.or(meta.cylinders),
            firing_order: firing_order.or_else(|| meta.firing_order.clone()),
            wheel: wheel.or(meta.wheel),
            tdc_offset_deg: tdc_offset_deg.or(meta.tdc_offset_deg),
            other: Vec::new(),
        };
        Self::from_metadata(&merged)
    }

    /// The threshold in use.
    pub fn threshold(&self) -> f64 {
        self.threshold
            .unwrap_or(1.0 / f64::from(self.cylinders.max(1)) + 0.1)
    }

    fn monitor_config(&self) -> Result<MonitorConfig<MAX_CYLINDERS>, AnalyzeError> {
        let tdc = self.tdc_offset_deg;
        if !(0.0..720.0).contains(&tdc) {
            return Err(AnalyzeError::Config(ConfigError::TdcOffset));
        }
        if self.firing_order.len() != usize::from(self.cylinders) {
            return Err(AnalyzeError::Config(ConfigError::FiringOrder));
        }
        let mut c = MonitorConfig::<MAX_CYLINDERS>::new(
            self.cylinders,
            self.wheel,
            (tdc * 1000.0).round() as u32 % 720_000,
        )
        .with_firing_order(&self.firing_order);
        c.peak = self.peak;
        c.phase = self.phase;
        c.tolerance_permille = self.tolerance_permille;
        if !(self.window_shift_deg.is_finite() && self.window_shift_deg.abs() < 720.0) {
            return Err(AnalyzeError::Config(ConfigError::TdcOffset));
        }
        c.window_shift_mdeg = (self.window_shift_deg * 1000.0).round() as i32;
        c.residual = match &self.residual {
            ResidualChoice::TrendFree => ResidualKind::TrendFree,
            ResidualChoice::ModelUniform => ResidualKind::ModelReference(Reference::Uniform),
            ResidualChoice::ModelLearned { cycles } => {
                ResidualKind::ModelReference(Reference::Learn { cycles: *cycles })
            }
            ResidualChoice::ModelFixed(v) => {
                let mut r = [0u32; MAX_CYLINDERS];
                if v.len() != usize::from(self.cylinders) {
                    return Err(AnalyzeError::Config(ConfigError::Reference));
                }
                for (x, &d) in r.iter_mut().zip(v) {
                    if !(d.is_finite() && d > 0.0 && d < 4.0e6) {
                        return Err(AnalyzeError::Config(ConfigError::Reference));
                    }
                    *x = (d * 1000.0).round() as u32;
                }
                ResidualKind::ModelReference(Reference::Fixed(r))
            }
            ResidualChoice::ConsecutiveDifference => ResidualKind::ConsecutiveDifference,
        };
        c.validate().map_err(AnalyzeError::Config)?;
        Ok(c)
    }
}

/// Why an analysis produced no report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AnalyzeError {
    /// A setting is missing (neither in the file nor given).
    Missing(&'static str),
    /// A setting is out of range.
    Config(ConfigError),
    /// The crank reference was never found (wrong wheel, or not a crank signal).
    NoCrankSync,
    /// Crank synced but no cam edge or igniter pulse gave the 720-degree phase.
    NoPhase,
    /// Phased, but not one complete engine cycle was seen.
    NoCycles,
    /// The run ended before a profile was learned.
    TooShortToLearn {
        /// Complete cycles the run had.
        cycles: u32,
        /// Complete cycles learning needs.
        needed: u32,
    },
}

impl fmt::Display for AnalyzeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalyzeError::Missing(k) => {
                write!(f, "`{k}` is neither in the file's metadata nor given")
            }
            AnalyzeError::Config(e) => write!(f, "bad setting: {e}"),
            AnalyzeError::NoCrankSync => write!(
                f,
                "the crank reference was never found: wrong --wheel, or the crank rows are not one tooth each"
            ),
            AnalyzeError::NoPhase => write!(
                f,
                "no phase: the file has no cam edge and no igniter pulse, so strokes cannot be assigned to cylinders"
            ),
            AnalyzeError::NoCycles => write!(f, "no complete engine cycle in the file"),
            AnalyzeError::TooShortToLearn { cycles, needed } => write!(
                f,
                "too short to learn a profile: {cycles} complete cycles, {needed} needed"
            ),
        }
    }
}

impl std::error::Error for AnalyzeError {}

/// One combustion event (a row of the `--events` file).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EventRow {
    /// The cylinder's firing TDC, µs, in the input's time base.
    pub tdc_time_us: f64,
    /// Cylinder number.
    pub cylinder: u8,
    /// The cycle's residual for this cylinder, deg/s (positive = lost speed).
    pub metric: f64,
    /// Counted as a misfire: the per-event classifier flagged it, or its cylinder was in
    /// continuous misfire and it lost speed (the events behind [`Report::misfire_counts`]).
    pub misfire: bool,
    /// Part 2's per-event classifier ([`misfire::classify`]): its metric, ppm of kinetic energy
    /// (`None` when the event was not judged).
    pub event_metric_ppm: Option<i32>,
    /// The classifier's deviation from its robust reference, ppm.
    pub event_deviation_ppm: Option<i32>,
    /// The classifier judged this combustion a misfire.
    pub event_misfire: bool,
    /// The classifier did not judge it (learning, filling after a sync loss, rough road).
    pub event_suspended: bool,
}

/// One engine cycle that produced a state.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CycleRow {
    /// The state (cylinder number).
    pub state: u8,
    /// Peaks, deg/s, by cylinder number.
    pub peaks: Vec<f64>,
    /// Residual, deg/s, by cylinder number.
    pub residual: Vec<f64>,
    /// Segment speeds, deg/s, by cylinder number.
    pub segment_speeds: Vec<f64>,
}

/// The thesis's view of a run (chapters 6 and 7): the Markov chain of the cycles' states.
/// It names *some* cylinder in every cycle, so its shares measure a bias; it decides the
/// verdict only as [`misfire::verdict`] allows (a weak cylinder with significant evidence).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ThesisView {
    /// The residual that gave the states (`"trend-free"`, `"uniform"`, `"learned"`, `"fixed"`,
    /// `"difference"`).
    pub residual: String,
    /// Cycles per state.
    pub state_counts: Vec<u32>,
    /// F (ones-seeded), rows = from.
    pub transition_counts: Vec<Vec<u32>>,
    /// P (Eq 6.15).
    pub transition_matrix: Vec<Vec<f64>>,
    /// pi (Eq 6.17).
    pub limiting_probability: Vec<f64>,
    /// p(n) from the uniform start, keys "2" and "10" (Eq 6.16).
    pub p_n: BTreeMap<String, Vec<f64>>,
    /// Eigenvalues of P.
    pub eigenvalues: Vec<Complex>,
    /// Section 6.2.7: cylinder with the largest diagonal element of F (None on a tie).
    pub largest_diagonal: Option<u8>,
    /// Threshold of the thesis's decision (section 6.2.5) on the limiting probability.
    pub threshold: f64,
    /// The thesis's own decision: cylinders whose limiting probability exceeds the threshold
    /// (shown for comparison; the verdict is [`Report::suspect_cylinders`]).
    pub suspects: Vec<u8>,
    /// The cylinders the chain's significance test names ([`misfire::verdict::chain_names`]).
    pub significant: Vec<u8>,
    /// Each cylinder's mean trend-free loss, ppm of the mean speed (positive = it loses speed).
    pub mean_loss_ppm: Vec<i32>,
    /// The mean loss an uncorrected tooth-spacing error could explain (ppm), or null when a
    /// profile corrects the wheel.
    pub tooth_error_allowance_ppm: Option<u32>,
    /// The smallest mean loss the chain may call a weak cylinder, ppm
    /// ([`misfire::Detector::chain_loss_floor_ppm`]: the largest of the mean's noise, the
    /// profile's own error and, where the quantisation repeats, the timer's resolution).
    pub weak_cylinder_floor_ppm: u32,
    /// The run's speed lies outside the range the profile was learned over
    /// ([`misfire::Profile::covers_speed`]): the chain names no weak cylinder there.
    pub outside_profile: bool,
}

/// The result of [`analyze`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Report {
    /// Cylinders.
    pub cylinders: u8,
    /// The verdict: the cylinders named, ascending; empty when no misfire or weak cylinder
    /// was found ([`misfire::verdict::decide`] over every view below).
    pub suspect_cylinders: Vec<u8>,
    /// Which view decided (`"regulation"`, `"continuous_misfire"`, `"counts"`,
    /// `"early_warning"`, `"chain"`, `"nothing"`).
    pub decided_by: DecidedBy,
    /// A P0300 (multiple / random misfire) code is set.
    pub multiple_misfire: bool,
    /// The verdict in words.
    pub verdict: String,
    /// Cycles that produced a state (the Markov chain's length).
    pub cycles: u32,
    /// Complete cycles including reference-learning ones.
    pub complete_cycles: u32,
    /// Confirmed crank syncs lost.
    pub sync_losses: u32,
    /// Crank syncs confirmed (first and re-syncs).
    pub syncs: u32,
    /// Cam/igniter inputs that contradicted the phase.
    pub phase_errors: u32,
    /// Part 2: combustions the per-event classifier flagged as misfires, by cylinder number.
    pub misfire_counts: Vec<u32>,
    /// Part 2: combustions the classifier judged (not suspended), by cylinder number.
    pub judged_events: Vec<u32>,
    /// Part 2: `misfire_counts / judged_events` per cylinder (0 when none judged).
    pub misfire_rate: Vec<f64>,
    /// Part 2: the most specific pending or confirmed code at the end of the run (`"P0303"`,
    /// `"P0300"`), or null.
    pub dtc: Option<String>,
    /// Part 2: every pending or confirmed code.
    pub dtc_codes: Vec<String>,
    /// Part 2: the cylinder in continuous misfire at the end of the run, if any.
    pub continuous_misfire: Option<u8>,
    /// Part 2: cylinders whose early-warning CUSUM alarmed.
    pub early_warning: Vec<u8>,
    /// Part 2: where the classifier's profile came from (`"file"`, or `"spread learned in
    /// place, no tooth-error correction"`).
    pub profile: String,
    /// The thesis's chain.
    pub thesis: ThesisView,
    /// Model reference used (deg/s, by cylinder number), empty for the uniform reference.
    pub reference: Vec<f64>,
    /// One row per combustion event of a cycle that produced a state (for `--events`).
    #[serde(skip)]
    pub events: Vec<EventRow>,
    /// One row per cycle that produced a state.
    #[serde(skip)]
    pub cycle_rows: Vec<CycleRow>,
}

impl Report {
    /// The state of every cycle (cylinder numbers), for [`crate::analysis::convergence`] and
    /// [`crate::analysis::reliability`].
    pub fn states(&self) -> Vec<u8> {
        self.cycle_rows.iter().map(|r| r.state).collect()
    }

    /// Residual rows (deg/s, one per cycle) for [`crate::analysis::histogram`].
    pub fn residual_rows(&self) -> Vec<Vec<f64>> {
        self.cycle_rows.iter().map(|r| r.residual.clone()).collect()
    }

    /// This run as one labelled instance of the ROC study ([`crate::analysis::roc`]).
    pub fn labelled(&self, faulty: Vec<u8>) -> crate::analysis::roc::LabelledRun {
        crate::analysis::roc::LabelledRun {
            transition_counts: self.thesis.transition_counts.clone(),
            faulty,
        }
    }

    /// A few lines a mechanic can read: the verdict, how much data, and the thesis's chain
    /// for comparison.
    pub fn summary(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "{} engine cycles analysed ({} crank sync losses, {} phase errors).\n",
            self.cycles, self.sync_losses, self.phase_errors
        ));
        out.push_str(&self.verdict);
        out.push('\n');
        if self.cycles < 400 {
            out.push_str("Fewer than 400 cycles: the thesis needs 400-500 for a firm result; record longer.\n");
        }
        out
    }
}

fn residual_name(r: &ResidualChoice) -> &'static str {
    match r {
        ResidualChoice::TrendFree => "trend-free",
        ResidualChoice::ModelUniform => "uniform",
        ResidualChoice::ModelLearned { .. } => "learned",
        ResidualChoice::ModelFixed(_) => "fixed",
        ResidualChoice::ConsecutiveDifference => "difference",
    }
}

/// Runs `events` through the monitor and summarises the run (no profile: see
/// [`analyze_with_profile`]).
pub fn analyze<I: IntoIterator<Item = ToothEvent>>(
    events: I,
    cfg: &AnalyzeConfig,
) -> Result<Report, AnalyzeError> {
    analyze_with_profile(events, cfg, None)
}

/// The part-2 detector for an analysis: the thesis monitor plus the classifier, regulation
/// and CUSUM. Without a profile the classifier keeps identity corrections (the run may not be
/// healthy, so no corrections are learned from it) and learns only its metric spread over the
/// first 200 cycles.
pub fn detector_for(
    cfg: &AnalyzeConfig,
    profile: Option<&Profile<MAX_CYLINDERS>>,
) -> Result<Detector<MAX_CYLINDERS>, AnalyzeError> {
    let mc = cfg.monitor_config()?;
    let mut dc = DetectorConfig::new(mc);
    dc.learn_corrections = false;
    Detector::new(dc, profile.copied()).map_err(AnalyzeError::Config)
}

/// Learns a [`Profile`] on a healthy (or fuel-cut) run: corrections over `cycles` cycles, then
/// the metric spread over as many again (`obdkit misfire learn`).
pub fn learn_profile<I: IntoIterator<Item = ToothEvent>>(
    healthy: I,
    cfg: &AnalyzeConfig,
    cycles: u32,
) -> Result<Profile<MAX_CYLINDERS>, AnalyzeError> {
    let mc = cfg.monitor_config()?;
    let mut dc = DetectorConfig::new(mc);
    dc.learn_cycles = cycles.max(1);
    let mut d = Detector::new(dc, None).map_err(AnalyzeError::Config)?;
    let mut synced = false;
    for ev in healthy {
        let o = d.handle(ev);
        synced |= d.monitor().syncs() > 0;
        if let Some(p) = o.learned {
            return Ok(p);
        }
    }
    if !synced {
        return Err(AnalyzeError::NoCrankSync);
    }
    Err(AnalyzeError::TooShortToLearn {
        cycles: d.monitor().complete_cycles(),
        needed: 2 * cycles.max(1),
    })
}

/// [`analyze`] with the part-2 detector using `profile` (learned by [`learn_profile`], checked
/// by the caller to fit the engine): the thesis's peaks are corrected by it, and the
/// classifier, regulation windows and CUSUM run alongside. The report keeps every event and
/// cycle row ([`Report::events`], [`Report::cycle_rows`]); [`analyze_stream`] keeps none.
pub fn analyze_with_profile<I: IntoIterator<Item = ToothEvent>>(
    events: I,
    cfg: &AnalyzeConfig,
    profile: Option<&Profile<MAX_CYLINDERS>>,
) -> Result<Report, AnalyzeError> {
    let mut rows = Vec::new();
    let mut r = analyze_inner(events, cfg, profile, &mut |e| rows.push(*e), true)?;
    r.events = rows;
    Ok(r)
}

/// [`analyze_with_profile`] in bounded memory, for files of any length: each event row goes to
/// `on_event` as soon as it is counted (about two engine cycles after its combustion), and no
/// row is kept in the report.
pub fn analyze_stream<I: IntoIterator<Item = ToothEvent>>(
    events: I,
    cfg: &AnalyzeConfig,
    profile: Option<&Profile<MAX_CYLINDERS>>,
    on_event: &mut dyn FnMut(&EventRow),
) -> Result<Report, AnalyzeError> {
    analyze_inner(events, cfg, profile, on_event, false)
}

/// A cycle whose event rows wait for their combustions to be counted.
struct PendingCycle {
    residual: Vec<f64>,
    tdc_ns: Vec<u64>,
}

fn event_rows(
    c: &PendingCycle,
    verdicts: &BTreeMap<(u8, u64), misfire::classify::EventVerdict>,
    counted: &BTreeMap<(u8, u64), bool>,
) -> Vec<EventRow> {
    let mut ev: Vec<EventRow> = (0..c.tdc_ns.len())
        .map(|i| {
            let key = ((i + 1) as u8, c.tdc_ns[i]);
            let judged = verdicts.get(&key).filter(|v| !v.suspended);
            EventRow {
                tdc_time_us: c.tdc_ns[i] as f64 / 1000.0,
                cylinder: (i + 1) as u8,
                metric: c.residual[i],
                misfire: counted.get(&key).copied().unwrap_or(false),
                event_metric_ppm: judged.map(|v| v.metric_ppm),
                event_deviation_ppm: judged.map(|v| v.deviation_ppm),
                event_misfire: judged.is_some_and(|v| v.misfire),
                event_suspended: judged.is_none(),
            }
        })
        .collect();
    ev.sort_by(|a, b| a.tdc_time_us.total_cmp(&b.tdc_time_us));
    ev
}

fn analyze_inner<I: IntoIterator<Item = ToothEvent>>(
    events: I,
    cfg: &AnalyzeConfig,
    profile: Option<&Profile<MAX_CYLINDERS>>,
    on_event: &mut dyn FnMut(&EventRow),
    keep_cycles: bool,
) -> Result<Report, AnalyzeError> {
    let mut d = detector_for(cfg, profile)?;
    // Per-event results by (cylinder, TDC time), kept only until their cycle's rows are out.
    let mut verdicts: BTreeMap<(u8, u64), misfire::classify::EventVerdict> = BTreeMap::new();
    let mut counted: BTreeMap<(u8, u64), bool> = BTreeMap::new();
    let mut pending: std::collections::VecDeque<PendingCycle> = Default::default();
    let n = usize::from(cfg.cylinders);
    let mut ever_synced = false;
    let mut ever_phased = false;
    let mut rows: Vec<CycleRow> = Vec::new();
    let deg = |x: f64| x / 1000.0;
    // A cycle's rows go out once the cycle after next has ended: its events are counted by then
    // (the detector holds a judged event at most `MAX_HOLD_CYCLES` cycles).
    let flush = |pending: &mut std::collections::VecDeque<PendingCycle>,
                 verdicts: &mut BTreeMap<(u8, u64), misfire::classify::EventVerdict>,
                 counted: &mut BTreeMap<(u8, u64), bool>,
                 on_event: &mut dyn FnMut(&EventRow),
                 keep: usize| {
        while pending.len() > keep {
            let Some(c) = pending.pop_front() else { break };
            for r in event_rows(&c, verdicts, counted) {
                on_event(&r);
            }
            let last = c.tdc_ns.iter().copied().max().unwrap_or(0);
            verdicts.retain(|k, _| k.1 > last);
            counted.retain(|k, _| k.1 > last);
        }
    };
    for ev in events {
        let dout = d.handle(ev);
        if let Some(v) = dout.verdict {
            verdicts.insert((v.cylinder, v.tdc_time_ns), v);
        }
        if let (Some((cyl, misfire)), Some(t)) = (dout.committed, dout.committed_tdc_ns) {
            counted.insert((cyl, t), misfire);
        }
        let out = dout.monitor;
        let m = d.monitor();
        if let Some(misfire::monitor::SyncEvent::PhaseAcquired) = out.sync {
            ever_phased = true;
        }
        ever_synced |= m.syncs() > 0;
        if let Some(c) = out.cycle
            && let Some(state) = c.state
        {
            let residual: Vec<f64> = c.residual[..n].iter().map(|&x| deg(x as f64)).collect();
            if keep_cycles {
                rows.push(CycleRow {
                    state,
                    peaks: c.peaks[..n].iter().map(|&x| deg(f64::from(x))).collect(),
                    residual: residual.clone(),
                    segment_speeds: c.segment_speeds[..n]
                        .iter()
                        .map(|&x| deg(f64::from(x)))
                        .collect(),
                });
            }
            pending.push_back(PendingCycle {
                residual,
                tdc_ns: c.tdc_time_ns[..n].to_vec(),
            });
            flush(
                &mut pending,
                &mut verdicts,
                &mut counted,
                on_event,
                usize::from(misfire::detector::MAX_HOLD_CYCLES) + 1,
            );
        }
        // Results of strokes outside any cycle that produced a state (after a sync loss) are
        // not kept beyond a few cycles' worth.
        let cap = 8 * n.max(1) * (usize::from(misfire::detector::MAX_HOLD_CYCLES) + 2);
        while verdicts.len() > cap {
            verdicts.pop_first();
        }
        while counted.len() > cap {
            counted.pop_first();
        }
    }
    flush(&mut pending, &mut verdicts, &mut counted, on_event, 0);
    let m = d.monitor();
    if !ever_synced {
        return Err(AnalyzeError::NoCrankSync);
    }
    if !ever_phased {
        return Err(AnalyzeError::NoPhase);
    }
    if m.complete_cycles() == 0 {
        return Err(AnalyzeError::NoCycles);
    }
    let mk = m.markov();
    let f: Vec<Vec<u32>> = mk.transition_counts()[..n]
        .iter()
        .map(|r| r[..n].to_vec())
        .collect();
    let p = transition_matrix(&f);
    let pi = limiting_distribution(&p);
    let mut p_n = BTreeMap::new();
    for k in [2u64, 10] {
        p_n.insert(k.to_string(), n_step(&p, k));
    }
    let threshold = cfg.threshold();
    let thesis_suspects: Vec<u8> = (0..n)
        .filter(|&i| pi[i] > threshold)
        .map(|i| (i + 1) as u8)
        .collect();
    let evidence = d.evidence();
    let verdict = misfire::verdict::decide(&evidence);
    let suspect: Vec<u8> = verdict.suspect_cylinders().collect();
    let events: Vec<EventRow> = Vec::new();
    let reference = match cfg.residual {
        ResidualChoice::ModelUniform | ResidualChoice::ConsecutiveDifference => Vec::new(),
        _ => m.reference()[..n]
            .iter()
            .map(|&x| deg(f64::from(x)))
            .collect(),
    };
    let (judged, flagged) = d.counts();
    let codes: Vec<(misfire::regulation::MisfireCode, _)> = d
        .regulation()
        .codes()
        .filter(|(_, s)| s.pending || s.confirmed)
        .collect();
    let dtc = codes
        .iter()
        .map(|(c, _)| *c)
        .find(|c| matches!(c, misfire::regulation::MisfireCode::Cylinder(_)) && codes.len() == 1)
        .or_else(|| codes.first().map(|(c, _)| *c))
        .map(|c| c.as_str().to_string());
    let alarms = d.cusum().alarms();
    let misfire_rate: Vec<f64> = (0..n)
        .map(|i| f64::from(flagged[i]) / f64::from(judged[i].max(1)))
        .collect();
    let state_counts = mk.state_counts()[..n].to_vec();
    let counted = judged[..n].iter().any(|&j| j > 0);
    let words = verdict_words(
        &verdict,
        &misfire_rate,
        &state_counts,
        mk.cycles(),
        dtc.as_deref(),
        counted,
    );
    let chain = evidence.chain;
    Ok(Report {
        cylinders: cfg.cylinders,
        suspect_cylinders: suspect,
        decided_by: verdict.decided_by,
        multiple_misfire: verdict.multiple,
        verdict: words,
        cycles: mk.cycles(),
        complete_cycles: m.complete_cycles(),
        sync_losses: m.sync_losses(),
        syncs: m.syncs(),
        phase_errors: m.phase_errors(),
        misfire_counts: flagged[..n].to_vec(),
        judged_events: judged[..n].to_vec(),
        misfire_rate,
        dtc,
        dtc_codes: codes.iter().map(|(c, _)| c.as_str().to_string()).collect(),
        continuous_misfire: d.continuous_misfire(),
        early_warning: (0..n)
            .filter(|i| alarms & (1 << i) != 0)
            .map(|i| (i + 1) as u8)
            .collect(),
        profile: if profile.is_some() {
            "file".into()
        } else {
            "spread learned in place, no tooth-error correction".into()
        },
        thesis: ThesisView {
            residual: residual_name(&cfg.residual).to_string(),
            state_counts,
            transition_counts: f,
            eigenvalues: eigenvalues(&p),
            transition_matrix: p,
            limiting_probability: pi,
            p_n,
            largest_diagonal: mk.largest_diagonal().map(|i| i + 1),
            threshold,
            suspects: thesis_suspects,
            significant: (0..n)
                .filter(|&i| verdict.chain_suspects & (1 << i) != 0)
                .map(|i| (i + 1) as u8)
                .collect(),
            mean_loss_ppm: chain.mean_loss_ppm[..n].to_vec(),
            tooth_error_allowance_ppm: chain.allowance_ppm,
            weak_cylinder_floor_ppm: chain.min_loss_ppm,
            outside_profile: chain.outside_profile,
        },
        reference,
        events,
        cycle_rows: rows,
    })
}

/// Learns the model reference `w_hat` of Eq 6.8 ("tuned offline on a healthy engine",
/// section 6.2.3) as the per-cylinder mean peak over the first `cycles` complete cycles of a
/// healthy run; use it as [`ResidualChoice::ModelFixed`] for later runs of the same engine
/// (deg/s, by cylinder number). A fixed reference absorbs per-cylinder biases such as
/// tone-wheel tooth-spacing error, which the uniform reference (Eq 6.7) cannot.
pub fn learn_reference<I: IntoIterator<Item = ToothEvent>>(
    healthy: I,
    cfg: &AnalyzeConfig,
    cycles: u16,
) -> Result<Vec<f64>, AnalyzeError> {
    let mut c = cfg.clone();
    c.residual = ResidualChoice::ModelLearned { cycles };
    let r = analyze(healthy, &c)?;
    if r.complete_cycles < u32::from(cycles) {
        return Err(AnalyzeError::NoCycles);
    }
    Ok(r.reference)
}
