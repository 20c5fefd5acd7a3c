//! The comparison method of thesis section 7.6 (and section 3.3.2, after Rizzoni et al.
//! 1988): correlate each engine cycle's crank-speed waveform with fault templates.
//!
//! - A cycle's waveform is the speed over each tooth interval of one engine cycle (2 x the
//!   wheel's teeth samples, starting at the reference tooth after a cam edge).
//! - A template is the mean waveform of a training run for one condition (healthy, or a
//!   continuous misfire of cylinder c), "averaged over hundred cycles", normalised to zero
//!   mean and unit power (section 3.3.2).
//! - Each cycle is assigned the template with the largest cross-correlation coefficient
//!   `S_ij` (Eq 7.17); a run's score for cylinder c is the fraction of its cycles assigned to
//!   "misfire in c".
//!
//! The alignment is the simulator's: the first crank edge after each cam edge must be the
//! reference tooth (the reproduction puts the cam edge 5 degrees before cycle angle 0). It is
//! not a general decoder and is only used on simulated data.

use misfire::{Channel, ToothEvent, Wheel};

/// The speed waveform (degrees per second over each tooth interval) of every complete cycle.
pub fn cycle_waveforms(events: &[ToothEvent], wheel: Wheel) -> Vec<Vec<f64>> {
    let teeth = usize::from(wheel.teeth());
    let per_cycle = 2 * teeth;
    // Nominal angle of interval j (tooth j to j+1) within the cycle, degrees.
    let angle = |i: usize| {
        let rev = (i / teeth) as f64 * 360.0;
        let a = wheel
            .tooth_angle_mdeg((i % teeth) as u16)
            .map_or(0.0, |m| f64::from(m) / 1000.0);
        rev + a
    };
    let widths: Vec<f64> = (0..per_cycle).map(|j| angle(j + 1) - angle(j)).collect();
    let crank: Vec<u64> = events
        .iter()
        .filter(|e| e.channel == Channel::Crank)
        .map(|e| e.time_ns)
        .collect();
    let cams: Vec<u64> = events
        .iter()
        .filter(|e| e.channel == Channel::Cam)
        .map(|e| e.time_ns)
        .collect();
    let mut out = Vec::new();
    for (k, &tc) in cams.iter().enumerate() {
        let i = crank.partition_point(|&t| t < tc);
        let Some(teeth) = crank.get(i..=i + per_cycle) else {
            break;
        };
        // Exactly one cycle: the next cam edge (if any) falls in the last interval.
        if let Some(&next) = cams.get(k + 1)
            && !(teeth[per_cycle - 1] < next && next <= teeth[per_cycle])
        {
            continue;
        }
        out.push(waveform(teeth, &widths));
    }
    out
}

fn waveform(t: &[u64], widths: &[f64]) -> Vec<f64> {
    t.windows(2)
        .zip(widths)
        .map(|(w, deg)| deg / ((w[1].saturating_sub(w[0])).max(1) as f64 * 1e-9))
        .collect()
}

/// Zero mean, unit power (section 3.3.2); `None` for a constant vector.
pub fn normalise(x: &[f64]) -> Option<Vec<f64>> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let power = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (power > 0.0).then(|| x.iter().map(|v| (v - mean) / power.sqrt()).collect())
}

/// Eq 7.17, the cross-correlation coefficient of two equal-length vectors (Pearson's r).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    match (normalise(a), normalise(b)) {
        (Some(a), Some(b)) => a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>() / a.len() as f64,
        _ => 0.0,
    }
}

/// The trained templates: index 0 healthy, index c misfire of cylinder c.
#[derive(Clone, Debug)]
pub struct Templates {
    templates: Vec<Vec<f64>>,
}

impl Templates {
    /// Averages each condition's training waveforms (index 0 healthy, c = misfire of
    /// cylinder c) and normalises them; `None` if a condition has no usable waveform.
    pub fn train(by_condition: &[Vec<Vec<f64>>]) -> Option<Templates> {
        let mut templates = Vec::new();
        for cycles in by_condition {
            let len = cycles.first()?.len();
            let mut mean = vec![0.0; len];
            for c in cycles.iter().filter(|c| c.len() == len) {
                for (m, v) in mean.iter_mut().zip(c) {
                    *m += v / cycles.len() as f64;
                }
            }
            templates.push(normalise(&mean)?);
        }
        Some(Templates { templates })
    }

    /// The condition (0 healthy, c = misfire of cylinder c) best correlated with `cycle`.
    pub fn classify(&self, cycle: &[f64]) -> usize {
        let mut best = (0, f64::NEG_INFINITY);
        for (i, t) in self.templates.iter().enumerate() {
            if t.len() == cycle.len() {
                let s = correlation(cycle, t);
                if s > best.1 {
                    best = (i, s);
                }
            }
        }
        best.0
    }

    /// Per-cylinder scores of a run: the fraction of its cycles classified as a misfire of
    /// cylinder c, for c = 1..=N.
    pub fn scores(&self, cycles: &[Vec<f64>]) -> Vec<f64> {
        let n = self.templates.len() - 1;
        let mut counts = vec![0.0; n];
        for c in cycles {
            let k = self.classify(c);
            if k > 0 {
                counts[k - 1] += 1.0;
            }
        }
        let total = cycles.len().max(1) as f64;
        counts.iter().map(|c| c / total).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_is_pearson() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((correlation(&a, &[2.0, 4.0, 6.0, 8.0]) - 1.0).abs() < 1e-12);
        assert!((correlation(&a, &[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert_eq!(correlation(&a, &[1.0, 1.0, 1.0, 1.0]), 0.0);
    }

    #[test]
    fn templates_pick_the_closest_shape() {
        let healthy = vec![vec![1.0, 2.0, 1.0, 2.0]];
        let f1 = vec![vec![0.0, 0.0, 2.0, 2.0], vec![0.0, 0.2, 2.0, 2.0]];
        let f2 = vec![vec![2.0, 2.0, 0.0, 0.0]];
        let t = Templates::train(&[healthy, f1, f2]).unwrap();
        assert_eq!(t.classify(&[0.1, 0.0, 3.0, 2.9]), 1);
        assert_eq!(t.classify(&[3.0, 2.9, 0.0, 0.1]), 2);
        assert_eq!(t.classify(&[1.0, 2.1, 1.0, 2.0]), 0);
        let s = t.scores(&[vec![0.1, 0.0, 3.0, 2.9], vec![1.0, 2.1, 1.0, 2.0]]);
        assert_eq!(s, vec![0.5, 0.0]);
    }

    #[test]
    fn waveforms_follow_the_cam() {
        use engine_sim::{EngineConfig, FiringOrder, NoiseParams, SensorParams, simulate};
        let mut cfg = EngineConfig::new(FiringOrder::common(4).unwrap(), Wheel::W36_1, 800.0);
        cfg.cam_before_deg = 5.0;
        cfg.noise = NoiseParams::NONE;
        cfg.sensor = SensorParams::ideal();
        let out = simulate(&cfg, 7).unwrap();
        let w = cycle_waveforms(&out.events, Wheel::W36_1);
        // The 7th cycle's closing reference tooth comes after the run's end.
        assert_eq!(w.len(), 6);
        for c in &w {
            assert_eq!(c.len(), 70);
            // ~4800 deg/s at 800 rpm everywhere, the gap interval included.
            assert!(c.iter().all(|v| (v / 4800.0 - 1.0).abs() < 0.05), "{c:?}");
        }
    }
}
