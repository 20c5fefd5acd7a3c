//! The switched linear engine model of thesis chapter 5 run in the crank-angle domain, with
//! its output mapped onto crank speed and sampled by a tone wheel.
//!
//! * One subsystem per cylinder, all with Eq 5.16 `m v'' + k2 v' + k3 v = u`, where
//!   `u = gain * (gamma eta / x_t) P` during a pulse of `pulse_deg` after that cylinder's
//!   firing TDC and 0 otherwise (section 5.2.2.2).
//! * The active subsystem switches every `720 / N` degrees in firing order (Eq 5.2); the
//!   state `(v, v')` at the switch is the next subsystem's initial condition (the map `phi`
//!   of section 5.2.1 is the identity).
//! * Mapping onto crank speed: `w(t) = w_mean + s (v(t) - v_bar) + noise(t)`, where `v_bar`
//!   is the healthy engine's mean model output at this operating point and `s` (rad/s per
//!   model unit) is chosen once so that the healthy, noise-free peak-to-peak fluctuation at
//!   the reference point (800 rpm, load 1) is `fluctuation_pp` of the mean speed. So a
//!   healthy engine runs at exactly the requested mean rpm, a misfire lowers the speed
//!   through the model (the thesis's Lemma 4), and the fluctuation shrinks with speed as the
//!   model says (`k3 = w^2`, Eq 5.22).
//! * The crank angle is integrated from `w` together with the model (RK4 in angle, steps of
//!   at most `max_step_deg`, exact at every TDC and pulse end); tooth, cam and igniter edge
//!   times are interpolated with cubic Hermite polynomials in angle (`dt/dtheta = 1/w`).
//!
//! With [`crate::Dynamics::TorqueBalance`] the same machinery (angle-domain RK4, boundaries,
//! edge interpolation, sensors, faults, noise, governor, seeds) integrates the physical
//! torque balance instead of Eq 5.16 (the module `engine/torque_balance.rs`; the model is
//! described in [`crate::torque`] and `docs/engine-sim.md`).

mod torque_balance;

pub use torque_balance::OperatingPoint;

use misfire::{Channel, ToothEvent};

use crate::config::{ConfigError, CylinderFault, EngineConfig, NoiseParams};
use crate::dynamics::Dynamics;
use crate::params::rad_s_from_rpm;
use crate::rng::{Rng, Stream};
use crate::sensor::{CaptureTimer, SensorParams, ToneWheel};

const DEG: f64 = core::f64::consts::PI / 180.0;

/// The ground truth of one combustion event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CombustionEvent {
    /// Engine cycle of the event: cycle 0 starts at the first reference tooth after the first
    /// cam edge; the stroke running when the simulation starts belongs to cycle -1.
    pub cycle: i64,
    /// Cylinder number, 1-based.
    pub cylinder: u8,
    /// True time of the cylinder's firing TDC in nanoseconds, in the tooth events' time base
    /// (not quantised).
    pub tdc_time_ns: u64,
    /// Whether this combustion misfired (input gain 0).
    pub misfire: bool,
    /// The input gain actually applied (0 for a misfire; cylinder gain times the
    /// cycle-to-cycle variation otherwise).
    pub gain: f64,
    /// True crank speed at the TDC in rad/s (the speed the edge times follow, additive speed
    /// noise included). With the torque-balance dynamics the crank's kinetic energy there
    /// is `J_tdc w^2 / 2` ([`OperatingPoint::inertia_at_tdc_kg_m2`]).
    pub tdc_speed_rad_s: f64,
}

/// What one simulation produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimOutput {
    /// Crank, cam and igniter edges in time order (captured times: jitter and quantisation
    /// applied, non-decreasing).
    pub events: Vec<ToothEvent>,
    /// Ground truth, one entry per combustion event, in time order.
    pub combustions: Vec<CombustionEvent>,
}

/// How the model's output was mapped onto crank speed (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Requested mean crank speed, rad/s.
    pub mean_rad_s: f64,
    /// `s`: rad/s of crank speed per unit of the model's `v` (0 with the torque balance,
    /// which has no such scale).
    pub scale: f64,
    /// `v_bar`: the healthy model's mean output at this operating point (0 with the torque
    /// balance).
    pub model_mean: f64,
    /// Healthy, noise-free peak-to-peak crank-speed fluctuation at this operating point,
    /// rad/s.
    pub healthy_pp_rad_s: f64,
    /// Standard deviation of the additive speed noise, rad/s.
    pub noise_sd_rad_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mark {
    Tooth,
    Cam,
    Ignition(u8),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Boundary {
    Tdc(usize),
    PulseEnd(usize),
}

/// Running statistics of `v` (used to calibrate).
#[derive(Clone, Copy, Debug)]
struct Stats {
    min: f64,
    max: f64,
    integral: f64,
    span: f64,
}

/// A pointer into a list of per-cycle angles, repeated every 720 degrees.
#[derive(Clone, Copy, Debug)]
struct Cursor {
    cycle: i64,
    index: usize,
}

impl Cursor {
    /// The first entry of `angles` strictly after (or, if `inclusive`, at) unwrapped angle
    /// `theta`.
    fn after(angles: &[f64], theta: f64, inclusive: bool) -> Cursor {
        let cycle = (theta / 720.0).floor() as i64;
        let local = theta - cycle as f64 * 720.0;
        let index = angles
            .iter()
            .position(|&a| if inclusive { a >= local } else { a > local });
        match index {
            Some(index) => Cursor { cycle, index },
            None => Cursor {
                cycle: cycle + 1,
                index: 0,
            },
        }
    }

    fn angle(&self, angles: &[f64]) -> f64 {
        self.cycle as f64 * 720.0 + angles[self.index]
    }

    fn advance(&mut self, len: usize) {
        self.index += 1;
        if self.index == len {
            self.index = 0;
            self.cycle += 1;
        }
    }
}

/// The hybrid engine model with its sensors; produces tooth events cycle by cycle.
#[derive(Clone, Debug)]
pub struct Simulator {
    cfg: EngineConfig,
    // Eq 5.16 at this operating point.
    m: f64,
    k2: f64,
    k3: f64,
    amplitude: f64,
    mean_input: f64,
    calibration: Calibration,
    emit: bool,
    wheel: ToneWheel,
    // Per-cycle angle tables, sorted, in [0, 720).
    mark_angles: Vec<f64>,
    marks: Vec<Mark>,
    bound_angles: Vec<f64>,
    bounds: Vec<Boundary>,
    mark_cursor: Cursor,
    bound_cursor: Cursor,
    // State.
    theta: f64,
    v: f64,
    a: f64,
    t: f64,
    pulse_on: bool,
    active: usize,
    event_gain: f64,
    rough: f64,
    noise: f64,
    governor: f64,
    governor_gain: f64,
    last_cycle_t: Option<f64>,
    end_theta: f64,
    stats: Option<Stats>,
    // Random streams and sensor.
    rng_noise: Rng,
    rng_misfire: Rng,
    rng_cycle: Rng,
    rng_road: Rng,
    timer: CaptureTimer,
    // The torque-balance dynamics' state; `None` runs the thesis model.
    tb: Option<torque_balance::TbState>,
}

impl Simulator {
    /// Validates `cfg`, calibrates the speed mapping and places the engine in its healthy
    /// steady state just before the first cam edge.
    pub fn new(cfg: EngineConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        if let Dynamics::TorqueBalance(params) = cfg.dynamics {
            return torque_balance::new(cfg, params);
        }
        let w = rad_s_from_rpm(cfg.rpm);
        let w_ref = rad_s_from_rpm(cfg.reference_rpm);
        let reference = calibrate(&cfg, cfg.reference_rpm, 1.0, None, None);
        let open_loop = calibrate(&cfg, cfg.rpm, cfg.load, None, None);
        if !(reference.pp.is_finite()
            && reference.pp > 0.0
            && open_loop.pp.is_finite()
            && open_loop.mean.is_finite())
        {
            return Err(ConfigError::OutOfRange {
                field: "model parameters",
                range: "such that the model fluctuates (finite, non-zero response)",
            });
        }
        let scale = cfg.fluctuation_pp * w_ref / reference.pp;
        let healthy_pp = scale * open_loop.pp;
        let mut calibration = Calibration {
            mean_rad_s: w,
            scale,
            model_mean: open_loop.mean,
            healthy_pp_rad_s: healthy_pp,
            noise_sd_rad_s: cfg.noise.speed_noise * healthy_pp,
        };
        // With the speed feedback on, the time-mean of v moves a little; iterate v_bar to the
        // fixed point where the healthy engine's time-mean speed is exactly `w`.
        let mut state = (open_loop.v_end, open_loop.a_end);
        for _ in 0..8 {
            let r = calibrate(&cfg, cfg.rpm, cfg.load, Some(calibration), Some(state));
            let err = r.mean - calibration.model_mean;
            calibration.model_mean = r.mean;
            state = (r.v_end, r.a_end);
            if (err * scale).abs() < 1e-9 * w {
                break;
            }
        }
        let (v0, a0) = state;
        let mut sim = Simulator::build(cfg, calibration, true);
        sim.v = v0;
        sim.a = a0;
        Ok(sim)
    }

    fn build(cfg: EngineConfig, calibration: Calibration, emit: bool) -> Self {
        let w = rad_s_from_rpm(cfg.rpm);
        let n = cfg.cylinders();
        let amplitude = cfg.model.input_amplitude(cfg.load);
        let wheel = ToneWheel::new(cfg.wheel, cfg.sensor.spacing_error_sd_deg, cfg.seed);

        let mut marks: Vec<(f64, Mark)> = Vec::new();
        if emit {
            for rev in 0..2 {
                for &a in &wheel.angles_deg {
                    marks.push(((a + 360.0 * f64::from(rev)).rem_euclid(720.0), Mark::Tooth));
                }
            }
            marks.push((720.0 - cfg.cam_before_deg, Mark::Cam));
            if let Some(adv) = cfg.ignition_advance_deg {
                for slot in 0..n {
                    let tdc = cfg.firing_order.tdc_cycle_deg(slot, cfg.tdc_offset_deg);
                    let cyl = cfg.firing_order.as_slice()[slot];
                    marks.push(((tdc - adv).rem_euclid(720.0), Mark::Ignition(cyl)));
                }
            }
        }
        marks.sort_by(|x, y| x.0.total_cmp(&y.0));

        let mut bounds: Vec<(f64, Boundary)> = Vec::new();
        // The torque balance's combustion pulse lasts the expansion stroke.
        let pulse_deg = match cfg.dynamics {
            Dynamics::Thesis => cfg.model.pulse_deg,
            Dynamics::TorqueBalance(_) => torque_balance::PULSE_DEG,
        };
        for slot in 0..n {
            let tdc = cfg.firing_order.tdc_cycle_deg(slot, cfg.tdc_offset_deg);
            bounds.push((tdc, Boundary::Tdc(slot)));
            bounds.push((
                (tdc + pulse_deg).rem_euclid(720.0),
                Boundary::PulseEnd(slot),
            ));
        }
        bounds.sort_by(|x, y| x.0.total_cmp(&y.0));

        // Start exactly at the last firing TDC at least 1 degree before the first cam edge.
        let before_cam = -cfg.cam_before_deg - 1.0;
        let start = bounds
            .iter()
            .filter(|b| matches!(b.1, Boundary::Tdc(_)))
            .map(|b| {
                let mut a = b.0 - 720.0;
                while a > before_cam {
                    a -= 720.0;
                }
                a
            })
            .fold(f64::NEG_INFINITY, f64::max);

        let (mark_angles, marks): (Vec<f64>, Vec<Mark>) = marks.into_iter().unzip();
        let (bound_angles, bounds): (Vec<f64>, Vec<Boundary>) = bounds.into_iter().unzip();
        let mark_cursor = Cursor::after(&mark_angles, start, false);
        let bound_cursor = Cursor::after(&bound_angles, start, true);
        let seed = cfg.seed;
        let sensor = cfg.sensor;
        Simulator {
            m: cfg.model.mass_kg,
            k2: cfg.model.k2(w),
            k3: cfg.model.k3(w),
            amplitude,
            mean_input: amplitude * n as f64 * cfg.model.pulse_deg / 720.0,
            calibration,
            emit,
            wheel,
            mark_angles,
            marks,
            bound_angles,
            bounds,
            mark_cursor,
            bound_cursor,
            theta: start,
            v: 0.0,
            a: 0.0,
            t: 0.0,
            pulse_on: false,
            active: 0,
            event_gain: 1.0,
            rough: 0.0,
            noise: 0.0,
            governor: 1.0,
            governor_gain: if emit { cfg.governor_gain } else { 0.0 },
            last_cycle_t: None,
            end_theta: -cfg.cam_before_deg - 0.5,
            stats: None,
            rng_noise: Rng::new(seed, Stream::SpeedNoise),
            rng_misfire: Rng::new(seed, Stream::Misfire),
            rng_cycle: Rng::new(seed, Stream::CycleVariation),
            rng_road: Rng::new(seed, Stream::RoughRoad),
            timer: CaptureTimer::new(sensor, seed),
            tb: None,
            cfg,
        }
    }

    /// The configuration this simulator runs.
    pub fn config(&self) -> &EngineConfig {
        &self.cfg
    }

    /// How the model output maps onto crank speed.
    pub fn calibration(&self) -> Calibration {
        self.calibration
    }

    /// The fixed angular error of each tooth in degrees, tooth 0 = the reference tooth.
    pub fn tooth_errors_deg(&self) -> &[f64] {
        &self.wheel.errors_deg
    }

    /// Simulates `cycles` more engine cycles, appending their edges and combustion events to
    /// `out`. Every call ends half a degree before a cam edge, so each call adds exactly
    /// `cycles` cam edges and complete cycles.
    pub fn run_cycles(&mut self, cycles: u64, out: &mut SimOutput) {
        self.end_theta += 720.0 * cycles as f64;
        self.advance(self.end_theta, out);
    }

    /// The crank speed now, rad/s.
    fn speed_rad_s(&self) -> f64 {
        match &self.tb {
            Some(tb) => tb.speed_with_noise(self.theta, tb.kin, self.noise),
            None => self.omega(self.v),
        }
    }

    /// Crank speed in rad/s for model output `v`.
    fn omega(&self, v: f64) -> f64 {
        let c = &self.calibration;
        (c.mean_rad_s + c.scale * (v - c.model_mean) + self.noise).max(0.05 * c.mean_rad_s)
    }

    fn advance(&mut self, theta_end: f64, out: &mut SimOutput) {
        loop {
            let nb = self.bound_cursor.angle(&self.bound_angles);
            let target = nb.min(theta_end);
            if target > self.theta {
                let steps = ((target - self.theta) / self.cfg.max_step_deg)
                    .ceil()
                    .max(1.0);
                let h = (target - self.theta) / steps;
                let from = self.theta;
                let steps = steps as u64;
                for k in 0..steps {
                    let b = if k + 1 == steps {
                        target
                    } else {
                        from + h * (k + 1) as f64
                    };
                    self.step(b, out);
                }
            }
            if nb <= theta_end {
                let which = self.bounds[self.bound_cursor.index];
                self.apply(which, out);
                self.bound_cursor.advance(self.bounds.len());
            } else {
                return;
            }
        }
    }

    /// The speed noise over `d_deg` degrees of crank: a first-order Gauss-Markov process
    /// (correlation length `speed_noise_corr_deg`) of standard deviation `noise_sd_rad_s`.
    pub(super) fn advance_speed_noise(&mut self, d_deg: f64) {
        let sd = self.calibration.noise_sd_rad_s;
        if sd > 0.0 {
            let rho = (-d_deg / self.cfg.noise.speed_noise_corr_deg).exp();
            self.noise = rho * self.noise + (1.0 - rho * rho).sqrt() * sd * self.rng_noise.normal();
        }
    }

    /// One RK4 step of Eq 5.16 and of `dt/dtheta = 1/w` from `self.theta` to `theta_b`.
    fn step(&mut self, theta_b: f64, out: &mut SimOutput) {
        if self.tb.is_some() {
            self.step_torque_balance(theta_b, out);
            return;
        }
        let theta_a = self.theta;
        let d_deg = theta_b - theta_a;
        self.advance_speed_noise(d_deg);
        let u = if self.pulse_on {
            self.event_gain * self.governor * self.amplitude
        } else {
            0.0
        } - self.rough * self.mean_input;
        let (m, k2, k3) = (self.m, self.k2, self.k3);
        let f = |v: f64, a: f64| -> (f64, f64, f64) {
            let w = self.omega(v);
            (a / w, (u - k2 * a - k3 * v) / (m * w), 1.0 / w)
        };
        let hr = d_deg * DEG;
        let (v, a, t) = (self.v, self.a, self.t);
        let k1 = f(v, a);
        let k2_ = f(v + 0.5 * hr * k1.0, a + 0.5 * hr * k1.1);
        let k3_ = f(v + 0.5 * hr * k2_.0, a + 0.5 * hr * k2_.1);
        let k4 = f(v + hr * k3_.0, a + hr * k3_.1);
        let vb = v + hr / 6.0 * (k1.0 + 2.0 * k2_.0 + 2.0 * k3_.0 + k4.0);
        let ab = a + hr / 6.0 * (k1.1 + 2.0 * k2_.1 + 2.0 * k3_.1 + k4.1);
        let tb = t + hr / 6.0 * (k1.2 + 2.0 * k2_.2 + 2.0 * k3_.2 + k4.2);

        if let Some(s) = self.stats.as_mut() {
            s.min = s.min.min(vb);
            s.max = s.max.max(vb);
            // Time average: v dt, trapezoid in angle with dt = dtheta / w.
            s.integral += 0.5 * (v * k1.2 + vb * k4.2) * hr;
            s.span += 0.5 * (k1.2 + k4.2) * hr;
        }

        if self.emit {
            let ma = k1.2; // dt/dtheta at theta_a
            let mb = 1.0 / self.omega(vb);
            self.emit_marks([theta_a, theta_b], [t, tb], [ma, mb], out);
        }
        self.theta = theta_b;
        self.v = vb;
        self.a = ab;
        self.t = tb;
    }

    /// Emits the edges in `(theta_a, theta_b]`: cubic Hermite interpolation of the time
    /// between the step's end times `t` and slopes `dt/dtheta` `m` (per radian).
    fn emit_marks(&mut self, theta: [f64; 2], t: [f64; 2], m: [f64; 2], out: &mut SimOutput) {
        let [theta_a, theta_b] = theta;
        let [t, tb] = t;
        let [ma, mb] = m;
        let d_deg = theta_b - theta_a;
        let hr = d_deg * DEG;
        {
            loop {
                let angle = self.mark_cursor.angle(&self.mark_angles);
                if angle > theta_b {
                    break;
                }
                let s = ((angle - theta_a) / d_deg).clamp(0.0, 1.0);
                let (s2, s3) = (s * s, s * s * s);
                let time = (2.0 * s3 - 3.0 * s2 + 1.0) * t
                    + (s3 - 2.0 * s2 + s) * hr * ma
                    + (-2.0 * s3 + 3.0 * s2) * tb
                    + (s3 - s2) * hr * mb;
                let channel = match self.marks[self.mark_cursor.index] {
                    Mark::Tooth => Channel::Crank,
                    Mark::Cam => Channel::Cam,
                    Mark::Ignition(c) => Channel::Ignition(c),
                };
                let time_ns = self.timer.capture(time * 1e9);
                out.events.push(ToothEvent { time_ns, channel });
                self.mark_cursor.advance(self.marks.len());
            }
        }
    }

    /// The idle governor, once per cycle at cylinder 1's TDC: integral action on the
    /// cycle-mean speed error, in units of the model's DC speed contribution.
    fn govern(&mut self) {
        if self.tb.is_some() {
            self.govern_torque_balance();
            return;
        }
        if let Some(t0) = self.last_cycle_t {
            let c = &self.calibration;
            let dc = c.scale * c.model_mean;
            if self.governor_gain > 0.0 && self.t > t0 && dc > 0.0 {
                let w_cycle = 720.0 * DEG / (self.t - t0);
                self.governor += self.governor_gain * (c.mean_rad_s - w_cycle) / dc;
                self.governor = self.governor.clamp(0.2, 5.0);
            }
        }
        self.last_cycle_t = Some(self.t);
    }

    /// A switch of the hybrid model (Eq 5.2) or the end of a combustion pulse.
    fn apply(&mut self, b: Boundary, out: &mut SimOutput) {
        match b {
            Boundary::Tdc(slot) => {
                self.active = slot;
                let cylinder = self.cfg.firing_order.as_slice()[slot];
                if cylinder == 1 {
                    self.govern();
                }
                let fault = self
                    .cfg
                    .faults
                    .get(usize::from(cylinder) - 1)
                    .copied()
                    .unwrap_or(CylinderFault::HEALTHY);
                // Always draw, so that every stream stays aligned whatever the scenario.
                let draw = self.rng_misfire.uniform();
                let z = self.rng_cycle.normal();
                let r = self.rng_road.normal();
                let misfire = draw < fault.misfire_probability;
                let variation = (1.0 + self.cfg.noise.cycle_variation * z).max(0.0);
                self.event_gain = if misfire { 0.0 } else { fault.gain * variation };
                self.rough = self.cfg.noise.rough_road * r;
                self.pulse_on = true;
                self.torque_balance_at_tdc(slot);
                if self.emit {
                    out.combustions.push(CombustionEvent {
                        cycle: (self.theta / 720.0).floor() as i64,
                        cylinder,
                        tdc_time_ns: (self.t * 1e9).round() as u64,
                        misfire,
                        gain: self.event_gain,
                        tdc_speed_rad_s: self.speed_rad_s(),
                    });
                }
            }
            Boundary::PulseEnd(slot) => {
                if slot == self.active {
                    self.pulse_on = false;
                }
            }
        }
    }
}

/// The steady state of a calibration run.
struct CalRun {
    /// Time-mean of `v` over the last cycle.
    mean: f64,
    /// Peak-to-peak of `v` over the last cycle.
    pp: f64,
    v_end: f64,
    a_end: f64,
}

/// Runs the healthy, noise-free engine at `rpm` and `load` until the transient has died out
/// and measures the last cycle. Without `mapping` the crank speed is held constant (the
/// thesis's fixed-period input, section 7.3.1.1); with it, the speed follows the model. The
/// end state is in phase with the simulator's start.
fn calibrate(
    cfg: &EngineConfig,
    rpm: f64,
    load: f64,
    mapping: Option<Calibration>,
    init: Option<(f64, f64)>,
) -> CalRun {
    let mut c = cfg.clone();
    c.rpm = rpm;
    c.load = load;
    c.faults = vec![CylinderFault::HEALTHY; cfg.cylinders()];
    c.noise = NoiseParams::NONE;
    c.sensor = SensorParams::ideal();
    let w = rad_s_from_rpm(rpm);
    let cal = mapping.unwrap_or(Calibration {
        mean_rad_s: w,
        scale: 0.0,
        model_mean: 0.0,
        healthy_pp_rad_s: 0.0,
        noise_sd_rad_s: 0.0,
    });
    let tau = c.model.slowest_time_constant_s(w);
    let cycle_s = 120.0 / rpm;
    let factor = if init.is_some() { 4.0 } else { 10.0 };
    let warmup = (factor * tau / cycle_s).ceil().clamp(2.0, 2000.0) as u64;
    let mut sim = Simulator::build(c, cal, false);
    match init {
        Some((v, a)) => {
            sim.v = v;
            sim.a = a;
        }
        // The DC equilibrium of the mean input shortens the transient.
        None => sim.v = sim.mean_input / sim.k3,
    }
    let mut sink = SimOutput::default();
    let start = sim.theta;
    sim.advance(start + 720.0 * warmup as f64, &mut sink);
    sim.stats = Some(Stats {
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
        integral: 0.0,
        span: 0.0,
    });
    sim.advance(start + 720.0 * (warmup + 1) as f64, &mut sink);
    let s = sim.stats.unwrap_or(Stats {
        min: 0.0,
        max: 0.0,
        integral: 0.0,
        span: 1.0,
    });
    CalRun {
        mean: s.integral / s.span,
        pp: s.max - s.min,
        v_end: sim.v,
        a_end: sim.a,
    }
}

/// Simulates `cycles` engine cycles of `cfg` from a healthy steady state.
pub fn simulate(cfg: &EngineConfig, cycles: u64) -> Result<SimOutput, ConfigError> {
    let mut sim = Simulator::new(cfg.clone())?;
    let mut out = SimOutput::default();
    sim.run_cycles(cycles, &mut out);
    Ok(out)
}
