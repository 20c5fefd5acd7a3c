//! Sequential early warning: a per-cylinder Bernoulli CUSUM on the event
//! flags of [`crate::classify`] (Page 1954; the Bernoulli form of Reynolds & Stoumbos 1999).
//!
//! Each judged event of cylinder `c` moves its statistic `S_c = max(0, S_c + x)` with
//! `x = +up` on a misfire flag and `x = -down` otherwise; an alarm is raised when `S_c >= h`.
//! With `up / down = ln(p1 / p0) / ln((1 - p0) / (1 - p1))` this is the log-likelihood-ratio
//! CUSUM of "misfire rate p1" against "false-flag rate p0", scaled to integers. Because the
//! increments are integers, `S_c` is a finite Markov chain on `0 .. h`, so the average run
//! length to an alarm for any flag rate `p` is exact ([`average_run_length`], `std`): ARL0 at
//! the healthy false-flag rate, and the detection delay at a misfire rate.
//!
//! `no_std`, no allocation; two additions and a compare per event.

/// The CUSUM's integer weights and decision interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CusumConfig {
    /// Added on a misfire flag.
    pub up: u32,
    /// Subtracted on a healthy event.
    pub down: u32,
    /// Decision interval `h`.
    pub h: u32,
}

impl CusumConfig {
    /// Weights for "rate `p1`" against "rate `p0`" (`0 < p0 < p1 < 1`) with `down = 1` and
    /// `h = misfires * up`: the number of closely spaced misfires that raise the alarm from 0.
    /// Returns `None` for rates outside that range.
    #[cfg(feature = "std")]
    pub fn for_rates(p0: f64, p1: f64, misfires: u32) -> Option<Self> {
        if !(p0 > 0.0 && p1 > p0 && p1 < 1.0) {
            return None;
        }
        let up = ((p1 / p0).ln() / ((1.0 - p0) / (1.0 - p1)).ln()).round();
        if !(1.0..=1e6).contains(&up) {
            return None;
        }
        let up = up as u32;
        Some(CusumConfig {
            up,
            down: 1,
            h: up.saturating_mul(misfires.max(1)),
        })
    }
}

impl Default for CusumConfig {
    /// `p0 = 0.001` false flags per event against `p1 = 0.04` (1 % of an engine's combustions
    /// concentrated in one of 4 cylinders): `up = 93`, `down = 1`, alarm at 4 close misfires.
    fn default() -> Self {
        CusumConfig {
            up: 93,
            down: 1,
            h: 372,
        }
    }
}

/// One CUSUM per cylinder for up to `N` cylinders.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cusum<const N: usize> {
    cfg: CusumConfig,
    cylinders: u8,
    s: [u32; N],
    alarm: u16,
    /// Events from the start (or the last reset) to each cylinder's first alarm.
    events: u32,
    first_alarm_at: [Option<u32>; N],
}

impl<const N: usize> Cusum<N> {
    /// CUSUMs at zero for `cylinders` cylinders.
    pub fn new(cylinders: u8, cfg: CusumConfig) -> Self {
        Cusum {
            cfg,
            cylinders: cylinders.clamp(1, N as u8),
            s: [0; N],
            alarm: 0,
            events: 0,
            first_alarm_at: [None; N],
        }
    }

    /// Feeds one judged event; returns true when this event raised cylinder's alarm.
    pub fn on_event(&mut self, cylinder: u8, misfire: bool) -> bool {
        let Some(ci) = usize::from(cylinder)
            .checked_sub(1)
            .filter(|&i| i < usize::from(self.cylinders))
        else {
            return false;
        };
        self.events = self.events.saturating_add(1);
        let s = &mut self.s[ci];
        *s = if misfire {
            s.saturating_add(self.cfg.up)
        } else {
            s.saturating_sub(self.cfg.down)
        };
        if *s >= self.cfg.h && self.alarm & (1 << ci) == 0 {
            self.alarm |= 1 << ci;
            self.first_alarm_at[ci] = Some(self.events);
            return true;
        }
        false
    }

    /// Bit `i` = cylinder `i + 1` alarmed (latched until [`Self::reset`]).
    pub fn alarms(&self) -> u16 {
        self.alarm
    }

    /// The statistic of cylinder `cylinder` (1-based).
    pub fn statistic(&self, cylinder: u8) -> Option<u32> {
        let i = usize::from(cylinder).checked_sub(1)?;
        (i < usize::from(self.cylinders)).then(|| self.s[i])
    }

    /// Events (all cylinders) counted until cylinder `cylinder`'s first alarm.
    pub fn alarm_event(&self, cylinder: u8) -> Option<u32> {
        let i = usize::from(cylinder).checked_sub(1)?;
        self.first_alarm_at.get(i).copied().flatten()
    }

    /// Back to zero, alarms cleared.
    pub fn reset(&mut self) {
        *self = Cusum::new(self.cylinders, self.cfg);
    }
}

/// Exact average run length (in events of one cylinder) of the integer CUSUM from `S = 0` when
/// each event is flagged independently with probability `p`: the expected absorption time of
/// the Markov chain on `0 .. h` (solved by Gaussian elimination, `h` up to a few thousand).
#[cfg(feature = "std")]
pub fn average_run_length(cfg: &CusumConfig, p: f64) -> f64 {
    extern crate std;
    use std::vec;
    let h = cfg.h.max(1) as usize;
    // L(s) - p L(s + up) - (1 - p) L(max(s - down, 0)) = 1, L(>= h) = 0.
    let mut a = vec![vec![0.0f64; h + 1]; h];
    for s in 0..h {
        a[s][s] += 1.0;
        let u = s + cfg.up as usize;
        if u < h {
            a[s][u] -= p;
        }
        let d = s.saturating_sub(cfg.down as usize);
        a[s][d] -= 1.0 - p;
        a[s][h] = 1.0;
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..h {
        let piv = (col..h)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, piv);
        let d = a[col][col];
        if d.abs() < 1e-300 {
            return f64::INFINITY;
        }
        for row in col + 1..h {
            let f = a[row][col] / d;
            if f != 0.0 {
                for k in col..=h {
                    a[row][k] -= f * a[col][k];
                }
            }
        }
    }
    let mut x = vec![0.0; h];
    for row in (0..h).rev() {
        let mut v = a[row][h];
        for k in row + 1..h {
            v -= a[row][k] * x[k];
        }
        x[row] = v / a[row][row];
    }
    x[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_close_misfires_raise_the_alarm_and_healthy_events_drain_it() {
        let mut c = Cusum::<4>::new(4, CusumConfig::default());
        for _ in 0..3 {
            assert!(!c.on_event(3, true));
        }
        assert_eq!(c.statistic(3), Some(279));
        for _ in 0..100 {
            c.on_event(3, false);
        }
        assert_eq!(c.statistic(3), Some(179));
        assert!(!c.on_event(3, true));
        assert!(!c.on_event(3, true));
        assert_eq!(c.alarms(), 0);
        assert!(c.on_event(3, true));
        assert_eq!(c.alarms(), 0b0100);
        assert_eq!(c.alarm_event(3), Some(106));
        assert!(!c.on_event(3, true), "latched: raised once");
        assert!(!c.on_event(9, true));
        c.reset();
        assert_eq!(c.alarms(), 0);
    }

    #[test]
    fn weights_follow_the_likelihood_ratio() {
        let cfg = CusumConfig::for_rates(0.001, 0.04, 4).unwrap();
        assert_eq!(cfg, CusumConfig::default());
        assert!(CusumConfig::for_rates(0.04, 0.001, 4).is_none());
    }

    #[test]
    fn run_lengths_are_exact_for_the_integer_chain() {
        // h = up: the first misfire alarms, so the ARL is the mean of a geometric: 1 / p.
        let cfg = CusumConfig {
            up: 5,
            down: 1,
            h: 5,
        };
        assert!((average_run_length(&cfg, 0.1) - 10.0).abs() < 1e-9);
        // Continuous misfire with the default: exactly 4 events.
        let d = CusumConfig::default();
        assert!((average_run_length(&d, 1.0) - 4.0).abs() < 1e-9);
        // Healthy (0.1 % false flags) runs far longer than a 4 % misfire.
        let arl0 = average_run_length(&d, 0.001);
        let arl1 = average_run_length(&d, 0.04);
        assert!(arl0 > 1e6, "{arl0}");
        assert!(arl1 < 250.0, "{arl1}");
    }
}
