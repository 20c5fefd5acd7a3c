//! Residuals and the state of one engine cycle: Eq 6.8 (`r = w_hat - w`) or Eq 6.18
//! (consecutive differences in firing order), or the trend-free loss
//! ([`ResidualKind::TrendFree`], [`energy_loss`]), then Eq 6.9 (the state is the index of the
//! largest residual component: the cylinder with the largest power loss in that cycle).
//!
//! Why a trend-free state: "the weakest stroke of the cycle" by level (Eq 6.8) favours the
//! first and last strokes whenever the crank speed drifts within the cycle (combustion
//! variation makes the speed a random walk, a load answers late, the driver accelerates), and
//! Eq 6.18's differences wrap around from the cycle's last stroke to its first, which measures
//! the drift over the whole cycle on one cylinder. The trend-free loss compares each stroke
//! with the stroke just before it in firing order (the last stroke of the previous cycle for
//! the first one), by the change of the crank's kinetic energy `J w^2 / 2` between their
//! windows: a constant net torque changes `w^2` by the same amount over every window of the
//! same angle, so an acceleration or deceleration moves every cylinder's loss alike and the
//! argmax does not depend on it, and a random walk's increments are independent of the
//! stroke's place in the cycle.

use crate::config::{MonitorConfig, ResidualKind};

/// Residual vector of one cycle, indexed by cylinder number - 1 (mdeg/s, positive = that
/// cylinder lost speed). `w` and `reference` are indexed by cylinder number - 1 too.
pub fn residual<const N: usize>(
    cfg: &MonitorConfig<N>,
    w: &[u32; N],
    reference: &[u32; N],
) -> [i64; N] {
    let n = usize::from(cfg.cylinders).min(N);
    let mut r = [0i64; N];
    match cfg.residual {
        ResidualKind::ModelReference(crate::config::Reference::Uniform) => {
            let mean = if n == 0 {
                0
            } else {
                w[..n].iter().map(|&x| i64::from(x)).sum::<i64>() / n as i64
            };
            for c in 0..n {
                r[c] = mean - i64::from(w[c]);
            }
        }
        ResidualKind::ModelReference(_) => {
            for c in 0..n {
                r[c] = i64::from(reference[c]) - i64::from(w[c]);
            }
        }
        ResidualKind::TrendFree => {
            // Without the stroke before the cycle, the cycle's own last stroke stands in for
            // it; the monitor passes the real one to [`trend_free`].
            if n > 0 {
                let last = usize::from(cfg.firing_order[n - 1]).saturating_sub(1);
                r = trend_free(cfg, w[last.min(N - 1)], w);
            }
        }
        ResidualKind::ConsecutiveDifference => {
            for k in 0..n {
                let prev = usize::from(cfg.firing_order[(k + n - 1) % n]).saturating_sub(1);
                let this = usize::from(cfg.firing_order[k]).saturating_sub(1);
                if prev < N && this < N {
                    r[this] = i64::from(w[prev]) - i64::from(w[this]);
                }
            }
        }
    }
    r
}

/// The trend-free loss of a stroke (mdeg/s, positive = lost speed): the kinetic-energy change
/// from the previous stroke's window to this one, `(w_prev^2 - w^2) / (2 w_mean)`, i.e. the
/// speed difference `w_prev - w` weighted by `(w_prev + w) / (2 w_mean)` so that strokes of one
/// cycle compare on one energy scale. `w_mean` is the cycle's mean segment speed. Integer:
/// two 32 x 32 -> 64-bit multiplies and one 64-bit division (on the 32-bit hardware divide:
/// `crate::fastdiv`).
pub fn energy_loss(w_prev: u32, w: u32, w_mean: u32) -> i64 {
    // Speeds above i32::MAX mdeg/s (358 000 rpm) are not an engine's; clamped, the product
    // fits in 64 bits.
    let a = i64::from(w_prev.min(i32::MAX as u32));
    let b = i64::from(w.min(i32::MAX as u32));
    let num = (a - b) * (a + b);
    crate::fastdiv::div_i64(num, 2 * i64::from(w_mean.max(1)))
}

/// The trend-free residual of one cycle ([`ResidualKind::TrendFree`]): each cylinder's
/// [`energy_loss`] from the stroke before it in firing order; `before` is the (corrected)
/// segment speed of the stroke that preceded the cycle's first one (the previous cycle's last
/// stroke), `seg` the cycle's corrected segment speeds by cylinder number - 1.
pub fn trend_free<const N: usize>(cfg: &MonitorConfig<N>, before: u32, seg: &[u32; N]) -> [i64; N] {
    let n = usize::from(cfg.cylinders).min(N);
    let mut r = [0i64; N];
    if n == 0 {
        return r;
    }
    let sum = seg[..n].iter().map(|&x| u64::from(x)).sum::<u64>();
    let mean = crate::fastdiv::div_u64_u32(sum, n as u32) as u32;
    let mut prev = before;
    for k in 0..n {
        let this = usize::from(cfg.firing_order[k]).saturating_sub(1);
        if this < N {
            r[this] = energy_loss(prev, seg[this], mean);
            prev = seg[this];
        }
    }
    r
}

/// Eq 6.9: the 0-based index of the largest residual (the first one on a tie).
pub fn state_of<const N: usize>(r: &[i64; N], n: usize) -> u8 {
    let mut best = 0;
    for c in 1..n.min(N) {
        if r[c] > r[best] {
            best = c;
        }
    }
    best as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Reference, ResidualKind};
    use crate::wheel::Wheel;

    #[test]
    fn the_energy_loss_is_the_speed_drop_at_the_mean_speed() {
        assert_eq!(energy_loss(1000, 900, 950), 100);
        assert_eq!(energy_loss(900, 1000, 950), -100);
        assert_eq!(energy_loss(0, 0, 0), 0);
        let big = i64::from(i32::MAX);
        assert_eq!(energy_loss(u32::MAX, 0, 1), big * big / 2);
    }

    #[test]
    fn both_residuals_name_the_weak_cylinder() {
        let base = MonitorConfig::<4>::new(4, Wheel::W36_1, 0).with_firing_order(&[1, 3, 4, 2]);
        // Cylinder 4 (firing position 2) lost speed.
        let w = [100, 101, 99, 80];
        let r = residual(&base, &w, &[0; 4]);
        assert_eq!(state_of(&r, 4), 3);
        let mut c = base;
        c.residual = ResidualKind::ConsecutiveDifference;
        let r = residual(&c, &w, &[0; 4]);
        // Cylinder 4 follows cylinder 3 in firing order: d = w3 - w4 = 19.
        assert_eq!(r[3], 19);
        // Cylinder 2 follows 4: d = 80 - 101.
        assert_eq!(r[1], -21);
        // Cylinder 1 follows 2 (wrap-around, Eq 6.18's w_4 - w_1).
        assert_eq!(r[0], 1);
        assert_eq!(state_of(&r, 4), 3);
        // The trend-free loss: cylinder 4 (after 3 in firing order) lost 19 of ~95.
        c.residual = ResidualKind::TrendFree;
        let r = trend_free(&c, 101, &w);
        assert_eq!(state_of(&r, 4), 3);
        assert_eq!(r[0], 1);
        // A constant net torque (w^2 rising by the same step every window, here 2 % per
        // stroke at 1000 rpm) gives every cylinder the same loss: the ramp names nobody.
        let speed = |k: u32| (6.0e6 * (1.0 + 0.02 * f64::from(k)).sqrt()) as u32;
        // Firing order 1-3-4-2: cylinder 1 fires first, then 3, 4, 2.
        let ramp = [speed(1), speed(4), speed(2), speed(3)];
        let r = trend_free(&c, speed(0), &ramp);
        let (lo, hi) = (r[..4].iter().min().unwrap(), r[..4].iter().max().unwrap());
        assert!(*hi < 0 && hi - lo <= 2, "{r:?}");
        c.residual = ResidualKind::ModelReference(Reference::Fixed([90, 110, 100, 80]));
        let r = residual(&c, &w, &[90, 110, 100, 80]);
        assert_eq!(r, [-10, 9, 1, 0]);
        assert_eq!(state_of(&r, 4), 1);
    }
}
