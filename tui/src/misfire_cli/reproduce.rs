//! `obdkit misfire reproduce -o docs/thesis-reproduction.md`: runs the simulated scenarios of
//! the thesis's Tables 7.3, 7.4 and 7.5 on `engine_sim` through the misfire monitor
//! (`misfire_host::report::analyze`, the crate's default settings), the ROC study of section 7.4
//! (n = 0, 2, 10, infinity) and the correlation-with-templates baseline of section 7.6 on the
//! same data, and writes the thesis's numbers and ours side by side. Deterministic: the same
//! flags write the same file.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, anyhow};
use clap::Args;
use engine_sim::{CylinderFault, EngineConfig, FiringOrder, NoiseParams, SensorParams, simulate};
use misfire::Wheel;
use misfire_host::analysis::roc::{LabelledRun, RocPoint, auc, roc_study};
use misfire_host::report::{AnalyzeConfig, analyze};

use super::baseline::{Templates, cycle_waveforms};

/// `obdkit misfire reproduce`.
#[derive(Args, Debug, Clone)]
pub struct ReproduceArgs {
    /// Engine cycles per table scenario.
    #[arg(long, default_value_t = 1000)]
    pub cycles: u64,
    /// Base seed (each scenario derives its own from it).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// ROC study: runs per class (healthy, and misfiring per cylinder).
    #[arg(long, default_value_t = 10)]
    pub roc_runs: u64,
    /// ROC study: engine cycles per run (the thesis's data sets had 50).
    #[arg(long, default_value_t = 50)]
    pub roc_window: u64,
    /// ROC study: random misfire rate of the faulty runs.
    #[arg(long, default_value_t = 0.2)]
    pub roc_rate: f64,
    /// Output Markdown file.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// A simulation condition: how the engine and its sensor are set up.
#[derive(Clone, Debug)]
struct Condition {
    name: &'static str,
    what: &'static str,
    order: &'static str,
    wheel: Wheel,
    rpm: f64,
    noise: NoiseParams,
    sensor: SensorParams,
    cam_before: f64,
}

fn conditions() -> Vec<Condition> {
    vec![
        Condition {
            name: "A (thesis conditions)",
            what: "Table 7.1 operating point w = 100 rad/s (954.9 rpm); cylinders numbered as the \
                   model's subsystems mu_1..mu_4 (firing order 1-2-3-4); 360-1 wheel, ideal timer \
                   and tooth spacing (the thesis sampled the model output directly); speed noise \
                   10 % of the AC component (section 7.3.1), no other variation",
            order: "1-2-3-4",
            wheel: Wheel::MissingTooth {
                positions: 360,
                missing: 1,
            },
            rpm: 954.93,
            noise: NoiseParams::THESIS,
            sensor: SensorParams::ideal(),
            cam_before: 0.5,
        },
        Condition {
            name: "B (production-like signal)",
            what: "800 rpm idle, firing order 1-3-4-2, 36-1 wheel with 0.05 deg tooth spacing \
                   error, 0.5 us timer with 0.1 us jitter, speed noise 10 % of the AC component \
                   and 2 % cycle-to-cycle combustion variation",
            order: "1-3-4-2",
            wheel: Wheel::W36_1,
            rpm: 800.0,
            noise: NoiseParams::default(),
            sensor: SensorParams::default(),
            cam_before: 5.0,
        },
    ]
}

impl Condition {
    fn config(&self, faults: &[(u8, f64)], seed: u64) -> EngineConfig {
        let mut cfg = EngineConfig::new(
            FiringOrder::parse(self.order)
                .unwrap_or_else(|_| FiringOrder::common(4).unwrap_or_else(|_| unreachable!())),
            self.wheel,
            self.rpm,
        );
        cfg.noise = self.noise;
        cfg.sensor = self.sensor;
        cfg.cam_before_deg = self.cam_before;
        cfg.seed = seed;
        for &(c, p) in faults {
            cfg.set_fault(c, CylinderFault::misfiring(p));
        }
        cfg
    }

    fn analyze_config(&self) -> AnalyzeConfig {
        let fo = FiringOrder::parse(self.order)
            .map(|f| f.as_slice().to_vec())
            .unwrap_or_default();
        AnalyzeConfig::thesis(4, fo, self.wheel, 90.0)
    }
}

/// A scenario of the thesis's tables and the thesis's published limiting probability.
struct Scenario {
    table: &'static str,
    label: String,
    faults: Vec<(u8, f64)>,
    thesis: [f64; 4],
}

/// Tables 7.3 and 7.4: (table, thesis, faulted cylinders with their misfire rates, label).
type TableRow = (&'static str, [f64; 4], &'static [(u8, f64)], &'static str);

#[rustfmt::skip]
const TABLES_7_3_AND_7_4: [TableRow; 7] = [
    ("7.3", [0.2695, 0.2192, 0.2527, 0.2586], &[], "no fault"),
    ("7.3", [0.6032, 0.1293, 0.1244, 0.1431], &[(1, 0.5)], "50 % random misfire, cylinder 1"),
    ("7.3", [0.1125, 0.6190, 0.1254, 0.1431], &[(2, 0.5)], "50 % random misfire, cylinder 2"),
    ("7.4", [0.2556, 0.2181, 0.2441, 0.2823], &[], "no fault"),
    ("7.4", [0.9647, 0.0118, 0.0118, 0.0118], &[(1, 1.0)], "cylinder 1"),
    ("7.4", [0.0099, 0.9703, 0.0099, 0.0099], &[(2, 1.0)], "cylinder 2"),
    ("7.4", [0.5088, 0.0118, 0.4676, 0.0118], &[(1, 1.0), (3, 1.0)], "cylinders 1 + 3"),
];

fn scenarios() -> Vec<Scenario> {
    let mut v: Vec<Scenario> = TABLES_7_3_AND_7_4
        .iter()
        .map(|&(table, thesis, faults, label)| Scenario {
            table,
            label: label.into(),
            faults: faults.to_vec(),
            thesis,
        })
        .collect();
    let t75 = [
        (1.0, [0.9872, 0.0039, 0.0049, 0.0039]),
        (0.9, [0.8264, 0.0602, 0.0483, 0.0652]),
        (0.8, [0.7730, 0.0759, 0.0651, 0.0859]),
        (0.7, [0.7226, 0.0918, 0.0829, 0.1027]),
        (0.6, [0.6693, 0.1086, 0.1027, 0.1194]),
        (0.5, [0.6032, 0.1293, 0.1244, 0.1431]),
        (0.4, [0.5410, 0.1461, 0.1510, 0.1619]),
        (0.3, [0.4738, 0.1678, 0.1737, 0.1846]),
        (0.2, [0.4284, 0.1856, 0.1846, 0.2014]),
        (0.1, [0.3860, 0.1984, 0.1974, 0.2182]),
    ];
    for (rate, thesis) in t75 {
        v.push(Scenario {
            table: "7.5",
            label: format!("{:.0} % misfire, cylinder 1", rate * 100.0),
            faults: vec![(1, rate)],
            thesis,
        });
    }
    v
}

fn fmt_vec(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.3}")).collect();
    format!("[{}]", s.join(" "))
}

/// The scenario's seed: distinct per scenario, stable across runs.
fn scenario_seed(base: u64, k: usize) -> u64 {
    base.wrapping_mul(1_000_003).wrapping_add(k as u64 * 7919)
}

/// Runs one table scenario; returns the limiting probability and the cycles analysed.
fn run_table(
    c: &Condition,
    s: &Scenario,
    cycles: u64,
    seed: u64,
) -> anyhow::Result<(Vec<f64>, u32, u32)> {
    let out = simulate(&c.config(&s.faults, seed), cycles).map_err(|e| anyhow!("{e}"))?;
    let r = analyze(out.events.iter().copied(), &c.analyze_config())
        .map_err(|e| anyhow!("{}: {}: {e}", c.name, s.label))?;
    Ok((r.thesis.limiting_probability, r.cycles, r.sync_losses))
}

/// ROC points of a score per (run, cylinder) instance, like `misfire_host::analysis::roc`.
fn roc_from_scores(inst: &[(f64, bool)]) -> Vec<RocPoint> {
    let pos = inst.iter().filter(|x| x.1).count().max(1) as f64;
    let neg = inst.iter().filter(|x| !x.1).count().max(1) as f64;
    let mut th: Vec<f64> = inst.iter().map(|x| x.0).collect();
    th.sort_by(|a, b| b.total_cmp(a));
    th.dedup();
    let mut pts = vec![RocPoint {
        threshold: f64::INFINITY,
        fpr: 0.0,
        tpr: 0.0,
    }];
    for t in th {
        let tp = inst.iter().filter(|x| x.1 && x.0 >= t).count() as f64;
        let fp = inst.iter().filter(|x| !x.1 && x.0 >= t).count() as f64;
        pts.push(RocPoint {
            threshold: t,
            fpr: fp / neg,
            tpr: tp / pos,
        });
    }
    pts.push(RocPoint {
        threshold: f64::NEG_INFINITY,
        fpr: 1.0,
        tpr: 1.0,
    });
    pts.sort_by(|a, b| a.fpr.total_cmp(&b.fpr).then(a.tpr.total_cmp(&b.tpr)));
    pts
}

/// The best true-positive rate at a false-positive rate of at most `fpr`.
fn tpr_at(points: &[RocPoint], fpr: f64) -> f64 {
    points
        .iter()
        .filter(|p| p.fpr <= fpr + 1e-12)
        .map(|p| p.tpr)
        .fold(0.0, f64::max)
}

struct RocResult {
    rows: Vec<(String, f64, f64, f64)>,
}

fn roc(c: &Condition, a: &ReproduceArgs) -> anyhow::Result<RocResult> {
    // Templates from separate training runs (seeds far from the test runs): healthy and a
    // continuous misfire of each cylinder, 100 cycles each (section 3.3.2).
    let mut training = Vec::new();
    for cond in 0..=4u8 {
        let faults = if cond == 0 { vec![] } else { vec![(cond, 1.0)] };
        let out = simulate(&c.config(&faults, 900_000 + u64::from(cond)), 101)
            .map_err(|e| anyhow!("{e}"))?;
        training.push(cycle_waveforms(&out.events, c.wheel));
    }
    let templates = Templates::train(&training).context("baseline: no usable training cycle")?;
    let mut runs = Vec::new();
    let mut baseline = Vec::new();
    let ac = c.analyze_config();
    let mut k = 0u64;
    for class in 0..=4u8 {
        for i in 0..a.roc_runs {
            k += 1;
            let faults = if class == 0 {
                vec![]
            } else {
                vec![(class, a.roc_rate)]
            };
            let out = simulate(
                &c.config(&faults, a.seed.wrapping_mul(31).wrapping_add(10_000 + k)),
                a.roc_window + 1,
            )
            .map_err(|e| anyhow!("{e}"))?;
            let r = analyze(out.events.iter().copied(), &ac)
                .map_err(|e| anyhow!("ROC run {i}: {e}"))?;
            let faulty = if class == 0 { vec![] } else { vec![class] };
            let scores = templates.scores(&cycle_waveforms(&out.events, c.wheel));
            for (cyl, s) in scores.iter().enumerate() {
                baseline.push((*s, faulty.contains(&((cyl + 1) as u8))));
            }
            runs.push(LabelledRun {
                transition_counts: r.thesis.transition_counts,
                faulty,
            });
        }
    }
    let mut rows = Vec::new();
    for (h, pts, area) in roc_study(&runs) {
        let name = match h {
            misfire_host::analysis::roc::Horizon::Steps(n) => format!("Markov, p(n) with n = {n}"),
            misfire_host::analysis::roc::Horizon::Infinity => {
                "Markov, limiting probability (n = inf)".to_string()
            }
        };
        rows.push((name, area, tpr_at(&pts, 0.05), tpr_at(&pts, 0.2)));
    }
    let pts = roc_from_scores(&baseline);
    rows.push((
        "Baseline: correlation with fault templates (Eq 7.17)".to_string(),
        auc(&pts),
        tpr_at(&pts, 0.05),
        tpr_at(&pts, 0.2),
    ));
    Ok(RocResult { rows })
}

/// Runs everything and writes the Markdown report.
pub fn run(a: &ReproduceArgs) -> anyhow::Result<i32> {
    if !(a.roc_rate.is_finite() && a.roc_rate > 0.0 && a.roc_rate <= 1.0) {
        anyhow::bail!("--roc-rate must be in (0, 1]");
    }
    if a.cycles < 10 || a.roc_window < 5 || a.roc_runs < 1 {
        anyhow::bail!("--cycles >= 10, --roc-window >= 5 and --roc-runs >= 1 are needed");
    }
    let mut md = String::new();
    let cmd = format!(
        "obdkit misfire reproduce --cycles {} --seed {} --roc-runs {} --roc-window {} --roc-rate {} -o {}",
        a.cycles,
        a.seed,
        a.roc_runs,
        a.roc_window,
        a.roc_rate,
        a.output.display()
    );
    let ac = AnalyzeConfig::thesis(4, vec![1, 2, 3, 4], Wheel::W36_1, 90.0);
    let _ = writeln!(md, "# Reproduction of the thesis's simulated results\n");
    let _ = writeln!(
        md,
        "Generated by `{cmd}` (from the repository: `cargo run --release -p obdkit -- misfire reproduce ...`). \
         Every number below comes from that run; rerunning it rewrites this file identically.\n"
    );
    let _ = writeln!(
        md,
        "- Engine: `engine-sim`, the hybrid model of thesis chapter 5 (Eq 5.16, switching Eq 5.2, \
         Table 7.1 parameters, k3 = w^2 and k2 = b w^2 Eq 5.22/5.23), 30 degree combustion pulse, \
         idle governor on, healthy peak-to-peak speed fluctuation 4 % at 800 rpm. Random misfire: \
         each combustion of the faulty cylinder misfires with the given probability (section 7.5.1).\n\
         - Monitor: `misfire_host::report::analyze` with the thesis's own settings (`AnalyzeConfig::thesis`: peak `{:?}`, residual `{:?}`, \
         window shift {} deg after TDC, F seeded with ones as in Eq 7.2); the number shown is the \
         limiting probability pi = pi P (Eq 6.17), by cylinder number 1..4.\n\
         - {} engine cycles per scenario, base seed {}.\n",
        ac.peak, ac.residual, ac.window_shift_deg, a.cycles, a.seed
    );
    let _ = writeln!(
        md,
        "The thesis's simulated numbers depend on its simulator's noise, which it describes only as \
         \"10 % of the observed AC component\"; they are the shape to reproduce (the faulty cylinder \
         rises with the misfire rate, healthy engines stay near 1/N, a double fault splits), not \
         digits to hit.\n"
    );
    let all = scenarios();
    let mut shape = String::new();
    for c in conditions() {
        let _ = writeln!(md, "## Condition {}\n\n{}.\n", c.name, c.what);
        let mut results = Vec::new();
        for (k, s) in all.iter().enumerate() {
            let (pi, cycles, losses) = run_table(&c, s, a.cycles, scenario_seed(a.seed, k))?;
            results.push((s, pi, cycles, losses));
        }
        for table in ["7.3", "7.4", "7.5"] {
            let title = match table {
                "7.3" => "Table 7.3, random misfire",
                "7.4" => "Table 7.4, multiple misfire",
                _ => "Table 7.5, gradual rise of the fault (cylinder 1)",
            };
            let _ = writeln!(md, "### {title}\n");
            let _ = writeln!(
                md,
                "| scenario | thesis | ours | cycles | sync losses |\n|---|---|---|---|---|"
            );
            for (s, pi, cycles, losses) in results.iter().filter(|r| r.0.table == table) {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} |",
                    s.label,
                    fmt_vec(&s.thesis),
                    fmt_vec(pi),
                    cycles,
                    losses
                );
            }
            let _ = writeln!(md);
        }
        // Shape checks, computed (not asserted).
        let healthy: Vec<&Vec<f64>> = results
            .iter()
            .filter(|r| r.0.faults.is_empty())
            .map(|r| &r.1)
            .collect();
        let dev = healthy
            .iter()
            .flat_map(|p| p.iter().map(|x| (x - 0.25).abs()))
            .fold(0.0, f64::max);
        let gradual: Vec<f64> = results
            .iter()
            .filter(|r| r.0.table == "7.5")
            .map(|r| r.1[0])
            .collect();
        let drops = gradual.windows(2).filter(|w| w[1] > w[0]).count();
        let argmax = |p: &Vec<f64>| {
            (0..p.len())
                .max_by(|&i, &j| p[i].total_cmp(&p[j]))
                .map_or(0, |i| i + 1)
        };
        let single_ok = results
            .iter()
            .filter(|r| r.0.faults.len() == 1)
            .filter(|r| argmax(&r.1) == usize::from(r.0.faults[0].0))
            .count();
        let singles = results.iter().filter(|r| r.0.faults.len() == 1).count();
        let double = results
            .iter()
            .find(|r| r.0.faults.len() == 2)
            .map(|r| r.1.clone())
            .unwrap_or_default();
        let _ = writeln!(
            shape,
            "- Condition {}: healthy runs deviate from 1/4 by at most {dev:.3}; the single-fault \
             scenarios name the faulty cylinder (largest pi) in {single_ok} of {singles}; Table 7.5's \
             cylinder-1 probability falls monotonically from 100 % to 10 % except at {drops} step(s) \
             ({}); the double fault gives {} (thesis [0.509 0.012 0.468 0.012]).",
            c.name,
            fmt_vec(&gradual),
            fmt_vec(&double)
        );
    }
    let _ = writeln!(md, "## Shape\n\n{shape}");

    let _ = writeln!(
        md,
        "## ROC study (section 7.4, Figure 7.8) and baseline (section 7.6)\n\n\
         Per condition: {} runs of {} cycles, {} healthy and {} per cylinder with {:.0} % random \
         misfire of that cylinder. Every (run, cylinder) pair is one instance, positive when that \
         cylinder misfires. Markov score: that cylinder's p(n) = p(0) P^n (Eq 7.16, p(0) uniform). \
         Baseline score: the fraction of the run's cycles whose speed waveform (one sample per \
         tooth interval) correlates best (Eq 7.17) with that cylinder's misfire template, among \
         templates for healthy and for each single-cylinder misfire, averaged over 100 training \
         cycles of separate runs and normalised to zero mean and unit power (section 3.3.2).\n",
        5 * a.roc_runs,
        a.roc_window,
        a.roc_runs,
        a.roc_runs,
        a.roc_rate * 100.0
    );
    for c in &conditions() {
        let r = roc(c, a)?;
        let _ = writeln!(md, "### Condition {}\n", c.name);
        let _ = writeln!(
            md,
            "| method | AUC | TPR at FPR <= 0.05 | TPR at FPR <= 0.2 |\n|---|---|---|---|"
        );
        for (name, area, t5, t20) in &r.rows {
            let _ = writeln!(md, "| {name} | {area:.3} | {t5:.3} | {t20:.3} |");
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "\nn = 0 ignores the data (every score is 1/4): the chance line, as the thesis observes.\n"
    );
    // False alarms on healthy engines: what the tooth spacing error does to the default
    // monitor, and what a learned reference does about it (condition B, 10 seeds).
    let c = &conditions()[1];
    let mut fa = [0usize; 3];
    let seeds = 10u64;
    let fa_cycles = a.cycles.min(500);
    for k in 0..seeds {
        let seed = a.seed.wrapping_mul(7).wrapping_add(50_000 + k);
        let with_err = simulate(&c.config(&[], seed), fa_cycles).map_err(|e| anyhow!("{e}"))?;
        let mut ideal = c.config(&[], seed);
        ideal.sensor.spacing_error_sd_deg = 0.0;
        let without = simulate(&ideal, fa_cycles).map_err(|e| anyhow!("{e}"))?;
        let default = c.analyze_config();
        let mut learned = c.analyze_config();
        learned.residual = misfire_host::report::ResidualChoice::ModelLearned { cycles: 50 };
        for (i, (events, cfg)) in [
            (&with_err, &default),
            (&with_err, &learned),
            (&without, &default),
        ]
        .into_iter()
        .enumerate()
        {
            let r = analyze(events.events.iter().copied(), cfg).map_err(|e| anyhow!("{e}"))?;
            if !r.suspect_cylinders.is_empty() {
                fa[i] += 1;
            }
        }
    }
    let _ = writeln!(
        md,
        "## False alarms on healthy engines\n\n\
         Condition B, healthy, {seeds} seeds of {fa_cycles} cycles each (every seed draws its own tooth \
         spacing errors). Runs in which the monitor flags a cylinder:\n\n\
         | monitor, signal | runs flagged |\n|---|---|\n\
         | default (uniform reference), 0.05 deg tooth spacing error | {} of {seeds} |\n\
         | learned reference (`--residual learned`), 0.05 deg tooth spacing error | {} of {seeds} |\n\
         | default (uniform reference), no tooth spacing error | {} of {seeds} |\n",
        fa[0], fa[1], fa[2]
    );
    let _ = writeln!(
        md,
        "## Reading these numbers\n\n\
         - Condition A is the thesis's own setting and reproduces its shape: healthy near 1/4, \
         the faulty cylinder rising with the misfire rate, the non-adjacent double fault 1 + 3 \
         splitting. With these settings the misfire's share lands partly on the cylinder that \
         fires before it (cylinder 4 for cylinder 1, cylinder 1 for cylinder 2); the thesis spreads \
         it evenly. In the model a missing combustion lowers the speed for several strokes (its \
         slow pole is 1/b = 5 per second, Table 7.1), and the 90 degree default window shift \
         reaches into the next cylinder's stroke.\n\
         - Condition B is what a real sensor delivers. Fixed tooth-spacing errors and the 36-1 gap \
         give each stroke window its own systematic bias, which the uniform reference (Eq 6.7) \
         does not remove, so a healthy engine can look unbalanced. The seed draws new spacing \
         errors, so the two healthy rows differ. The thesis leaves tooth-spacing correction open \
         (section 6.2.6); a per-cylinder reference learned on a healthy engine (`--residual \
         learned`, Eq 6.8 \"tuned offline\") removes most of the bias (it learns from the first 50 cycles of the file, which must then be healthy). With firing order \
         1-3-4-2, cylinders 1 and 3 fire one after the other, and the double fault collapses onto \
         the second of them.\n\
         - Other monitor settings give other numbers on the same data. To compare, run \
         `obdkit misfire simulate ... -o run.csv`, then `obdkit misfire analyze run.csv --peak \
         max-speed|longest-period --residual uniform|learned|difference --window-shift DEG`.\n"
    );
    std::fs::write(&a.output, md)
        .with_context(|| format!("cannot write {}", a.output.display()))?;
    eprintln!("wrote {}", a.output.display());
    Ok(0)
}
