//! The verdict matrix: the whole `obdkit misfire learn` + `analyze --profile` path on engines
//! of three independent models, scored on the one verdict ([`misfire::verdict`]).
//!
//! Models: engine-sim's thesis dynamics (chapter 5's switched linear model), engine-sim's
//! torque balance (rigid crank, slider-crank inertia), and `crank-physics` (a two-mass
//! torsional crank with Wiebe heat release and a governor, written apart from engine-sim),
//! with its tone wheel on the crank nose (the torsional mode in the signal) or on the
//! flywheel. For each case a profile is learned on the healthy engine (same seed: the same
//! wheel and its tooth errors) over its first cycles -- for a speed swing or load steps on a
//! healthy log that already swings or steps, as a mechanic would record it on a drive, so
//! that `learn` can fill its speed and load bands -- then the case's faults run for
//! `learn + cycles` cycles and only the cycles after the learning stretch are analysed.
//!
//! A case passes when the verdict names exactly the faulty cylinders (none when healthy), the
//! exit code follows it (4 with a fault, 0 without), and, when healthy, every cylinder's chain
//! share lies within `1/N ± 0.06` (scaled by `sqrt(4/N)` for other cylinder counts,
//! [`share_tolerance`]).

use crank_physics::{FaultKind, Location, Operation, SimConfig, Torsion};
use engine_sim::{CylinderFault, EngineConfig, FiringOrder, Simulator};
use misfire::{Channel, DecidedBy, ToothEvent, Wheel};
use misfire_host::report::{AnalyzeConfig, Report, analyze_with_profile, learn_profile};

/// Which engine model writes the tooth events.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// engine-sim, the thesis's hybrid model (Eq 5.16).
    Thesis,
    /// engine-sim, the physical torque balance (rigid crank).
    TorqueBalance,
    /// crank-physics, two-mass torsional crank (first mode 300 Hz), wheel on the crank nose.
    CrankNose,
    /// crank-physics, the same crank, wheel on the flywheel.
    CrankFlywheel,
}

impl Model {
    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Model::Thesis => "thesis",
            Model::TorqueBalance => "torque-balance",
            Model::CrankNose => "torsional, nose wheel",
            Model::CrankFlywheel => "torsional, flywheel wheel",
        }
    }
}

/// One case of the matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// The engine model.
    pub model: Model,
    /// Cylinders (3, 4, 5, 6, 8), with their usual firing order.
    pub cylinders: u8,
    /// The tone wheel.
    pub wheel: Wheel,
    /// Speed at the start, rpm.
    pub rpm: f64,
    /// The other end of the speed swing (crank-physics only): when it differs from `rpm`, the
    /// analysed stretch swings between the two at [`RAMP_RPM_PER_S`], up and down.
    pub rpm_end: f64,
    /// Load steps during the analysed stretch (crank-physics only): the load alternates between
    /// `load` and this every 5 s.
    pub load_step: Option<f64>,
    /// Load, 0..1.
    pub load: f64,
    /// Tooth-spacing error, degrees (1 sigma).
    pub tooth_error_deg: f64,
    /// Combustion variation, per cent (1 sigma).
    pub ccv_pct: f64,
    /// Timer resolution, ns.
    pub timer_ns: u64,
    /// Cylinder 1's firing TDC, cycle degrees.
    pub tdc_offset_deg: f64,
    /// Faults: cylinder and misfire probability per combustion (1 = continuous).
    pub faults: Vec<(u8, f64)>,
    /// Analysed cycles.
    pub cycles: u32,
    /// Seed.
    pub seed: u64,
    /// The analysis's window shift, degrees after TDC (`None`: the analysis's default).
    pub window_shift_deg: Option<f64>,
}

/// Cycles the profile is learned over (the spread takes as many again): half of a healthy log
/// of about 1 600 cycles, as `obdkit misfire learn` does by default.
pub const LEARN_CYCLES: u32 = 800;
/// Acceleration and deceleration of the speed-swing cases, rpm/s.
pub const RAMP_RPM_PER_S: f64 = 1000.0;

impl Case {
    /// A healthy 4-cylinder 36-1 case at `rpm` on `model` with the matrix's defaults:
    /// load 0.5, 0.05 deg tooth error, 3 % combustion variation, 0.5 us timer, 2000 cycles.
    pub fn new(model: Model, rpm: f64) -> Case {
        Case {
            model,
            cylinders: 4,
            wheel: Wheel::W36_1,
            rpm,
            rpm_end: rpm,
            load: 0.5,
            tooth_error_deg: 0.05,
            ccv_pct: 3.0,
            timer_ns: 500,
            tdc_offset_deg: 90.0,
            load_step: None,
            faults: Vec::new(),
            cycles: 2000,
            seed: 1,
            window_shift_deg: None,
        }
    }

    /// The case's firing order.
    pub fn firing_order(&self) -> Vec<u8> {
        crank_physics::default_firing_order(self.cylinders)
    }

    /// The cylinders that misfire.
    pub fn expected(&self) -> Vec<u8> {
        let mut v: Vec<u8> = self.faults.iter().map(|f| f.0).collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// A one-line description.
    pub fn describe(&self) -> String {
        let mut speed = if (self.rpm_end - self.rpm).abs() > 1.0 {
            format!(
                "{:.0}<->{:.0} rpm at {RAMP_RPM_PER_S:.0} rpm/s",
                self.rpm, self.rpm_end
            )
        } else {
            format!("{:.0} rpm", self.rpm)
        };
        if let Some(l) = self.load_step {
            speed.push_str(&format!(", load steps to {l:.1}"));
        }
        let faults = if self.faults.is_empty() {
            "healthy".to_string()
        } else {
            self.faults
                .iter()
                .map(|(c, p)| format!("cyl {c} {:.0} %", p * 100.0))
                .collect::<Vec<_>>()
                .join(" + ")
        };
        format!(
            "{}; {} cyl {}; {speed} load {:.1}; tooth {:.2} deg, ccv {:.0} %, timer {} us, tdc {:.0}; {faults}",
            self.model.name(),
            self.cylinders,
            self.wheel,
            self.load,
            self.tooth_error_deg,
            self.ccv_pct,
            self.timer_ns as f64 / 1000.0,
            self.tdc_offset_deg
        )
    }
}

/// What the verdict said on one case.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The case.
    pub case: Case,
    /// The named cylinders.
    pub suspects: Vec<u8>,
    /// Which view decided.
    pub decided_by: DecidedBy,
    /// The code set, if any.
    pub dtc: Option<String>,
    /// `obdkit misfire analyze`'s exit code for this report.
    pub exit_code: i32,
    /// The chain's state shares.
    pub shares: Vec<f64>,
    /// Misfires counted per cylinder.
    pub misfires: Vec<u32>,
    /// Combustions judged per cylinder.
    pub judged: Vec<u32>,
    /// The chain's mean trend-free loss per cylinder, ppm.
    pub mean_loss_ppm: Vec<i32>,
    /// Whether the case met its goal (module docs).
    pub pass: bool,
    /// Whether the verdict and the exit code were right (the goal without the share bound).
    pub verdict_right: bool,
    /// Why not, when it did not.
    pub why: String,
}

/// Drops every event before the `cycle`-th cam edge (the learning stretch of the scored run).
fn after_cycle(events: &[ToothEvent], cycle: u32) -> Vec<ToothEvent> {
    let mut cams = 0u32;
    let mut start = events.len();
    for (i, e) in events.iter().enumerate() {
        if e.channel == Channel::Cam {
            cams += 1;
            if cams == cycle {
                start = i;
                break;
            }
        }
    }
    events[start..].to_vec()
}

fn engine_sim_config(c: &Case, faults: &[(u8, f64)]) -> Result<EngineConfig, String> {
    let order = c
        .firing_order()
        .iter()
        .map(u8::to_string)
        .collect::<Vec<_>>()
        .join("-");
    let fo = FiringOrder::parse(&order).map_err(|e| e.to_string())?;
    let mut cfg = match c.model {
        // The thesis's model has no load axis of its own (Table 7.1's power at every speed).
        Model::Thesis => EngineConfig::new(fo, c.wheel, c.rpm),
        _ => EngineConfig::torque_balance(fo, c.wheel, c.rpm, c.load),
    };
    cfg.sensor.spacing_error_sd_deg = c.tooth_error_deg;
    cfg.sensor.quantum_ns = c.timer_ns;
    cfg.noise.cycle_variation = c.ccv_pct / 100.0;
    cfg.tdc_offset_deg = c.tdc_offset_deg;
    cfg.seed = c.seed;
    for &(cyl, p) in faults {
        cfg.set_fault(
            cyl,
            CylinderFault {
                misfire_probability: p,
                ..CylinderFault::HEALTHY
            },
        );
    }
    Ok(cfg)
}

/// The time the speed swing or the load steps start in a healthy learning log, s: the log
/// swings (steps) over its whole learning stretch.
const LEARN_LOG_SWING_START_S: f64 = 1.0;

fn crank_config(c: &Case, faults: &[(u8, f64)], cycles: u32, learn_log: bool) -> SimConfig {
    let mut s = SimConfig::new(c.rpm, cycles);
    s.engine = crank_physics::EngineConfig::with_cylinders(c.cylinders);
    s.sensor.wheel = c.wheel;
    s.sensor.location = match c.model {
        Model::CrankFlywheel => Location::Flywheel,
        _ => Location::Nose,
    };
    s.crank.torsion = Torsion::DEFAULT;
    s.sensor.tooth_error_deg = c.tooth_error_deg;
    s.sensor.resolution_ns = c.timer_ns;
    s.sensor.tdc_offset_deg = c.tdc_offset_deg;
    s.ccv_sigma_pct = c.ccv_pct;
    s.seed = c.seed;
    let mut op = Operation::constant(c.rpm);
    op.load = c.load;
    // Steady over the learning stretch (twice, for the healthy log), then the case's speed
    // swing or load steps over the analysed cycles.
    let t_learn = if learn_log {
        LEARN_LOG_SWING_START_S
    } else {
        f64::from(2 * LEARN_CYCLES + 20) * 120.0 / c.rpm
    };
    let t_total = t_learn + f64::from(c.cycles) * 120.0 / c.rpm.min(c.rpm_end) + 10.0;
    if (c.rpm_end - c.rpm).abs() > 1.0 {
        let leg = (c.rpm_end - c.rpm).abs() / RAMP_RPM_PER_S;
        let mut t = t_learn;
        let mut pts = vec![(0.0, c.rpm), (t, c.rpm)];
        let mut up = true;
        while t < t_total {
            t += leg;
            pts.push((t, if up { c.rpm_end } else { c.rpm }));
            // Hold each end for a second.
            t += 1.0;
            pts.push((t, if up { c.rpm_end } else { c.rpm }));
            up = !up;
        }
        op.speed_points = pts;
    }
    if let Some(l) = c.load_step {
        let mut t = t_learn;
        let mut high = true;
        while t < t_total {
            op.load_steps.push((t, if high { l } else { c.load }));
            t += 5.0;
            high = !high;
        }
    }
    s.operation = op;
    for &(cyl, p) in faults {
        let kind = if p >= 1.0 {
            FaultKind::Continuous
        } else {
            FaultKind::Random(p)
        };
        s = s.with_fault(cyl, kind);
    }
    s
}

/// The tooth events of `cycles` cycles of the case with `faults`.
fn simulate(
    c: &Case,
    faults: &[(u8, f64)],
    cycles: u32,
    learn_log: bool,
) -> Result<Vec<ToothEvent>, String> {
    match c.model {
        Model::Thesis | Model::TorqueBalance => {
            let cfg = engine_sim_config(c, faults)?;
            let mut sim = Simulator::new(cfg).map_err(|e| e.to_string())?;
            let mut out = engine_sim::SimOutput::default();
            sim.run_cycles(u64::from(cycles), &mut out);
            Ok(out.events)
        }
        Model::CrankNose | Model::CrankFlywheel => {
            let run = crank_physics::simulate(&crank_config(c, faults, cycles, learn_log))
                .map_err(|e| format!("{e:?}"))?;
            Ok(run.events)
        }
    }
}

/// The analysis settings of a case (the defaults of `obdkit misfire analyze`).
pub fn analyze_config(c: &Case) -> AnalyzeConfig {
    let mut a = AnalyzeConfig::new(c.cylinders, c.firing_order(), c.wheel, c.tdc_offset_deg);
    if let Some(s) = c.window_shift_deg {
        a.window_shift_deg = s;
    }
    a
}

/// The profile `obdkit misfire learn` gives on the case's healthy log.
pub fn learn_case(c: &Case) -> Result<misfire::Profile<{ misfire::MAX_CYLINDERS }>, String> {
    let cfg = analyze_config(c);
    let healthy = simulate(c, &[], 2 * LEARN_CYCLES + 20, true)?;
    learn_profile(healthy, &cfg, LEARN_CYCLES).map_err(|e| e.to_string())
}

/// The tooth events `run_case` analyses: the case's faulty engine after its first
/// [`LEARN_CYCLES`] cycles.
pub fn analysed_events(c: &Case) -> Result<Vec<ToothEvent>, String> {
    let all = simulate(c, &c.faults, LEARN_CYCLES + c.cycles, false)?;
    Ok(after_cycle(&all, LEARN_CYCLES))
}

/// Runs one case: learn on the healthy engine, analyse the faulty one, score the verdict.
pub fn run_case(c: &Case) -> Result<Outcome, String> {
    let cfg = analyze_config(c);
    let profile = learn_case(c)?;
    let scored = analysed_events(c)?;
    let r = analyze_with_profile(scored, &cfg, Some(&profile)).map_err(|e| e.to_string())?;
    Ok(score(c, &r))
}

/// A profile learned on one healthy engine run, analysed at another operating point of the
/// same engine (same seed: the same wheel): the mechanic who learns at idle, then drives.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferCase {
    /// The healthy run the profile is learned on.
    pub learned_on: Case,
    /// The analysed run (its faults are scored).
    pub used_on: Case,
}

/// Runs a [`TransferCase`]: learn on `learned_on`, analyse `used_on`, score the verdict.
pub fn run_transfer_case(t: &TransferCase) -> Result<Outcome, String> {
    let profile = learn_case(&t.learned_on)?;
    let scored = analysed_events(&t.used_on)?;
    let r = analyze_with_profile(scored, &analyze_config(&t.used_on), Some(&profile))
        .map_err(|e| e.to_string())?;
    Ok(score(&t.used_on, &r))
}

/// The transfer grid: on every model, profiles learned at 800 rpm (load 0.3) and at 2000 rpm
/// (load 0.5) analysed at 800, 2000, 3000 and 4000 rpm (other than the learning speed),
/// healthy, cylinder 2 at 10 % and cylinder 3 dead; 1 500 analysed cycles each.
pub fn transfer_cases() -> Vec<TransferCase> {
    let at = |m: Model, rpm: f64| {
        let mut c = Case::new(m, rpm);
        if rpm < 1000.0 {
            c.load = 0.3;
        }
        c.cycles = 1500;
        c
    };
    let mut out = Vec::new();
    for m in [
        Model::Thesis,
        Model::TorqueBalance,
        Model::CrankNose,
        Model::CrankFlywheel,
    ] {
        for learn in [800.0, 2000.0] {
            for used in [800.0, 2000.0, 3000.0, 4000.0] {
                if used == learn {
                    continue;
                }
                for faults in [vec![], vec![(2, 0.1)], vec![(3, 1.0)]] {
                    let mut u = at(m, used);
                    u.faults = faults;
                    out.push(TransferCase {
                        learned_on: at(m, learn),
                        used_on: u,
                    });
                }
            }
        }
    }
    out
}

/// How far a healthy engine's chain share may stray from `1/N`: 0.06 on four cylinders, scaled
/// as a share's statistical spread (`sqrt(4/N)`) for other counts.
pub fn share_tolerance(cylinders: u8) -> f64 {
    0.06 * (4.0 / f64::from(cylinders.max(1))).sqrt()
}

/// Scores a report against the case's truth.
pub fn score(c: &Case, r: &Report) -> Outcome {
    let expected = c.expected();
    let exit_code = if r.suspect_cylinders.is_empty() && !r.multiple_misfire {
        0
    } else {
        4
    };
    let total: u32 = r.thesis.state_counts.iter().sum();
    let shares: Vec<f64> = r
        .thesis
        .state_counts
        .iter()
        .map(|&s| f64::from(s) / f64::from(total.max(1)))
        .collect();
    let n = f64::from(c.cylinders);
    let tol = share_tolerance(c.cylinders);
    let mut why = Vec::new();
    if r.suspect_cylinders != expected {
        why.push(format!(
            "named {:?} ({}), expected {:?}",
            r.suspect_cylinders,
            r.decided_by.as_str(),
            expected
        ));
    }
    if exit_code != if expected.is_empty() { 0 } else { 4 } {
        why.push(format!("exit {exit_code}"));
    }
    let verdict_right = why.is_empty();
    if expected.is_empty()
        && let Some(s) = shares.iter().find(|&&s| (s - 1.0 / n).abs() > tol)
    {
        why.push(format!("chain share {s:.3} outside 1/N +- {tol:.3}"));
    }
    Outcome {
        case: c.clone(),
        suspects: r.suspect_cylinders.clone(),
        decided_by: r.decided_by,
        dtc: r.dtc.clone(),
        exit_code,
        shares,
        misfires: r.misfire_counts.clone(),
        judged: r.judged_events.clone(),
        mean_loss_ppm: r.thesis.mean_loss_ppm.clone(),
        pass: why.is_empty(),
        verdict_right,
        why: why.join("; "),
    }
}

/// The outcomes as a markdown table.
pub fn table(rows: &[Outcome]) -> String {
    let mut s = String::from(
        "| case | verdict | decided by | code | chain shares | misfires / judged | result |\n|---|---|---|---|---|---|---|\n",
    );
    for o in rows {
        let shares = o
            .shares
            .iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(" ");
        let counts = o
            .misfires
            .iter()
            .zip(&o.judged)
            .map(|(m, j)| format!("{m}/{j}"))
            .collect::<Vec<_>>()
            .join(" ");
        s.push_str(&format!(
            "| {} | {:?} | {} | {} | {shares} | {counts} | {} |\n",
            o.case.describe(),
            o.suspects,
            o.decided_by.as_str(),
            o.dtc.as_deref().unwrap_or("-"),
            if o.pass {
                "pass".to_string()
            } else {
                format!("FAIL: {}", o.why)
            }
        ));
    }
    s
}

/// The usual firing orders' cylinder counts the matrix covers.
pub const CYLINDER_COUNTS: [u8; 5] = [3, 4, 5, 6, 8];

/// The fault patterns of the base grid on `n` cylinders: healthy, one dead cylinder, 50 % and
/// 10 % random misfire of one cylinder, one cylinder's 4 % (1 % of the engine's combustions
/// on a four), two cylinders at 10 % each, and the same two dead (a wasted-spark coil that
/// fires cylinders 1 and 4 of a four).
pub fn fault_patterns(n: u8) -> Vec<Vec<(u8, f64)>> {
    let last = n.max(2);
    vec![
        Vec::new(),
        vec![(3.min(n), 1.0)],
        vec![(2, 0.5)],
        vec![(2, 0.1)],
        vec![(3.min(n), 0.04)],
        vec![(1, 0.1), (last, 0.1)],
        vec![(1, 1.0), (last, 1.0)],
    ]
}

/// The matrix's cases. `full`: every model at 800, 2000, 4000 and 6500 rpm with every fault
/// pattern; then, on the torque-balance engine and the torsional crank (nose wheel), each
/// factor varied alone at 3000 rpm (3, 5, 6, 8 cylinders; 12+1 and 60-2 wheels; a 20 us
/// timer; tooth error 0 and 0.1 deg; combustion variation 0 and 5 %; TDC offsets 0 and 300;
/// loads 0.2 and 1.0), healthy and with a 10 % misfire; and on the torsional crank speed
/// swings of 1500 <-> 4500 rpm at 1000 rpm/s and load steps, healthy and misfiring.
/// Otherwise a quick subset of the same kinds (the test's).
pub fn cases(full: bool) -> Vec<Case> {
    let mut v = Vec::new();
    let models = [
        Model::Thesis,
        Model::TorqueBalance,
        Model::CrankNose,
        Model::CrankFlywheel,
    ];
    let speeds: &[f64] = if full {
        &[800.0, 2000.0, 4000.0, 6500.0]
    } else {
        &[3000.0]
    };
    for &m in &models {
        for &rpm in speeds {
            let mut h = Case::new(m, rpm);
            if rpm < 1000.0 {
                // Idle: light load (the torsional model's governor cannot hold half load at
                // 800 rpm with a dead cylinder).
                h.load = 0.3;
            }
            let patterns = fault_patterns(4);
            let patterns: Vec<_> = if full {
                patterns
            } else {
                vec![
                    patterns[0].clone(),
                    patterns[3].clone(),
                    patterns[6].clone(),
                ]
            };
            for f in patterns {
                v.push(Case {
                    faults: f,
                    ..h.clone()
                });
            }
        }
    }
    if !full {
        // The torsional crank's mode rings through the next window at high speed (the wheel
        // on the nose): a misfire must not also name the next cylinder in firing order.
        v.push(Case {
            faults: fault_patterns(4)[3].clone(),
            ..Case::new(Model::CrankNose, 6500.0)
        });
        // The thesis's model at 6500 rpm: a dead cylinder's loss drowns in the speed noise
        // event by event, and only the chain's mean loss names it.
        v.push(Case {
            faults: fault_patterns(4)[1].clone(),
            ..Case::new(Model::Thesis, 6500.0)
        });
        v.push(Case::new(Model::Thesis, 6500.0));
    }
    let varied: &[Model] = if full {
        &[Model::TorqueBalance, Model::CrankNose]
    } else {
        &[Model::CrankNose]
    };
    for &m in varied {
        let base = Case::new(m, 3000.0);
        let mut variants: Vec<Case> = Vec::new();
        let counts: &[u8] = if full { &[3, 5, 6, 8] } else { &[6] };
        for &n in counts {
            variants.push(Case {
                cylinders: n,
                ..base.clone()
            });
        }
        if full {
            for w in [Wheel::THESIS_12_PLUS_1, Wheel::W60_2] {
                variants.push(Case {
                    wheel: w,
                    ..base.clone()
                });
            }
            variants.push(Case {
                timer_ns: 20_000,
                ..base.clone()
            });
            for t in [0.0, 0.1] {
                variants.push(Case {
                    tooth_error_deg: t,
                    ..base.clone()
                });
            }
            for ccv in [0.0, 5.0] {
                variants.push(Case {
                    ccv_pct: ccv,
                    ..base.clone()
                });
            }
            for tdc in [0.0, 300.0] {
                variants.push(Case {
                    tdc_offset_deg: tdc,
                    ..base.clone()
                });
            }
            for load in [0.2, 1.0] {
                variants.push(Case {
                    load,
                    ..base.clone()
                });
            }
        }
        for c in variants {
            let misfiring = vec![(c.cylinders.min(5), 0.1)];
            v.push(c.clone());
            v.push(Case {
                faults: misfiring,
                ..c
            });
        }
    }
    let swings = [
        Case {
            rpm: 1500.0,
            rpm_end: 4500.0,
            ..Case::new(Model::CrankNose, 1500.0)
        },
        Case {
            load: 0.3,
            load_step: Some(0.8),
            ..Case::new(Model::CrankNose, 2500.0)
        },
    ];
    for c in swings {
        v.push(c.clone());
        v.push(Case {
            faults: vec![(2, 0.08)],
            ..c
        });
    }
    v
}
