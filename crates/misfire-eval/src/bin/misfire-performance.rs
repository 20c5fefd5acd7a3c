//! Writes `docs/misfire-performance.md`: issue 3's comparison run on the engine simulator.
//!
//! `cargo run --release -p misfire-eval --bin misfire-performance [-- --quick] [-- --out PATH]`

use std::fmt::Write as _;
use std::process::ExitCode;

use engine_sim::{CylinderFault, EngineConfig};
use misfire::cusum::{CusumConfig, average_run_length};
use misfire::regulation::{CodeSet, MisfireCode};
use misfire::{Profile, ToothEvent, Wheel};
use misfire_eval::compare::{self, METHODS, Templates, WINDOW_CYCLES, WindowScore};
use misfire_eval::run::{self, EcuInputs, Outcome};
use misfire_eval::scenarios::{Model, goal_engine_on, with_misfire};

const LEARN: u32 = 200;

/// How to read the tables (true of the method, whatever the seeds).
const NOTES: &str = "## 5. How to read this, and the limits\n\n\
- **Metric and noise floor.** The per-event metric is the relative kinetic-energy change \
  between consecutive stroke windows; each window's speed is a least-squares fit through all \
  of its tooth edges (not two interpolated boundary times), which takes the 0.5 us timer's \
  share of the noise down by about 2x; the threshold is 18 running median absolute \
  deviations and at least 8 sigma of the timer's predicted quantisation noise for the \
  window's duration. On the thesis model this moved the limit of per-event detection from \
  about 2000 rpm (90 %) to 3000 rpm (94 %) and the 1 % isolation from 2000 to 3000 rpm (part \
  B); above that its misfire signal (falling about as rpm^-4, column `misfire signal`) is inside the \
  noise. On the torque-balance engine the signal falls as 1 / w^2 (the energy deficit of a \
  misfire is the cylinder's work, whatever the speed) and stays 8 - 9 times the healthy \
  99.9th percentile up to 6000 rpm at light load.\n\
- **Engine calibration.** The stroke windows start 45 deg after each firing TDC on the \
  torque-balance engine (90 deg, the monitor's default, on the thesis model): the metric \
  weighs a combustion's work with a triangle centred on the window boundary, and with 90 deg \
  a third of a misfire's loss fell into the stroke before it (flagged with it: 86 false \
  events in 2390 at 4000 rpm, none at 45 deg). The simulator's idle governor (gain 0.5) acts \
  at idle only (at or below 1000 rpm), and its integration step is 1 deg instead of 0.25 \
  (edge times within 15 ns of the finer step over 200 cycles; 4x faster).\n\
- **Idle with frequent misfire.** At idle with the governor, a 20 % misfire of one cylinder \
  keeps the engine ringing (the governor answers each misfire for several strokes); the \
  running spread then grows above the misfire signal and most single events are missed \
  (section A1, 800 rpm; at load 0.5 almost everything is suspended); a 1 % misfire (4 % of \
  a cylinder) is still seen in full (A2). \
  At 800 rpm with load 0.7 or more and at 1000 rpm full load the torque-balance simulator's \
  engine stalls within a second at 3 % cycle variation (its speed falls under 300 rpm and \
  the crank decoder rightly loses sync), so those points are not in the tables.\n\
- **The thesis's views and AUC 0.000.** Checked: not a scoring bug. The named ROC counts a \
  window only when the method's top cylinder is the faulty one; the thesis's states of the \
  healthy engine are not uniform even after the profile's peak correction (at 800 rpm on \
  the thesis model about [157, 144, 107, 92] of 500), so 20 extra states of cylinder 3 in a \
  1000-revolution window never make it the top one (column `top cylinder`: it is cylinder 1 \
  or 2 in every window) and the named AUC is 0 by construction. `AUC (own score)` ranks the \
  windows by the faulty cylinder's own score instead: the thesis views carry little of a \
  1 % misfire (0.03 - 0.75 depending on the point, 0.5 = none; some are below 0.5 because \
  a misfire's recovery strokes add states to other cylinders), the classifier all of it. The thesis \
  views do isolate a continuous misfire within a few cycles (section 3).\n\
- **Continuous misfire.** The detector's continuous decision (`misfire::continuous`) comes \
  from its classifier's flags (8 of a cylinder's last 16 events) on the torque-balance engine \
  at every speed; its mean-loss and thesis-state views exist for misfires the single events \
  cannot resolve (the thesis model above 3000 rpm), where they fire or not as part B shows.\n\
- **Rough road.** The crank signal alone suspends almost everything on a rough road of this \
  severity (load torque per stroke with sd 50 % of the mean indicated torque moves every \
  stroke by a large part of a misfire's signal): a misfire cannot be told from a load dip \
  there, and suspending is what the regulations allow. An ECU that knows the road is rough \
  (ABS wheel speeds) calls `Detector::set_rough_road(true)`: then nothing is judged or \
  counted. Regulation windows count judged events only, so a window spans more than 1000 \
  crank revolutions when events are suspended. Judged events are held one engine cycle \
  before they are counted, so a suspension also withdraws the events just before it; \
  `flagged` columns are the classifier's immediate flags, `counted` what the windows saw.\n\
- **Window counts.** Healthy windows: 100 at idle (one engine) and 10 at each other point of \
  the torque-balance engine (20 on the thesis model); \
  the first and last window of each run are partial or the detector's first 1000 \
  revolutions, which is why 99 or 9 complete windows are judged.\n\
- The CUSUM's run lengths are exact for independent flags at the given rate; the measured \
  false-flag rates are in sections 1 and 2.\n\n";

struct Ctx {
    quick: bool,
    model: Model,
    doc: String,
}

fn learned(cfg: &EngineConfig) -> Result<Profile<4>, String> {
    run::learn(cfg, LEARN)
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

fn pct_digits(x: f64, digits: usize) -> String {
    format!("{:.*} %", digits, 100.0 * x)
}

type Step = fn(&mut Ctx) -> Result<(), String>;

fn speeds_label(rpm: f64, load: f64) -> String {
    format!("{rpm:.0} rpm, load {load:.1}")
}

fn wheel_name(w: Wheel) -> &'static str {
    if w == Wheel::W60_2 { "60-2" } else { "36-1" }
}

/// Per-event detection over speed and load.
fn per_event(ctx: &mut Ctx) -> Result<(), String> {
    let points: Vec<(f64, f64, Wheel)> = match ctx.model {
        Model::Thesis => vec![
            (800.0, 1.0, Wheel::W36_1),
            (800.0, 0.3, Wheel::W36_1),
            (1200.0, 1.0, Wheel::W36_1),
            (1600.0, 1.0, Wheel::W36_1),
            (2000.0, 1.0, Wheel::W36_1),
            (2500.0, 1.0, Wheel::W36_1),
            (3000.0, 1.0, Wheel::W36_1),
            (4000.0, 1.0, Wheel::W36_1),
            (6000.0, 0.2, Wheel::W36_1),
        ],
        Model::TorqueBalance => vec![
            (800.0, 0.2, Wheel::W36_1),
            (800.0, 0.5, Wheel::W36_1),
            (1500.0, 1.0, Wheel::W36_1),
            (2000.0, 1.0, Wheel::W36_1),
            (2000.0, 0.2, Wheel::W36_1),
            (3000.0, 1.0, Wheel::W36_1),
            (4000.0, 1.0, Wheel::W36_1),
            (4000.0, 0.2, Wheel::W36_1),
            (6000.0, 1.0, Wheel::W36_1),
            (6000.0, 0.2, Wheel::W36_1),
            (4000.0, 0.2, Wheel::W60_2),
            (6000.0, 0.2, Wheel::W60_2),
        ],
    };
    let cycles = if ctx.quick { 200 } else { 600 };
    let model = ctx.model;
    let rows = misfire_eval::par::map(&points, |&(rpm, load, wheel)| {
        let base = goal_engine_on(model, wheel, rpm, load, 21);
        let p = learned(&base)?;
        let o = run::score(&with_misfire(base, 3, 0.2), p, LEARN, cycles)?;
        let (judged, pos, tp, fp) = o.confusion();
        let neg = judged - pos;
        let mut mis: Vec<i32> = o
            .events
            .iter()
            .filter(|e| e.truth && !e.suspended)
            .map(|e| e.deviation_ppm)
            .collect();
        mis.sort_unstable();
        let mut ok: Vec<u32> = o
            .events
            .iter()
            .filter(|e| !e.truth && !e.suspended)
            .map(|e| e.deviation_ppm.unsigned_abs())
            .collect();
        ok.sort_unstable();
        let med = mis.get(mis.len() / 2).copied().unwrap_or(0);
        let q999 = ok
            .get(((ok.len() as f64 - 1.0) * 0.999) as usize)
            .copied()
            .unwrap_or(0);
        let thr = o.events.last().map_or(0, |e| e.threshold_ppm);
        Ok(format!(
            "| {} | {} | {} ({tp}/{pos}) | {} ({fp}/{neg}) | {} | {med} | {q999} | {thr} |",
            speeds_label(rpm, load),
            wheel_name(wheel),
            pct(tp as f64 / pos.max(1) as f64),
            pct_digits(fp as f64 / neg.max(1) as f64, 2),
            pct(o.suspended_share()),
        ))
    })?;
    let d = &mut ctx.doc;
    writeln!(d, "### 1. Per-event detection over speed and load\n").ok();
    writeln!(
        d,
        "Cylinder 3 misfires 20 % of its combustions (random); {cycles} scored cycles per point; \
         detection = flagged misfires / true misfires among judged events; false events = \
         flagged healthy events / judged healthy events; the misfire signal is the median \
         deviation of true misfires, the noise the 99.9th percentile of |deviation| of healthy \
         events.\n"
    )
    .ok();
    writeln!(
        d,
        "| operating point | wheel | detection | false events | suspended | misfire signal (ppm) | healthy noise (ppm) | threshold (ppm) |"
    )
    .ok();
    writeln!(d, "|---|---|---|---|---|---|---|---|").ok();
    for r in rows {
        writeln!(d, "{r}").ok();
    }
    writeln!(d).ok();
    Ok(())
}

fn windows_of(o: &Outcome) -> Vec<(CodeSet, bool)> {
    o.emission_windows.clone()
}

/// Window-level study: isolation of a 1 % misfire, false alarms, ROC of the four methods.
fn windows(ctx: &mut Ctx) -> Result<(), String> {
    let speeds: &[(f64, f64, Wheel)] = match ctx.model {
        Model::Thesis => &[
            (800.0, 1.0, Wheel::W36_1),
            (2000.0, 1.0, Wheel::W36_1),
            (3000.0, 1.0, Wheel::W36_1),
            (4000.0, 1.0, Wheel::W36_1),
        ],
        Model::TorqueBalance => &[
            (800.0, 0.2, Wheel::W36_1),
            (2000.0, 1.0, Wheel::W36_1),
            (3000.0, 1.0, Wheel::W36_1),
            (4000.0, 1.0, Wheel::W36_1),
            (4000.0, 0.2, Wheel::W36_1),
            (4000.0, 1.0, Wheel::W60_2),
        ],
    };
    let (pos_w, neg_w_idle, neg_w) = match (ctx.quick, ctx.model) {
        (true, _) => (4, 10, 4),
        (false, Model::Thesis) => (20, 100, 20),
        (false, Model::TorqueBalance) => (20, 100, 10),
    };
    let model = ctx.model;
    let results = misfire_eval::par::map(speeds, |&(rpm, load, wheel)| {
        let mut roc_rows = Vec::new();
        let base = goal_engine_on(model, wheel, rpm, load, 31);
        let p = learned(&base)?;
        // Templates for the baseline: healthy and continuous misfire of each cylinder.
        let train_engine = goal_engine_on(model, wheel, rpm, load, 131);
        let mut train = vec![run::score(&train_engine, p, LEARN, 100)?];
        for c in 1..=4u8 {
            train.push(run::score(
                &with_misfire(train_engine.clone(), c, 1.0),
                p,
                LEARN,
                100,
            )?);
        }
        let t = Templates::train(&train, 4);
        let nw = if rpm == 800.0 { neg_w_idle } else { neg_w };
        // The healthy and the misfiring run of the point side by side.
        let faulty_cfg = with_misfire(base.clone(), 3, 0.04);
        let (healthy, faulty) = std::thread::scope(|sc| {
            let h = sc.spawn(|| run::score(&base, p, LEARN, (nw * WINDOW_CYCLES) as u64 + 2));
            let f = run::score(&faulty_cfg, p, LEARN, (pos_w * WINDOW_CYCLES) as u64 + 2);
            let h = h
                .join()
                .unwrap_or_else(|_| Err("the healthy run panicked".into()));
            (h, f)
        });
        let (healthy, faulty) = (healthy?, faulty?);
        let hw = windows_of(&healthy);
        let fw = windows_of(&faulty);
        let false_alarms = hw.iter().filter(|(_, ex)| *ex).count();
        let isolated = fw
            .iter()
            .filter(|(s, ex)| *ex && s.primary() == Some(MisfireCode::Cylinder(3)))
            .count();
        let (j, pos, tp, fp) = faulty.confusion();
        let (hj, _, _, hfp) = healthy.confusion();
        let row = format!(
            "| {} | {} | {} ({isolated}/{}) | {false_alarms}/{} | {} | {} | {} ({hfp}/{hj}) |",
            speeds_label(rpm, load),
            wheel_name(wheel),
            pct(isolated as f64 / fw.len().max(1) as f64),
            fw.len(),
            hw.len(),
            pct(tp as f64 / pos.max(1) as f64),
            pct_digits(fp as f64 / (j - pos).max(1) as f64, 3),
            pct_digits(hfp as f64 / hj.max(1) as f64, 3),
        );
        if wheel != run::GOAL_WHEEL {
            return Ok((row, roc_rows));
        }
        let neg: Vec<[WindowScore; 4]> = compare::window_scores(&healthy, &t, 4);
        let posw: Vec<[WindowScore; 4]> = compare::window_scores(&faulty, &t, 4);
        for (m, name) in METHODS.iter().enumerate() {
            let ns: Vec<WindowScore> = neg.iter().map(|w| w[m]).collect();
            let ps: Vec<WindowScore> = posw.iter().map(|w| w[m]).collect();
            let r = compare::roc(&ns, &ps, 3);
            let own = compare::roc_own(&ns, &ps, 3);
            let named = ps.iter().filter(|s| s.cylinder == 3).count();
            let top: Vec<u8> = ps.iter().map(|s| s.cylinder).collect();
            let mut hist = [0usize; 4];
            for c in top {
                hist[usize::from(c) - 1] += 1;
            }
            roc_rows.push(format!(
                "| {} | {name} | {:.3} | {} | {} | {hist:?} | {:.3} | {} |",
                speeds_label(rpm, load),
                compare::auc(&r),
                pct(compare::tpr_at_zero_fpr(&r)),
                pct(named as f64 / ps.len().max(1) as f64),
                compare::auc(&own),
                roc_points(&r),
            ));
        }
        Ok((row, roc_rows))
    })?;
    let rows: Vec<String> = results.iter().map(|r| r.0.clone()).collect();
    let roc_rows: Vec<String> = results.into_iter().flat_map(|r| r.1).collect();
    let d = &mut ctx.doc;
    writeln!(
        d,
        "### 2. One cylinder misfiring 1 % of the engine's combustions\n"
    )
    .ok();
    writeln!(
        d,
        "Cylinder 3 misfires 4 % of its combustions (1 % of all, about 20 per 1000 \
         revolutions), {pos_w} consecutive 1000-revolution windows per operating point; \
         healthy: {neg_w_idle} windows at 800 rpm, {neg_w} at the other points (same engine, \
         same learned profile). Isolated = the window exceeds the emissions rate (0.5 %) and \
         the 90 % / 10 % rule names P0303 alone. The first window of each run is the \
         detector's first 1000 revolutions.\n"
    )
    .ok();
    writeln!(
        d,
        "| operating point | wheel | isolated in one window | healthy windows with an exceedance | per-event detection | false events (misfiring run) | false events (healthy run) |"
    )
    .ok();
    writeln!(d, "|---|---|---|---|---|---|---|").ok();
    for r in rows {
        writeln!(d, "{r}").ok();
    }
    writeln!(
        d,
        "\n#### ROC over windows, the four methods on the same data (36-1)\n"
    )
    .ok();
    writeln!(
        d,
        "Negatives: the healthy windows; positives: the misfiring windows. `AUC (named)` counts \
         a positive as detected only when the method's top cylinder is 3; `top cylinder` is \
         how often each cylinder was the method's top one in the misfiring windows; \
         `AUC (own score)` ranks the windows by the method's score of cylinder 3 alone (its \
         limiting probability pi_3, its share of F's diagonal, its template share, its \
         flags), whether or not another cylinder tops it. Points: (FPR, TPR) of the named \
         ROC at a few thresholds.\n"
    )
    .ok();
    writeln!(
        d,
        "| operating point | method | AUC (named) | TPR at FPR 0 | named | top cylinder [1, 2, 3, 4] | AUC (own score) | ROC points |"
    )
    .ok();
    writeln!(d, "|---|---|---|---|---|---|---|---|").ok();
    for r in roc_rows {
        writeln!(d, "{r}").ok();
    }
    writeln!(d).ok();
    Ok(())
}

fn roc_points(r: &[compare::RocPoint]) -> String {
    let step = (r.len() / 5).max(1);
    r.iter()
        .step_by(step)
        .map(|p| format!("({:.2}, {:.2})", p.fpr, p.tpr))
        .collect::<Vec<_>>()
        .join(" ")
}

/// First cycle at which a method names the faulty cylinder on the cumulative states.
fn thesis_delay(states: &[u8], faulty: u8, threshold: f64) -> (Option<usize>, Option<usize>) {
    let mut lim = None;
    let mut diag = None;
    for k in 2..=states.len() {
        let s = &states[..k];
        if lim.is_none() {
            let w = compare::limiting(s, 4);
            if w.cylinder == faulty && w.score > threshold {
                lim = Some(k);
            }
        }
        if diag.is_none() {
            let f = compare::counts_of(s, 4);
            let i = usize::from(faulty) - 1;
            if (0..4).all(|j| j == i || f[i][i] > f[j][j]) {
                diag = Some(k);
            }
        }
    }
    (lim, diag)
}

fn opt(x: Option<impl std::fmt::Display>) -> String {
    x.map_or("never".into(), |v| v.to_string())
}

/// Detection delays and the CUSUM's run lengths.
fn delays(ctx: &mut Ctx) -> Result<(), String> {
    let idle = match ctx.model {
        Model::Thesis => (800.0, 1.0),
        Model::TorqueBalance => (800.0, 0.2),
    };
    let points: &[(f64, f64)] = &[
        idle,
        (2000.0, 1.0),
        (3000.0, 1.0),
        (4000.0, 1.0),
        (4000.0, 0.2),
        (6000.0, 1.0),
        (6000.0, 0.2),
    ];
    let model = ctx.model;
    let rows = misfire_eval::par::map(points, |&(rpm, load)| {
        let base = goal_engine_on(model, run::GOAL_WHEEL, rpm, load, 41);
        let p = learned(&base)?;
        let o = run::score(&with_misfire(base.clone(), 2, 1.0), p, LEARN, 60)?;
        let first_flag = o
            .events
            .iter()
            .find(|e| e.cylinder == 2 && e.flagged)
            .map(|e| e.cycle + 1);
        let (lim, diag) = thesis_delay(&o.states, 2, 0.35);
        let others = (0..4)
            .filter(|&c| c != 1 && o.continuous_cycle[c].is_some())
            .count();
        let r = run::score(&with_misfire(base, 2, 0.04), p, LEARN, 1000)?;
        Ok(format!(
            "| {} | {} | {} | {}{} | {} | {} | {} | {} |",
            speeds_label(rpm, load),
            opt(first_flag),
            opt(o.cusum_alarm_cycle[1].map(|c| c + 1)),
            opt(o.continuous_cycle[1].map(|c| c + 1)),
            if others > 0 {
                format!(" ({others} other cylinders too)")
            } else {
                String::new()
            },
            opt(lim),
            opt(diag),
            opt(r.cusum_alarm_cycle[1].map(|c| c + 1)),
            opt(r.continuous_cycle.iter().flatten().min().map(|c| c + 1)),
        ))
    })?;
    let cfg = CusumConfig::default();
    let d = &mut ctx.doc;
    writeln!(
        d,
        "### 3. Detection delay (engine cycles from the fault's start)\n"
    )
    .ok();
    writeln!(
        d,
        "Continuous misfire of cylinder 2 from the first scored cycle; `continuous` = the \
         detector's continuous-misfire decision (`misfire::continuous`: classifier flags in \
         half of the cylinder's last 16 events, or the thesis's state on it in each of the last \
         16 cycles with its mean deviation below -threshold/8); thesis views on the cumulative \
         ones-seeded F (limiting probability of cylinder 2 above 1/N + 0.1; largest diagonal \
         uniquely cylinder 2); CUSUM = the per-cylinder CUSUM on the counted events; last two \
         columns: random 4 % misfire of cylinder 2 (1 % of the engine), 1000 cycles: the CUSUM \
         alarm, and the continuous decision (which must not fire).\n"
    )
    .ok();
    writeln!(
        d,
        "| operating point | first flag | CUSUM alarm | continuous | thesis pi > 0.35 | thesis largest diagonal | CUSUM, 4 % random | continuous, 4 % random |"
    )
    .ok();
    writeln!(d, "|---|---|---|---|---|---|---|---|").ok();
    for r in rows {
        writeln!(d, "{r}").ok();
    }
    if ctx.model == Model::Thesis {
        writeln!(
            d,
            "\n#### CUSUM run lengths (exact, from its integer Markov chain)\n\n\
             Weights `up = {}`, `down = {}`, `h = {}` (p0 = 0.001 against p1 = 0.04). Run \
             lengths in events of one cylinder = engine cycles.\n",
            cfg.up, cfg.down, cfg.h
        )
        .ok();
        writeln!(d, "| flag rate p | average run length (cycles) |").ok();
        writeln!(d, "|---|---|").ok();
        for p in [0.0001, 0.0005, 0.001, 0.002, 0.01, 0.04, 0.1, 0.2, 1.0] {
            writeln!(d, "| {p} | {:.4e} |", average_run_length(&cfg, p)).ok();
        }
    }
    writeln!(d).ok();
    Ok(())
}

/// Issue 3's hard cases.
fn hard_cases(ctx: &mut Ctx) -> Result<(), String> {
    let cycles = match (ctx.quick, ctx.model) {
        (true, _) => 1020,
        (false, Model::Thesis) => 2040,
        (false, Model::TorqueBalance) => 1520,
    };
    let speeds: &[(f64, f64)] = match ctx.model {
        Model::Thesis => &[(800.0, 1.0), (2000.0, 1.0)],
        Model::TorqueBalance => &[(800.0, 0.2), (2000.0, 1.0), (4000.0, 1.0), (6000.0, 0.2)],
    };
    let model = ctx.model;
    let engines: Vec<(f64, f64, EngineConfig)> = speeds
        .iter()
        .map(|&(rpm, load)| {
            (
                rpm,
                load,
                goal_engine_on(model, run::GOAL_WHEEL, rpm, load, 51),
            )
        })
        .collect();
    let profiles = misfire_eval::par::map(&engines, |(_, _, base)| learned(base))?;
    let mut jobs: Vec<(
        f64,
        f64,
        Profile<4>,
        &'static str,
        EngineConfig,
        EcuInputs,
        bool,
    )> = Vec::new();
    for ((rpm, load, base), &p) in engines.iter().zip(&profiles) {
        let (rpm, load) = (*rpm, *load);
        let mut random = base.clone();
        for c in 1..=4 {
            random = with_misfire(random, c, 0.02);
        }
        let paired = with_misfire(with_misfire(base.clone(), 1, 0.04), 4, 0.04);
        let mut weak = base.clone();
        weak.set_fault(
            4,
            CylinderFault {
                misfire_probability: 0.0,
                gain: 0.9,
            },
        );
        let mut rough = base.clone();
        rough.noise.rough_road = 0.5;
        let rough_misfire = with_misfire(rough.clone(), 3, 0.04);
        let none = EcuInputs::default();
        let ecu = EcuInputs { rough_road: true };
        let cases: [(&'static str, EngineConfig, EcuInputs, bool); 8] = [
            ("random misfire, 2 % in every cylinder", random, none, false),
            (
                "paired cylinders 1 and 4 (360 deg apart), 4 % each",
                paired,
                none,
                false,
            ),
            (
                "weak cylinder 4 (90 % power), no misfire",
                weak,
                none,
                false,
            ),
            (
                "rough road (random load torque, sd 50 % of the mean indicated torque), healthy, crank signal only",
                rough.clone(),
                none,
                false,
            ),
            (
                "rough road, 4 % misfire in cylinder 3, crank signal only",
                rough_misfire.clone(),
                none,
                false,
            ),
            (
                "rough road, healthy, reported by the ECU (`set_rough_road`)",
                rough,
                ecu,
                false,
            ),
            (
                "rough road, 4 % misfire in cylinder 3, reported by the ECU",
                rough_misfire,
                ecu,
                false,
            ),
            (
                "glitch (one spurious crank edge) with 4 % misfire in cylinder 3",
                with_misfire(base.clone(), 3, 0.04),
                none,
                true,
            ),
        ];
        for (name, cfg, e, glitch) in cases {
            jobs.push((rpm, load, p, name, cfg, e, glitch));
        }
    }
    let rows = misfire_eval::par::map(&jobs, |(rpm, load, p, name, cfg, ecu, glitch)| {
        let o = run::score_ecu(
            cfg,
            *p,
            LEARN,
            cycles,
            |sim| {
                if *glitch {
                    // Electrical glitch: a spurious crank edge three quarters into the run.
                    let k = sim.events.len() * 3 / 4;
                    let t = (sim.events[k].time_ns + sim.events[k + 1].time_ns) / 2;
                    sim.events.insert(k + 1, ToothEvent::crank(t));
                }
            },
            *ecu,
        )?;
        Ok(case_row(*rpm, *load, name, &o))
    })?;
    let d = &mut ctx.doc;
    writeln!(d, "### 4. Hard cases ({cycles} cycles each)\n").ok();
    writeln!(
        d,
        "`flagged` = the classifier's immediate flags of judged events; `counted` = the \
         misfires the regulation windows counted (after the detector's one-cycle hold, which a \
         rough-road suspension withdraws, and with a continuous-misfire decision counting that \
         cylinder's events that lost speed); false = healthy combustions flagged / counted as \
         misfires; codes = the 1000-revolution windows that exceeded the emissions rate.\n"
    )
    .ok();
    writeln!(
        d,
        "| operating point | case | true misfires per cylinder | flagged per cylinder | false flagged | counted misfires (true / false) | suspended | codes | sync losses |"
    )
    .ok();
    writeln!(d, "|---|---|---|---|---|---|---|---|---|").ok();
    for r in rows {
        writeln!(d, "{r}").ok();
    }
    writeln!(d).ok();
    Ok(())
}

fn case_row(rpm: f64, load: f64, name: &str, o: &Outcome) -> String {
    let mut truth = [0u32; 4];
    let mut flagged = [0u32; 4];
    let mut fp = 0;
    for e in o.events.iter().filter(|e| !e.suspended) {
        let c = usize::from(e.cylinder) - 1;
        truth[c] += u32::from(e.truth);
        flagged[c] += u32::from(e.flagged);
        fp += u32::from(e.flagged && !e.truth);
    }
    let (_, _, ctp, cfp) = o.counted_confusion();
    let codes: Vec<String> = o
        .emission_windows
        .iter()
        .filter(|(_, ex)| *ex)
        .map(|(s, _)| {
            let mut v = Vec::new();
            if s.multiple {
                v.push("P0300".to_string());
            }
            for c in 1..=4u8 {
                if s.contains(MisfireCode::Cylinder(c)) {
                    v.push(MisfireCode::Cylinder(c).as_str().to_string());
                }
            }
            v.join("+")
        })
        .collect();
    let windows = o.emission_windows.len();
    format!(
        "| {} | {name} | {truth:?} | {flagged:?} | {fp} | {ctp} / {cfp} | {} | {} | {} |",
        speeds_label(rpm, load),
        pct(o.suspended_share()),
        if codes.is_empty() {
            format!("none ({windows} windows)")
        } else {
            format!("{} of {windows} windows: {}", codes.len(), codes.join(", "))
        },
        o.sync_losses
    )
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let out = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1).cloned())
        .unwrap_or_else(|| "docs/misfire-performance.md".into());
    let mut ctx = Ctx {
        quick,
        model: Model::TorqueBalance,
        doc: String::new(),
    };
    let t0 = std::time::Instant::now();
    writeln!(
        ctx.doc,
        "# Misfire detection performance\n\n\
         Generated by `cargo run --release -p misfire-eval --bin misfire-performance{}` \
         (deterministic: fixed seeds). Engines: `engine-sim` on two dynamics: the physical \
         torque balance of a 2.0 l inline four (`Dynamics::TorqueBalance`, default \
         parameters: the goal tables) and the thesis's hybrid model (`Dynamics::Thesis`, with \
         the thesis's 10 % additive speed noise: for comparison). Both: 4 cylinders, firing \
         order 1-3-4-2, 36-1 wheel (60-2 rows where marked), 3 % cycle-to-cycle variation, \
         0.05 deg tooth-spacing error (sd), 0.5 us timer. Each engine's profile is learned on \
         the first {LEARN} + {LEARN} cycles of a healthy run with the same seed (same tone \
         wheel); scoring starts after them. Detector: `misfire::Detector` with its defaults \
         (segment speeds fitted through every tooth edge, classifier threshold 18 running \
         median absolute deviations and at least 8 sigma of the timer's quantisation noise, \
         CUSUM p0 = 0.001 / p1 = 0.04, emissions rate 0.5 %, catalyst rate 10 %).\n\n\
         The one verdict (`misfire::verdict`) on all three engine models (these two and the \
         torsional crank of `crank-physics`) over speed, load, wheels, timers, cylinder counts, \
         speed swings and load steps: [misfire-verdict-matrix.md](misfire-verdict-matrix.md) \
         (`cargo run --release -p misfire-eval --bin misfire-matrix full`).\n",
        if quick { " -- --quick" } else { "" }
    )
    .ok();
    let steps: [Step; 4] = [per_event, windows, delays, hard_cases];
    for model in [Model::TorqueBalance, Model::Thesis] {
        ctx.model = model;
        let title = match model {
            Model::TorqueBalance => "## A. Torque-balance engine (the goals)\n",
            Model::Thesis => "## B. Thesis model (for comparison)\n",
        };
        writeln!(ctx.doc, "{title}").ok();
        for step in steps {
            if let Err(e) = step(&mut ctx) {
                eprintln!("misfire-performance: {e}");
                return ExitCode::FAILURE;
            }
            eprintln!(
                "misfire-performance: {} section done at {:.0?}",
                model.name(),
                t0.elapsed()
            );
        }
    }
    ctx.doc.push_str(NOTES);
    writeln!(
        ctx.doc,
        "Wall time of this run: {:.0} s.",
        t0.elapsed().as_secs_f64()
    )
    .ok();
    if let Err(e) = std::fs::write(&out, &ctx.doc) {
        eprintln!("misfire-performance: {out}: {e}");
        return ExitCode::FAILURE;
    }
    print!("{}", ctx.doc);
    ExitCode::SUCCESS
}
