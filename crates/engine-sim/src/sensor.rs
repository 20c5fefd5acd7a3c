//! The crank and cam sensing chain: tone-wheel tooth positions with a fixed per-tooth
//! angular spacing error, and a capture timer with jitter and quantisation (thesis
//! section 7.2 samples at 50 kS/s, i.e. a 20 us quantum; input-capture timers do 0.5 us).

use misfire::Wheel;

use crate::rng::{Rng, Stream};

/// Sensor and timer imperfections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorParams {
    /// Standard deviation of the fixed angular error of each tooth, degrees (e.g. 0.05).
    pub spacing_error_sd_deg: f64,
    /// Timer quantum in nanoseconds: edge times are rounded to a multiple of it (500 =
    /// 0.5 us; 20 000 = the thesis's 50 kS/s DAQ). 0 or 1 means nanosecond resolution.
    pub quantum_ns: u64,
    /// Standard deviation of the timer jitter added before quantisation, nanoseconds.
    pub jitter_sd_ns: f64,
}

impl Default for SensorParams {
    /// 0.05 degree spacing error, 0.5 us quantum, 0.1 us jitter.
    fn default() -> Self {
        SensorParams {
            spacing_error_sd_deg: 0.05,
            quantum_ns: 500,
            jitter_sd_ns: 100.0,
        }
    }
}

impl SensorParams {
    /// A perfect sensor: exact tooth positions, nanosecond timer, no jitter.
    pub const fn ideal() -> Self {
        SensorParams {
            spacing_error_sd_deg: 0.0,
            quantum_ns: 1,
            jitter_sd_ns: 0.0,
        }
    }
}

/// Actual angles of the teeth of a wheel: nominal angle plus a fixed random error.
#[derive(Clone, Debug)]
pub struct ToneWheel {
    /// Actual crank angle of tooth `i` in degrees (nominal + error), `i < wheel.teeth()`.
    pub angles_deg: Vec<f64>,
    /// The error of tooth `i` in degrees.
    pub errors_deg: Vec<f64>,
}

impl ToneWheel {
    /// Draws the spacing errors of `wheel` from the run's seed.
    pub fn new(wheel: Wheel, spacing_error_sd_deg: f64, seed: u64) -> Self {
        let mut rng = Rng::new(seed, Stream::Spacing);
        let n = wheel.teeth();
        let mut angles_deg = Vec::with_capacity(usize::from(n));
        let mut errors_deg = Vec::with_capacity(usize::from(n));
        for i in 0..n {
            let nominal = f64::from(wheel.tooth_angle_mdeg(i).unwrap_or(0)) / 1000.0;
            let e = spacing_error_sd_deg * rng.normal();
            angles_deg.push(nominal + e);
            errors_deg.push(e);
        }
        ToneWheel {
            angles_deg,
            errors_deg,
        }
    }
}

/// The capture timer: adds jitter, quantises, and keeps the stream non-decreasing.
#[derive(Clone, Debug)]
pub struct CaptureTimer {
    params: SensorParams,
    rng: Rng,
    last_ns: u64,
}

impl CaptureTimer {
    /// A timer with `params`, its jitter drawn from the run's seed.
    pub fn new(params: SensorParams, seed: u64) -> Self {
        CaptureTimer {
            params,
            rng: Rng::new(seed, Stream::Jitter),
            last_ns: 0,
        }
    }

    /// The captured time (ns) of an edge that truly happened at `true_ns`.
    pub fn capture(&mut self, true_ns: f64) -> u64 {
        let jittered = true_ns + self.params.jitter_sd_ns * self.rng.normal();
        let q = self.params.quantum_ns.max(1) as f64;
        let t = ((jittered / q).round() * q).max(0.0) as u64;
        let t = t.max(self.last_ns);
        self.last_ns = t;
        t
    }
}
