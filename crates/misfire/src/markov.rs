//! The Markov counters of the thesis: one state per engine cycle (Eq 6.9), the transition
//! counts `F` (Eq 6.10 - 6.12) seeded with ones (section 7.3.1.4, Eq 7.2), the state counts and
//! the cycle counter (section 7.6.1), and the two decisions: the data-based one (largest
//! diagonal element of `F`, section 6.2.7) and a threshold on the limiting probability
//! (section 6.2.5), the latter computed in fixed point.

/// One in the Q30 fixed point of [`MarkovCounters::limiting_q30`].
pub const Q30_ONE: u32 = 1 << 30;

/// Integer Markov counters for up to `N` states (cylinders).
///
/// For `N = 4` this is 88 bytes: 16 transition counts, 4 state counts, the cycle counter
/// (all `u32`) and the previous state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MarkovCounters<const N: usize> {
    f: [[u32; N]; N],
    states: [u32; N],
    cycles: u32,
    n: u8,
    last: Option<u8>,
}

impl<const N: usize> MarkovCounters<N> {
    /// Counters for `n <= N` states; `F` seeded with ones when `seed_ones` (Eq 7.2).
    pub fn new(n: u8, seed_ones: bool) -> Self {
        let n = n.min(N as u8);
        let mut f = [[0u32; N]; N];
        if seed_ones {
            for row in f.iter_mut().take(usize::from(n)) {
                for x in row.iter_mut().take(usize::from(n)) {
                    *x = 1;
                }
            }
        }
        MarkovCounters {
            f,
            states: [0; N],
            cycles: 0,
            n,
            last: None,
        }
    }

    /// Counters with a given `F` (`n x n` top-left part used), e.g. the thesis's Eq 7.2.
    pub fn from_counts(n: u8, f: [[u32; N]; N]) -> Self {
        MarkovCounters {
            f,
            states: [0; N],
            cycles: 0,
            n: n.min(N as u8),
            last: None,
        }
    }

    /// Records the state of one cycle: `state` is a 0-based index (cylinder number - 1).
    /// Out-of-range states are ignored.
    pub fn record(&mut self, state: u8) {
        if state >= self.n {
            return;
        }
        let s = usize::from(state);
        if let Some(prev) = self.last {
            let p = usize::from(prev);
            self.f[p][s] = self.f[p][s].saturating_add(1);
        }
        self.states[s] = self.states[s].saturating_add(1);
        self.cycles = self.cycles.saturating_add(1);
        self.last = Some(state);
    }

    /// Forget the previous state (after a sync or phase loss the next cycle does not follow
    /// the last one).
    pub fn break_chain(&mut self) {
        self.last = None;
    }

    /// Number of states.
    pub fn states_len(&self) -> u8 {
        self.n
    }

    /// The transition counts `F` (only the `n x n` top-left part is meaningful).
    pub fn transition_counts(&self) -> &[[u32; N]; N] {
        &self.f
    }

    /// How many cycles ended in each state.
    pub fn state_counts(&self) -> &[u32; N] {
        &self.states
    }

    /// Cycles recorded.
    pub fn cycles(&self) -> u32 {
        self.cycles
    }

    /// The previous cycle's state.
    pub fn last_state(&self) -> Option<u8> {
        self.last
    }

    /// Section 6.2.7: the 0-based index of the largest diagonal element of `F`, or `None` on
    /// a tie for the largest (e.g. before any repeated state).
    pub fn largest_diagonal(&self) -> Option<u8> {
        let n = usize::from(self.n);
        let mut best: Option<(usize, u32)> = None;
        let mut tie = false;
        for i in 0..n {
            let v = self.f[i][i];
            match best {
                None => best = Some((i, v)),
                Some((_, b)) if v > b => {
                    best = Some((i, v));
                    tie = false;
                }
                Some((_, b)) if v == b => tie = true,
                _ => {}
            }
        }
        match best {
            Some((i, _)) if !tie => Some(i as u8),
            _ => None,
        }
    }

    /// The limiting distribution (Eq 6.17, `pi = pi P`) in Q30 fixed point, by power
    /// iteration of the lazy chain `(I + P) / 2` from the uniform start, at most `max_iters`
    /// steps (stops earlier when nothing changes). The lazy chain has the same stationary
    /// distribution as `P` and converges even when `P` is periodic; a zero row of `F` is
    /// treated as uniform. With `F` seeded with ones the chain is irreducible and the result
    /// is the unique `pi` to within about `N / (1 - |lambda_2|)` units of 2^-30.
    ///
    /// Cost: `P` is formed once per call in Q32 (one 64-bit reciprocal per row, then
    /// multiplies and shifts), so each iteration is `N^2` 32 x 32 -> 64-bit multiplies and
    /// shifts, no division.
    pub fn limiting_q30(&self, max_iters: u32) -> [u32; N] {
        let n = usize::from(self.n);
        if n == 0 {
            return [0; N];
        }
        // P in Q32 (p_ij <= 2^32), from one reciprocal 2^63 / row_i per row.
        let mut p = [[0u64; N]; N];
        for i in 0..n {
            let row: u64 = self.f[i][..n].iter().map(|&x| u64::from(x)).sum();
            if row == 0 {
                let u = (1u64 << 32) / n as u64;
                for x in p[i].iter_mut().take(n) {
                    *x = u;
                }
                continue;
            }
            // recip = 2^63 / row (<= 2^63); p = f * recip / 2^31, with f <= row so p <= 2^32.
            let recip = (1u64 << 63) / row;
            for j in 0..n {
                let prod = u128::from(self.f[i][j]) * u128::from(recip);
                p[i][j] = (prod >> 31) as u64;
            }
        }
        let mut pi = [0u64; N];
        for x in pi.iter_mut().take(n) {
            *x = u64::from(Q30_ONE) / n as u64;
        }
        let target = u64::from(Q30_ONE);
        for _ in 0..max_iters {
            let mut next = [0u64; N];
            for i in 0..n {
                let half = pi[i] >> 1;
                next[i] += pi[i] - half;
                // half < 2^30 and p_ij <= 2^32: the product fits in 64 bits.
                for j in 0..n {
                    next[j] += (half * p[i][j]) >> 32;
                }
            }
            // Renormalise the truncation loss onto the largest component.
            let mut sum = 0u64;
            let mut k = 0;
            for j in 0..n {
                sum += next[j];
                if next[j] > next[k] {
                    k = j;
                }
            }
            if sum < target {
                next[k] += target - sum;
            }
            if next == pi {
                break;
            }
            pi = next;
        }
        let mut out = [0u32; N];
        for i in 0..n {
            out[i] = pi[i].min(u64::from(Q30_ONE)) as u32;
        }
        out
    }

    /// Section 6.2.5: bit `i` set when the limiting probability of state `i` exceeds
    /// `threshold_q30` (a threshold between `1/N` and 1 in Q30).
    pub fn threshold_decision(&self, threshold_q30: u32, max_iters: u32) -> u16 {
        let pi = self.limiting_q30(max_iters);
        let mut mask = 0u16;
        for (i, &p) in pi.iter().enumerate().take(usize::from(self.n)) {
            if p > threshold_q30 {
                mask |= 1 << i;
            }
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(x: u32) -> f64 {
        f64::from(x) / f64::from(Q30_ONE)
    }

    #[test]
    fn thesis_eq_7_2_in_fixed_point() {
        let m = MarkovCounters::<4>::from_counts(
            4,
            [[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 36, 2], [1, 1, 2, 10]],
        );
        let pi = m.limiting_q30(10_000);
        let want = [0.0645, 0.0645, 0.6452, 0.2258];
        for i in 0..4 {
            assert!((q(pi[i]) - want[i]).abs() < 5e-4, "{i}: {}", q(pi[i]));
        }
        assert_eq!(m.largest_diagonal(), Some(2));
        assert_eq!(
            m.threshold_decision(Q30_ONE / 4 + Q30_ONE / 10, 10_000),
            0b0100
        );
    }

    #[test]
    fn thesis_eq_7_5_in_fixed_point() {
        let m = MarkovCounters::<4>::from_counts(
            4,
            [
                [294, 10, 6, 3],
                [11, 76, 9, 5],
                [5, 12, 105, 4],
                [2, 4, 6, 40],
            ],
        );
        let pi = m.limiting_q30(10_000);
        let want = [0.5167, 0.1777, 0.2163, 0.0893];
        for i in 0..4 {
            assert!((q(pi[i]) - want[i]).abs() < 5e-4, "{i}: {}", q(pi[i]));
        }
        assert_eq!(m.largest_diagonal(), Some(0));
    }

    #[test]
    fn counting_is_ones_seeded() {
        let mut m = MarkovCounters::<4>::new(4, true);
        assert_eq!(m.largest_diagonal(), None);
        for s in [2, 2, 2, 1, 2] {
            m.record(s);
        }
        m.record(9); // ignored
        assert_eq!(m.cycles(), 5);
        assert_eq!(m.state_counts(), &[0, 1, 4, 0]);
        assert_eq!(m.transition_counts()[2][2], 3);
        assert_eq!(m.transition_counts()[2][1], 2);
        assert_eq!(m.transition_counts()[1][2], 2);
        assert_eq!(m.largest_diagonal(), Some(2));
    }

    #[test]
    fn size_of_counters_for_four_cylinders() {
        let size = core::mem::size_of::<MarkovCounters<4>>();
        extern crate std;
        std::println!("size_of MarkovCounters<4> = {size} bytes (thesis: 25 words)");
        assert!(size <= 128, "{size}");
    }

    #[test]
    fn zero_rows_and_periodic_chains_do_not_break_the_fixed_point() {
        // A periodic two-cycle 0 -> 1 -> 0 with a zero row for state 2.
        let m = MarkovCounters::<3>::from_counts(3, [[0, 5, 0], [5, 0, 0], [0, 0, 0]]);
        let pi = m.limiting_q30(100_000);
        let s: u64 = pi.iter().map(|&x| u64::from(x)).sum();
        assert!((s as i64 - i64::from(Q30_ONE)).abs() <= 3);
        assert!((q(pi[0]) - 0.5).abs() < 1e-3 && (q(pi[1]) - 0.5).abs() < 1e-3);
    }
}
