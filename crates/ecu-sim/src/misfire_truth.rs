//! Per-combustion misfire ground truth and the ECU's own misfire counting.
//!
//! Until the `engine-sim` crank model and the `misfire` monitor crates land, whether a
//! cylinder misfires in a given engine cycle is a simple per-cycle Bernoulli draw (a small
//! background rate on every cylinder; in [`Scenario::Misfire3`] cylinder 3's probability
//! ramps from 0 to [`MISFIRE3_PEAK`] over [`MISFIRE3_RAMP_S`] seconds after the onset).
//! The ECU-side evaluation follows the OBD-II emission misfire monitor: misfires are
//! counted per 1000-crank-revolution window (40 CFR 86.1806-05(b)(2)(ii)) and a window
//! fails when the misfire rate exceeds [`EMISSION_THRESHOLD`] of firings.

use crate::rng::SimRng;
use crate::scenario::{MISFIRE3_ONSET_S, Scenario};
use crate::vehicle::CYLINDERS;

/// Misfire probability of cylinder 3 once the fault is fully developed.
pub const MISFIRE3_PEAK: f64 = 0.20;
/// Seconds over which the cylinder-3 misfire rate ramps up after its onset.
pub const MISFIRE3_RAMP_S: f64 = 30.0;
/// Background misfire probability per combustion of a healthy cylinder.
pub const BACKGROUND: f64 = 0.0002;
/// Engine cycles (two revolutions each) in one 1000-revolution evaluation window.
pub const WINDOW_CYCLES: u32 = 500;
/// Fraction of firings in a window above which the window fails (emission threshold).
pub const EMISSION_THRESHOLD: f64 = 0.02;

/// The result of one completed 1000-revolution window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowResult {
    /// Misfires per cylinder counted in the window.
    pub counts: [u32; CYLINDERS],
    /// True if the misfire rate exceeded the emission threshold.
    pub failed: bool,
}

/// Ground-truth draw plus the ECU's counters (Mode 06 MIDs A1-A5 read these).
#[derive(Clone, Debug)]
pub struct MisfireCounter {
    rng: SimRng,
    scenario: Scenario,
    frac_cycles: f64,
    window_cycle: u32,
    window: [u32; CYLINDERS],
    /// Misfires per cylinder in the current driving cycle (Mode 06 TID 0C).
    pub this_cycle: [u32; CYLINDERS],
    /// Exponentially weighted moving average of the window counts per cylinder (Mode 06
    /// TID 0B). J1979 defines it over the last ten driving cycles; the simulated car never
    /// switches off, so it is updated per window with the same weight 0.1.
    pub ewma: [f64; CYLINDERS],
    /// Windows evaluated since the last clear.
    pub windows: u32,
}

impl MisfireCounter {
    /// Counters at zero, with their own random stream derived from `seed`.
    pub fn new(scenario: Scenario, seed: u64) -> Self {
        MisfireCounter {
            rng: SimRng::new(seed ^ 0x3153_F12E),
            scenario,
            frac_cycles: 0.0,
            window_cycle: 0,
            window: [0; CYLINDERS],
            this_cycle: [0; CYLINDERS],
            ewma: [0.0; CYLINDERS],
            windows: 0,
        }
    }

    /// The probability that cylinder `cyl` (0-based) misfires at engine run time `t` s.
    pub fn probability(&self, cyl: usize, t: f64) -> f64 {
        if self.scenario == Scenario::Misfire3 && cyl == 2 && t > MISFIRE3_ONSET_S {
            BACKGROUND + MISFIRE3_PEAK * ((t - MISFIRE3_ONSET_S) / MISFIRE3_RAMP_S).min(1.0)
        } else {
            BACKGROUND
        }
    }

    /// Run the engine for `dt` s at `rpm`; returns the windows completed meanwhile.
    pub fn advance(&mut self, t: f64, dt: f64, rpm: f64) -> Vec<WindowResult> {
        let mut done = Vec::new();
        self.frac_cycles += rpm / 120.0 * dt;
        while self.frac_cycles >= 1.0 {
            self.frac_cycles -= 1.0;
            for c in 0..CYLINDERS {
                if self.rng.chance(self.probability(c, t)) {
                    self.window[c] += 1;
                    self.this_cycle[c] = self.this_cycle[c].saturating_add(1);
                }
            }
            self.window_cycle += 1;
            if self.window_cycle == WINDOW_CYCLES {
                let total: u32 = self.window.iter().sum();
                let failed =
                    total as f64 > EMISSION_THRESHOLD * (WINDOW_CYCLES as usize * CYLINDERS) as f64;
                for c in 0..CYLINDERS {
                    self.ewma[c] = 0.9 * self.ewma[c] + 0.1 * self.window[c] as f64;
                }
                done.push(WindowResult {
                    counts: self.window,
                    failed,
                });
                self.window = [0; CYLINDERS];
                self.window_cycle = 0;
                self.windows += 1;
            }
        }
        done
    }

    /// Service 04 resets the monitor's results.
    pub fn clear(&mut self) {
        self.this_cycle = [0; CYLINDERS];
        self.ewma = [0.0; CYLINDERS];
        self.windows = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn healthy_engine_passes_windows_misfire3_fails_on_cylinder_3() {
        let mut h = MisfireCounter::new(Scenario::Healthy, 1);
        let mut m = MisfireCounter::new(Scenario::Misfire3, 1);
        let (mut hw, mut mw) = (Vec::new(), Vec::new());
        let mut t = 0.0;
        while t < 400.0 {
            hw.extend(h.advance(t, 0.1, 2000.0));
            mw.extend(m.advance(t, 0.1, 2000.0));
            t += 0.1;
        }
        assert!(hw.len() > 10);
        assert!(hw.iter().all(|w| !w.failed));
        let late = mw.last().unwrap();
        assert!(late.failed);
        assert!(late.counts[2] > 60, "{:?}", late.counts);
        assert!(late.counts[0] < 5 && late.counts[1] < 5 && late.counts[3] < 5);
        assert!(m.this_cycle[2] > m.this_cycle[0] * 10);
        // Before the onset no window fails.
        assert!(!mw[0].failed);
    }
}
