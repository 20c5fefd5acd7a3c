//! The detectors compared on the same 1000-revolution windows: the thesis's
//! limiting probability (Eq 6.17 on the window's ones-seeded F), its largest-diagonal shortcut
//! (section 6.2.7), the part-1 baseline (template correlation, section 3.3.2 / 7.6), and the new
//! per-event classifier's counts; ROC curves over healthy and misfiring windows.

use misfire_host::analysis::{limiting_distribution, transition_matrix};

use crate::run::Outcome;

/// Cycles in one 1000-revolution window.
pub const WINDOW_CYCLES: usize = 500;

/// One method's per-window result: a score (higher = more misfire) and the cylinder it names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowScore {
    /// The score.
    pub score: f64,
    /// The cylinder (1-based) the method would name.
    pub cylinder: u8,
    /// The method's score of each cylinder (by cylinder number - 1); `score` is the largest.
    pub per_cylinder: [f64; 4],
}

fn per_cylinder(v: &[f64]) -> [f64; 4] {
    core::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
}

/// The methods compared.
pub const METHODS: [&str; 4] = [
    "thesis limiting probability (max pi)",
    "thesis largest diagonal of F (its share of F's diagonal)",
    "part-1 baseline: template correlation (share of cycles on a misfire template)",
    "new: per-event classifier (flags of the named cylinder)",
];

fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter()
        .cloned()
        .enumerate()
        .fold((0, f64::MIN), |a, (i, x)| if x > a.1 { (i, x) } else { a })
}

/// F (ones-seeded, Eq 7.2) of a window's states.
pub fn counts_of(states: &[u8], n: usize) -> Vec<Vec<u32>> {
    let mut f = vec![vec![1u32; n]; n];
    for w in states.windows(2) {
        let (a, b) = (usize::from(w[0]) - 1, usize::from(w[1]) - 1);
        if a < n && b < n {
            f[a][b] += 1;
        }
    }
    f
}

/// The thesis's limiting probability of a window's states.
pub fn limiting(states: &[u8], n: usize) -> WindowScore {
    let pi = limiting_distribution(&transition_matrix(&counts_of(states, n)));
    let (i, x) = argmax(&pi);
    WindowScore {
        score: x,
        cylinder: i as u8 + 1,
        per_cylinder: per_cylinder(&pi),
    }
}

/// The largest diagonal element of F and its share of the diagonal.
pub fn largest_diagonal(states: &[u8], n: usize) -> WindowScore {
    let f = counts_of(states, n);
    let d: Vec<f64> = (0..n).map(|i| f64::from(f[i][i])).collect();
    let total: f64 = d.iter().sum();
    let (i, x) = argmax(&d);
    let shares: Vec<f64> = d.iter().map(|v| v / total.max(1.0)).collect();
    WindowScore {
        score: x / total.max(1.0),
        cylinder: i as u8 + 1,
        per_cylinder: per_cylinder(&shares),
    }
}

/// Template correlation (thesis section 3.3.2 after Rizzoni, section 7.6): templates are the
/// mean per-cycle waveforms of training runs (healthy, and continuous misfire of each
/// cylinder), normalised to zero mean and unit power; each cycle goes to the template with the
/// largest correlation coefficient. Here a cycle's waveform is its N profile-corrected segment
/// speeds (one sample per stroke, not one per tooth as in part 1's CLI baseline).
#[derive(Clone, Debug)]
pub struct Templates {
    /// `templates[0]` healthy, `templates[c]` misfire of cylinder c.
    pub templates: Vec<Vec<f64>>,
}

fn normalise(v: &[f64]) -> Vec<f64> {
    let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let d: Vec<f64> = v.iter().map(|x| x - m).collect();
    let p = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if p > 0.0 {
        d.iter().map(|x| x / p).collect()
    } else {
        d
    }
}

impl Templates {
    /// Templates from training runs (`runs[0]` healthy, `runs[c]` cylinder c misfiring).
    pub fn train(runs: &[Outcome], n: usize) -> Self {
        let templates = runs
            .iter()
            .map(|o| {
                let mut mean = vec![0.0; n];
                for s in &o.segments {
                    for i in 0..n {
                        mean[i] += s[i] / o.segments.len().max(1) as f64;
                    }
                }
                normalise(&mean)
            })
            .collect();
        Templates { templates }
    }

    /// Index of the template a cycle correlates best with.
    pub fn classify(&self, seg: &[f64]) -> usize {
        let x = normalise(seg);
        let c: Vec<f64> = self
            .templates
            .iter()
            .map(|t| t.iter().zip(&x).map(|(a, b)| a * b).sum())
            .collect();
        argmax(&c).0
    }

    /// A window's score: the largest share of its cycles assigned to one misfire template.
    pub fn score(&self, segs: &[[f64; 4]], n: usize) -> WindowScore {
        let mut counts = vec![0usize; self.templates.len()];
        for s in segs {
            counts[self.classify(&s[..n])] += 1;
        }
        let shares: Vec<f64> = counts[1..]
            .iter()
            .map(|&c| c as f64 / segs.len().max(1) as f64)
            .collect();
        let (i, x) = argmax(&shares);
        WindowScore {
            score: x,
            cylinder: i as u8 + 1,
            per_cylinder: per_cylinder(&shares),
        }
    }
}

/// Per-window scores of all four methods over a scored run (complete windows only).
pub fn window_scores(o: &Outcome, templates: &Templates, n: usize) -> Vec<[WindowScore; 4]> {
    let windows = o.states.len() / WINDOW_CYCLES;
    (0..windows)
        .map(|w| {
            let r = w * WINDOW_CYCLES..(w + 1) * WINDOW_CYCLES;
            let states = &o.states[r.clone()];
            let mut flags = vec![0.0; n];
            for e in &o.events {
                let c = e.cycle.max(0) as usize;
                if r.contains(&c) && e.flagged {
                    flags[usize::from(e.cylinder) - 1] += 1.0;
                }
            }
            let (fi, fx) = argmax(&flags);
            [
                limiting(states, n),
                largest_diagonal(states, n),
                templates.score(&o.segments[r], n),
                WindowScore {
                    score: fx,
                    cylinder: fi as u8 + 1,
                    per_cylinder: per_cylinder(&flags),
                },
            ]
        })
        .collect()
}

/// One ROC point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RocPoint {
    /// Threshold.
    pub threshold: f64,
    /// False-positive rate.
    pub fpr: f64,
    /// True-positive rate (detected *and* the right cylinder named).
    pub tpr: f64,
}

/// ROC of a score over negative and positive windows; a positive counts as detected only when
/// the method names `faulty`.
pub fn roc(neg: &[WindowScore], pos: &[WindowScore], faulty: u8) -> Vec<RocPoint> {
    let mut th: Vec<f64> = neg.iter().chain(pos).map(|s| s.score).collect();
    th.push(f64::INFINITY);
    th.sort_by(f64::total_cmp);
    th.dedup();
    th.iter()
        .rev()
        .map(|&t| RocPoint {
            threshold: t,
            fpr: neg.iter().filter(|s| s.score >= t).count() as f64 / neg.len().max(1) as f64,
            tpr: pos
                .iter()
                .filter(|s| s.score >= t && s.cylinder == faulty)
                .count() as f64
                / pos.len().max(1) as f64,
        })
        .collect()
}

/// ROC of one cylinder's own score (`per_cylinder[faulty - 1]`) over negative and positive
/// windows, without asking the method to name it: whether the method's view of that cylinder
/// carries the fault at all, even when another cylinder's bias tops it.
pub fn roc_own(neg: &[WindowScore], pos: &[WindowScore], faulty: u8) -> Vec<RocPoint> {
    let i = usize::from(faulty).saturating_sub(1).min(3);
    let own = |v: &[WindowScore]| -> Vec<WindowScore> {
        v.iter()
            .map(|s| WindowScore {
                score: s.per_cylinder[i],
                cylinder: faulty,
                per_cylinder: s.per_cylinder,
            })
            .collect()
    };
    roc(&own(neg), &own(pos), faulty)
}

/// Area under a ROC curve (trapezoids; the curve's end at the lowest threshold is joined to
/// (1, its TPR)).
pub fn auc(points: &[RocPoint]) -> f64 {
    let mut a = 0.0;
    let mut prev = (0.0, 0.0);
    for p in points {
        a += (p.fpr - prev.0) * (p.tpr + prev.1) / 2.0;
        prev = (p.fpr, p.tpr);
    }
    a + (1.0 - prev.0) * prev.1
}

/// TPR at zero false positives.
pub fn tpr_at_zero_fpr(points: &[RocPoint]) -> f64 {
    points
        .iter()
        .filter(|p| p.fpr == 0.0)
        .map(|p| p.tpr)
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roc_of_separated_scores_is_perfect() {
        let neg = [WindowScore {
            score: 0.1,
            cylinder: 1,
            per_cylinder: [0.1, 0.0, 0.05, 0.0],
        }; 5];
        let pos = [WindowScore {
            score: 0.9,
            cylinder: 1,
            per_cylinder: [0.9, 0.0, 0.3, 0.0],
        }; 5];
        let r = roc(&neg, &pos, 1);
        assert!((auc(&r) - 1.0).abs() < 1e-12);
        assert_eq!(tpr_at_zero_fpr(&r), 1.0);
        // Naming the wrong cylinder is not a detection ...
        let r = roc(&neg, &pos, 3);
        assert_eq!(tpr_at_zero_fpr(&r), 0.0);
        assert_eq!(auc(&r), 0.0);
        // ... but cylinder 3's own score still separates the windows.
        let r = roc_own(&neg, &pos, 3);
        assert!((auc(&r) - 1.0).abs() < 1e-12);
        let r = roc_own(&neg, &pos, 2);
        assert!(auc(&r) < 1.0);
    }

    #[test]
    fn thesis_views_of_a_window() {
        let states = [3u8; 50];
        assert_eq!(limiting(&states, 4).cylinder, 3);
        // Ones-seeded: row 3 is [1 1 50 1], the others uniform: pi_3 = 0.815.
        assert!((limiting(&states, 4).score - 0.815).abs() < 1e-3);
        assert_eq!(largest_diagonal(&states, 4).cylinder, 3);
        let t = Templates {
            templates: vec![vec![0.0; 4], normalise(&[-1.0, 0.0, 0.0, 0.0])],
        };
        assert_eq!(t.classify(&[90.0, 100.0, 100.0, 100.0]), 1);
    }
}
