//! The simulated crank's mean speed ([`crate::crank`]): the car model's rpm (which steps at a
//! gear change and jitters at idle) through a critically damped second-order lag, two
//! first-order stages of [`STAGE_TAU_S`] each. The crankshaft's inertia does not let the
//! speed jump; the second stage also keeps its *rate* of change continuous, so a gear change
//! starts a deceleration smoothly instead of with a kink in one stroke (a kink reads as one
//! slow stroke, i.e. a misfire, to a stroke-by-stroke classifier).

/// Time constant of each of the two stages, s (10 - 90 % of a step in about 1.7 s;
/// engine-sim's own slow pole is about 0.19 s at 1500 rpm).
pub const STAGE_TAU_S: f64 = 0.5;

/// Steps [`CrankSpeed::integral`] splits an interval into.
const INTEGRAL_STEPS: u32 = 16;

/// The lag's state: its first stage and its output, rpm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrankSpeed {
    stage: f64,
    mean: f64,
}

impl CrankSpeed {
    /// At rest at `rpm` (both stages there).
    pub fn new(rpm: f64) -> Self {
        CrankSpeed {
            stage: rpm,
            mean: rpm,
        }
    }

    /// The mean crank speed now, rpm.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// Follow `target` rpm for `h` s: the exact solution of the two stages for a constant
    /// target (so any split of an interval gives the same result), stable for any `h >= 0`.
    pub fn step(&mut self, target: f64, h: f64) {
        let x = h.max(0.0) / STAGE_TAU_S;
        let e = (-x).exp();
        let (d1, d2) = (self.stage - target, self.mean - target);
        self.stage = target + d1 * e;
        self.mean = target + (d2 + d1 * x) * e;
    }

    /// The integral of the mean speed over the next `dt` s following `target`, rpm x s,
    /// without changing the state (midpoint rule over [`INTEGRAL_STEPS`] steps).
    pub fn integral(&self, target: f64, dt: f64) -> f64 {
        let mut s = *self;
        let h = dt / f64::from(INTEGRAL_STEPS);
        let mut sum = 0.0;
        for _ in 0..INTEGRAL_STEPS {
            let before = s.mean;
            s.step(target, h);
            sum += 0.5 * (before + s.mean) * h;
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_is_followed_without_a_jump_in_speed_or_rate() {
        let mut s = CrankSpeed::new(2000.0);
        let mut prev = s.mean();
        let mut prev_rate = 0.0;
        let h = 0.001;
        let mut worst_jerk = 0.0f64;
        for _ in 0..5000 {
            s.step(1300.0, h);
            let rate = (s.mean() - prev) / h;
            worst_jerk = worst_jerk.max((rate - prev_rate).abs());
            prev = s.mean();
            prev_rate = rate;
        }
        // The rate starts at 0 and changes by at most a few rpm/s per ms.
        assert!(worst_jerk < 3.0, "{worst_jerk}");
        assert!((s.mean() - 1300.0).abs() < 1.0, "{}", s.mean());
    }

    #[test]
    fn the_integral_matches_stepping_and_a_constant_speed() {
        let s = CrankSpeed::new(800.0);
        assert!((s.integral(800.0, 2.0) - 1600.0).abs() < 1e-9);
        let mut fine = s;
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let before = fine.mean();
            fine.step(1600.0, 1e-4);
            sum += 0.5 * (before + fine.mean()) * 1e-4;
        }
        let coarse = s.integral(1600.0, 1.0);
        assert!((coarse - sum).abs() < 0.01 * sum, "{coarse} {sum}");
        // Any interval, even a huge one, is finite and bounded by the two speeds.
        let long = s.integral(560.0, 240.0);
        assert!(long > 560.0 * 240.0 && long < 800.0 * 240.0, "{long}");
    }
}
