//! Residuals and the state of one engine cycle: Eq 6.8 (`r = w_hat - w`) or Eq 6.18
//! (consecutive differences in firing order), then Eq 6.9 (the state is the index of the
//! largest residual component: the cylinder with the largest power loss in that cycle).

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
        c.residual = ResidualKind::ModelReference(Reference::Fixed([90, 110, 100, 80]));
        let r = residual(&c, &w, &[90, 110, 100, 80]);
        assert_eq!(r, [-10, 9, 1, 0]);
        assert_eq!(state_of(&r, 4), 1);
    }
}
