//! The engine ECU's misfire counting, fed by the crank monitor's per-cycle verdicts
//! ([`crate::crank`]). It follows the OBD-II emission misfire monitor: misfires are counted
//! per 1000-crank-revolution window (40 CFR 86.1806-05(b)(2)(ii)) and a window fails when the
//! misfire rate exceeds [`EMISSION_THRESHOLD`] of firings. A window is [`WINDOW_CYCLES`]
//! engine cycles the monitor evaluated (cycles lost to re-synchronisation do not count).

use crate::crank::CycleVerdict;
use crate::vehicle::CYLINDERS;

/// Evaluated engine cycles (two revolutions each) in one 1000-revolution window.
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

/// The ECU's misfire counters (Mode 06 MIDs A1-A5 read these).
#[derive(Clone, Debug, Default)]
pub struct MisfireCounter {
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
    /// Count one evaluated cycle; returns the window it completed, if any.
    pub fn record(&mut self, v: CycleVerdict) -> Option<WindowResult> {
        if let Some(i) = v
            .misfire
            .and_then(|c| usize::from(c).checked_sub(1))
            .filter(|&i| i < CYLINDERS)
        {
            self.window[i] += 1;
            self.this_cycle[i] = self.this_cycle[i].saturating_add(1);
        }
        self.window_cycle += 1;
        if self.window_cycle < WINDOW_CYCLES {
            return None;
        }
        let total: u32 = self.window.iter().sum();
        let failed =
            f64::from(total) > EMISSION_THRESHOLD * f64::from(WINDOW_CYCLES) * CYLINDERS as f64;
        for c in 0..CYLINDERS {
            self.ewma[c] = 0.9 * self.ewma[c] + 0.1 * f64::from(self.window[c]);
        }
        let w = WindowResult {
            counts: self.window,
            failed,
        };
        self.window = [0; CYLINDERS];
        self.window_cycle = 0;
        self.windows += 1;
        Some(w)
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

    fn v(c: Option<u8>) -> CycleVerdict {
        CycleVerdict { misfire: c }
    }

    #[test]
    fn a_window_fails_above_two_percent_of_firings() {
        let mut m = MisfireCounter::default();
        // 40 misfires in 2000 firings is exactly 2 %: passes.
        let mut done = Vec::new();
        for k in 0..WINDOW_CYCLES {
            done.extend(m.record(v((k < 40).then_some(3))));
        }
        assert_eq!(done.len(), 1);
        assert!(!done[0].failed);
        assert_eq!(done[0].counts, [0, 0, 40, 0]);
        // 41 fails.
        for k in 0..WINDOW_CYCLES {
            done.extend(m.record(v((k < 41).then_some(3))));
        }
        assert!(done[1].failed);
        assert_eq!(m.this_cycle, [0, 0, 81, 0]);
        assert!((m.ewma[2] - (0.9 * 4.0 + 4.1)).abs() < 1e-9);
        assert_eq!(m.windows, 2);
        // Out-of-range cylinders are ignored, never a panic.
        assert_eq!(m.record(v(Some(0))), None);
        assert_eq!(m.record(v(Some(9))), None);
        m.clear();
        assert_eq!((m.this_cycle, m.windows), ([0; CYLINDERS], 0));
    }
}
