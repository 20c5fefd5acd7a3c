//! A small deterministic tooth-event generator for the tests and the benchmark (not the
//! engine simulator): crank speed from an energy balance per small angle step, each
//! cylinder's combustion a half-sine torque pulse over its power stroke with a per-cylinder
//! gain (0 = misfire), a constant load that balances the nominal gains, optional per-cycle
//! gain noise and random misfire, cam edge 10 degrees before cycle angle 0, igniter pulses
//! 10 degrees before each firing TDC.
#![allow(dead_code)]

use misfire::{Channel, ToothEvent, Wheel};

pub struct Synth {
    pub wheel: Wheel,
    pub cylinders: usize,
    pub firing_order: Vec<u8>,
    pub tdc_offset_deg: f64,
    pub rpm: f64,
    /// Nominal combustion gain per cylinder (by cylinder number - 1).
    pub gains: Vec<f64>,
    /// Probability per cylinder that a combustion is missing.
    pub misfire_prob: Vec<f64>,
    /// Relative speed fluctuation of one stroke (0.02 = 2 %).
    pub fluctuation: f64,
    /// Standard deviation of the per-event gain noise (fraction).
    pub noise: f64,
    pub cam: bool,
    pub ign: bool,
    pub seed: u64,
    /// Uniform timing jitter of every edge, +- this many ns (measurement noise, no drift).
    pub jitter_ns: f64,
    /// Load increase per relative speed excess (a governor; 0 = none).
    pub governor: f64,
}

impl Synth {
    pub fn new(cylinders: usize, firing_order: &[u8], wheel: Wheel, rpm: f64) -> Self {
        Synth {
            wheel,
            cylinders,
            firing_order: firing_order.to_vec(),
            tdc_offset_deg: 90.0,
            rpm,
            gains: vec![1.0; cylinders],
            misfire_prob: vec![0.0; cylinders],
            fluctuation: 0.02,
            noise: 0.01,
            cam: true,
            ign: false,
            seed: 1,
            governor: 2.0,
            jitter_ns: 3000.0,
        }
    }

    fn rand(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64)
    }

    pub fn generate(&self, cycles: usize) -> Vec<ToothEvent> {
        let n = self.cylinders;
        let w_deg = 720.0 / n as f64;
        let mut rng = self.seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
        // Events of one cycle by cycle angle.
        let mut marks: Vec<(f64, Channel)> = Vec::new();
        for rev in 0..2 {
            for i in 0..self.wheel.teeth() {
                let a = f64::from(self.wheel.tooth_angle_mdeg(i).unwrap()) / 1000.0;
                marks.push((a + 360.0 * rev as f64, Channel::Crank));
            }
        }
        if self.cam {
            marks.push((710.0, Channel::Cam));
        }
        if self.ign {
            for (k, &c) in self.firing_order.iter().enumerate() {
                let a = (self.tdc_offset_deg + k as f64 * w_deg - 10.0).rem_euclid(720.0);
                marks.push((a, Channel::Ignition(c)));
            }
        }
        marks.sort_by(|a, b| a.0.total_cmp(&b.0));
        let w0 = self.rpm * 6.0; // deg/s
        let mean_gain: f64 = self.gains.iter().sum::<f64>() / n as f64;
        let mut e = 0.5 * w0 * w0; // energy per unit inertia, (deg/s)^2 / 2
        let mut t = 1.0e-3; // s
        let mut theta = 0.0f64; // cycle angle
        let mut out = Vec::with_capacity(cycles * marks.len());
        let step = 0.5f64;
        let mut gain_now = vec![0.0; n];
        let mut last_k = usize::MAX;
        for _cycle in 0..cycles {
            for &(a, ch) in &marks {
                while theta < a {
                    let d = step.min(a - theta);
                    let mid = theta + d / 2.0;
                    let rel = (mid - self.tdc_offset_deg).rem_euclid(720.0);
                    let k = ((rel / w_deg) as usize).min(n - 1);
                    let phase = (rel - k as f64 * w_deg) / w_deg;
                    let cyl = usize::from(self.firing_order[k]) - 1;
                    if k != last_k {
                        // A new combustion: its gain, noise and misfire drawn at its TDC.
                        last_k = k;
                        let mut g = self.gains[cyl]
                            * (1.0 + self.noise * (Self::rand(&mut rng) - 0.5) * 12f64.sqrt());
                        if Self::rand(&mut rng) < self.misfire_prob[cyl] {
                            g = 0.0;
                        }
                        gain_now[cyl] = g;
                    }
                    let w = (2.0 * e).sqrt();
                    // Load with a speed governor (keeps the mean speed, no drift).
                    let load = mean_gain + self.governor * (w / w0 - 1.0);
                    let torque = gain_now[cyl] * std::f64::consts::PI / 2.0
                        * (std::f64::consts::PI * phase).sin()
                        - load;
                    t += d / w;
                    e += w0 * w0 * self.fluctuation * torque * d / w_deg;
                    e = e.max(0.02 * w0 * w0);
                    theta += d;
                }
                let j = if ch == Channel::Crank {
                    (Self::rand(&mut rng) - 0.5) * 2.0 * self.jitter_ns
                } else {
                    0.0
                };
                out.push(ToothEvent {
                    time_ns: (t * 1e9 + j) as u64,
                    channel: ch,
                });
            }
            // Next cycle: angles restart at 0.
            theta -= 720.0;
        }
        out
    }
}
