//! The torque-balance dynamics ([`crate::Dynamics::TorqueBalance`]) on the simulator's
//! machinery.
//!
//! * State: the crank's kinetic energy `K = J_eff(theta) w^2 / 2` (reciprocating masses
//!   included) and the time `t`, integrated in the crank angle by the same RK4 steps as the
//!   thesis model (exact at every TDC and at the end of every expansion stroke):
//!   `dK/dtheta = sum_i (T_comb,i + T_comp,i)(theta) - T_fric(w) - T_load - T_road`,
//!   `dt/dtheta = 1 / w`, `w = sqrt(2 K / J_eff(theta))` ([`crate::torque`]).
//! * `T_fric(w) = fmep(w) V_d / (4 pi)` follows the instantaneous speed; `T_load` acts
//!   through the driveline and follows the cycle-mean speed: at every TDC it becomes
//!   `T_load0 (w_cycle / w_0)^e`, `w_cycle` the mean speed over the last 720 degrees. The
//!   rough-road torque is `rough_road * z * T_ind` held for one stroke, `T_ind = N W / (4 pi)`
//!   the mean indicated torque, `z` unit normal.
//! * Calibration: `T_load0` and the initial `K` are found by shooting on the healthy,
//!   noise-free engine's periodic cycle: each iteration integrates one cycle, corrects
//!   `T_load0` by the cycle's energy surplus over `4 pi` and scales `K` by
//!   `(w_0 / w_mean)^2`, until the cycle is periodic and its time-mean speed is `w_0`
//!   (relative errors below 1e-11). So a healthy engine runs at exactly the requested rpm and
//!   the per-cycle load work equals the cycle's indicated work minus friction.
//! * Idle governor (`governor_gain` `k > 0`), once per cycle at cylinder 1's TDC, on the
//!   cycle-mean speed error `e = w_0 - w_cycle`: it scales every cylinder's combustion torque
//!   by `1 + I + k J w_0 e / (N W)` (proportional part: the energy that restores the speed
//!   in about `1 / k` cycles), with the integral part
//!   `I += k (1 - exp(-T_cycle R' / J)) e R' / T_ind`, `R' = d(T_fric + T_load)/dw`, which
//!   removes a lasting offset (a dead cylinder) at the rate the engine's own load response
//!   allows. It never acts on a healthy steady engine.
//! * A stall cannot be simulated: `K` is kept at least the energy of 5 % of the mean speed.

use crate::config::{CylinderFault, EngineConfig, NoiseParams};
use crate::physical::PhysicalParams;
use crate::sensor::SensorParams;
use crate::torque::TorqueModel;

use super::{Calibration, ConfigError, DEG, SimOutput, Simulator, Stats, rad_s_from_rpm};

/// Length of the combustion pulse after each firing TDC (the expansion stroke), degrees.
pub(super) const PULSE_DEG: f64 = 180.0;

const FOUR_PI: f64 = 4.0 * core::f64::consts::PI;

/// The operating point of a torque-balance run, as calibrated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Requested mean crank speed `w_0`, rad/s.
    pub mean_rad_s: f64,
    /// Indicated mean effective pressure, Pa ([`PhysicalParams::imep_pa`]).
    pub imep_pa: f64,
    /// Friction mean effective pressure at `w_0`, Pa.
    pub fmep_pa: f64,
    /// `W`, indicated work of one cylinder per cycle at gain 1, J.
    pub work_per_cylinder_j: f64,
    /// Mean indicated torque `N W / (4 pi)`, N m.
    pub mean_indicated_torque_nm: f64,
    /// Friction torque at `w_0`, N m.
    pub friction_torque_nm: f64,
    /// Calibrated load torque `T_load0` at the cycle-mean speed `w_0`, N m.
    pub load_torque_nm: f64,
    /// `J_eff` at a firing TDC (the same at every firing TDC of an even-firing engine),
    /// kg m^2: the kinetic energy at a TDC is `J_eff w^2 / 2`.
    pub inertia_at_tdc_kg_m2: f64,
    /// Healthy, noise-free peak-to-peak crank-speed fluctuation, rad/s.
    pub healthy_pp_rad_s: f64,
}

/// The torque-balance state carried by a [`Simulator`].
#[derive(Clone, Debug)]
pub(super) struct TbState {
    model: TorqueModel,
    /// Combustion gain of each firing slot's current expansion stroke.
    gains: Vec<f64>,
    /// Kinetic energy `K`, J.
    pub(super) kin: f64,
    load0_nm: f64,
    load_nm: f64,
    exponent: f64,
    w0: f64,
    /// Friction torque coefficients in N m per (1000 rpm)^k.
    fric_nm: [f64; 3],
    /// Time of each slot's previous TDC, s.
    tdc_times: Vec<f64>,
    /// Calibration: the load stays `load0_nm`.
    freeze_load: bool,
    gov_integral: f64,
    /// `(theta, J_eff, gas torque)` at the end of the last step, valid until a boundary
    /// changes a gain, the governor or the road torque.
    cache: Option<(f64, f64, f64)>,
    mean_indicated_nm: f64,
    k_floor: f64,
    op: OperatingPoint,
}

impl TbState {
    fn new(sim: &Simulator, params: &PhysicalParams) -> Self {
        let cfg = &sim.cfg;
        let n = cfg.cylinders();
        let w0 = rad_s_from_rpm(cfg.rpm);
        let tdc_deg: Vec<f64> = (0..n)
            .map(|slot| cfg.firing_order.tdc_cycle_deg(slot, cfg.tdc_offset_deg))
            .collect();
        let imep = params.imep_pa(cfg.rpm, cfg.load);
        let model = TorqueModel::new(params, tdc_deg.clone(), imep);
        let w = model.work_per_cylinder_j();
        let per = params.displacement_m3 / FOUR_PI;
        let fric_nm = [
            params.fmep_pa[0] * per,
            params.fmep_pa[1] * per,
            params.fmep_pa[2] * per,
        ];
        let tdc_times = tdc_deg
            .iter()
            .map(|&a| -(720.0 - (a - sim.theta).rem_euclid(720.0)) * DEG / w0)
            .collect();
        let mean_indicated_nm = n as f64 * w / FOUR_PI;
        let friction = friction(&fric_nm, w0);
        let j_tdc = model.inertia_kg_m2(tdc_deg[0]);
        let load0 = mean_indicated_nm - friction;
        TbState {
            gains: vec![1.0; n],
            kin: 0.5 * model.inertia_kg_m2(sim.theta) * w0 * w0,
            load0_nm: load0,
            load_nm: load0,
            exponent: params.load_speed_exponent,
            w0,
            fric_nm,
            tdc_times,
            freeze_load: true,
            gov_integral: 0.0,
            cache: None,
            mean_indicated_nm,
            k_floor: 0.5 * params.inertia_kg_m2 * (0.05 * w0) * (0.05 * w0),
            op: OperatingPoint {
                mean_rad_s: w0,
                imep_pa: imep,
                fmep_pa: params.fmep_at_pa(cfg.rpm),
                work_per_cylinder_j: w,
                mean_indicated_torque_nm: mean_indicated_nm,
                friction_torque_nm: friction,
                load_torque_nm: load0,
                inertia_at_tdc_kg_m2: j_tdc,
                healthy_pp_rad_s: 0.0,
            },
            model,
        }
    }

    /// Mechanical crank speed at `theta_deg` for kinetic energy `k`.
    fn speed(&self, theta_deg: f64, k: f64) -> f64 {
        (2.0 * k / self.model.inertia_kg_m2(theta_deg))
            .max(0.0)
            .sqrt()
    }

    /// The speed the edge times follow: mechanical speed plus the additive noise, floored.
    pub(super) fn speed_with_noise(&self, theta_deg: f64, k: f64, noise: f64) -> f64 {
        (self.speed(theta_deg, k) + noise).max(0.05 * self.w0)
    }

    /// `dR/dw` at `w_0`: slope of friction plus load torque.
    fn resisting_slope(&self) -> f64 {
        let n = self.w0 * 60.0 / core::f64::consts::TAU / 1000.0;
        let dn_dw = 60.0 / core::f64::consts::TAU / 1000.0;
        (self.fric_nm[1] + 2.0 * self.fric_nm[2] * n) * dn_dw
            + self.exponent * self.load0_nm / self.w0
    }
}

/// Friction torque at crank speed `w`, for coefficients per (1000 rpm)^k.
fn friction(c: &[f64; 3], w: f64) -> f64 {
    let n = w * (60.0 / core::f64::consts::TAU / 1000.0);
    c[0] + c[1] * n + c[2] * n * n
}

impl Simulator {
    /// The calibrated operating point of a torque-balance run (`None` for the thesis model).
    pub fn operating_point(&self) -> Option<OperatingPoint> {
        self.tb.as_ref().map(|tb| tb.op)
    }

    /// One RK4 step of the torque balance and of `dt/dtheta = 1/w` from `self.theta` to
    /// `theta_b`.
    pub(super) fn step_torque_balance(&mut self, theta_b: f64, out: &mut SimOutput) {
        let theta_a = self.theta;
        let d_deg = theta_b - theta_a;
        self.advance_speed_noise(d_deg);
        let Some(tb) = self.tb.as_ref() else {
            return;
        };
        let noise = self.noise;
        let floor = 0.05 * tb.w0;
        let stroke_nm = tb.load_nm + self.rough * tb.mean_indicated_nm;
        let scale = self.governor;
        // Everything but friction depends on the angle only: three evaluations per step, the
        // first of them the last step's end.
        let at = |theta: f64| tb.model.inertia_and_gas_torque(theta, &tb.gains, scale);
        let a = match tb.cache {
            Some((th, j, t)) if th == theta_a => (j, t),
            _ => at(theta_a),
        };
        let mid = theta_a + 0.5 * d_deg;
        let m = at(mid);
        let b = at(theta_b);
        let f = |k: f64, (j, gas): (f64, f64)| -> (f64, f64) {
            let w = (2.0 * k / j).max(0.0).sqrt();
            (
                gas - friction(&tb.fric_nm, w) - stroke_nm,
                1.0 / (w + noise).max(floor),
            )
        };
        let hr = d_deg * DEG;
        let (k, t) = (tb.kin, self.t);
        let k1 = f(k, a);
        let k2 = f(k + 0.5 * hr * k1.0, m);
        let k3 = f(k + 0.5 * hr * k2.0, m);
        let k4 = f(k + hr * k3.0, b);
        let kb = (k + hr / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0)).max(tb.k_floor);
        let tb_time = t + hr / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        let wb = (2.0 * kb / b.0).max(0.0).sqrt();
        if let Some(s) = self.stats.as_mut() {
            s.min = s.min.min(wb);
            s.max = s.max.max(wb);
        }
        if self.emit {
            let mb = 1.0 / (wb + noise).max(floor);
            self.emit_marks([theta_a, theta_b], [t, tb_time], [k1.1, mb], out);
        }
        self.theta = theta_b;
        self.t = tb_time;
        if let Some(tb) = self.tb.as_mut() {
            tb.kin = kb;
            tb.cache = Some((theta_b, b.0, b.1));
        }
    }

    /// At the firing TDC of slot `slot`, after the combustion draws: the slot's combustion
    /// gain for its expansion stroke and the load torque from the last cycle's mean speed.
    pub(super) fn torque_balance_at_tdc(&mut self, slot: usize) {
        let (t, gain) = (self.t, self.event_gain);
        let Some(tb) = self.tb.as_mut() else {
            return;
        };
        tb.cache = None;
        if let Some(g) = tb.gains.get_mut(slot) {
            *g = gain;
        }
        if let Some(prev) = tb.tdc_times.get_mut(slot) {
            if !tb.freeze_load && t > *prev {
                let w_cycle = FOUR_PI / (t - *prev);
                let ratio = w_cycle / tb.w0;
                tb.load_nm = tb.load0_nm
                    * if tb.exponent == 1.0 {
                        ratio
                    } else {
                        ratio.powf(tb.exponent)
                    };
            }
            *prev = t;
        }
    }

    /// The idle governor of the torque balance (see the module docs).
    pub(super) fn govern_torque_balance(&mut self) {
        let (t, gain) = (self.t, self.governor_gain);
        let n = self.cfg.cylinders() as f64;
        if let (Some(t0), Some(tb)) = (self.last_cycle_t, self.tb.as_mut()) {
            let energy = n * tb.op.work_per_cylinder_j;
            if gain > 0.0 && t > t0 && energy > 0.0 {
                let w_cycle = FOUR_PI / (t - t0);
                let e = tb.w0 - w_cycle;
                let slope = tb.resisting_slope().max(0.0);
                let cycle_s = FOUR_PI / tb.w0;
                let j = tb.model.flywheel_inertia_kg_m2();
                let rate = 1.0 - (-cycle_s * slope / j).exp();
                tb.gov_integral += gain * rate * e * slope / tb.mean_indicated_nm;
                tb.gov_integral = tb.gov_integral.clamp(-0.8, 4.0);
                let p = gain * j * tb.w0 * e / energy;
                self.governor = (1.0 + tb.gov_integral + p).clamp(0.2, 5.0);
            }
        }
        self.last_cycle_t = Some(t);
    }
}

/// Builds a torque-balance simulator: calibrates `T_load0` and the periodic healthy cycle
/// (see the module docs) and places the engine in that state just before the first cam
/// edge.
pub(super) fn new(cfg: EngineConfig, params: PhysicalParams) -> Result<Simulator, ConfigError> {
    let w0 = rad_s_from_rpm(cfg.rpm);
    let mut c = cfg.clone();
    c.faults = vec![CylinderFault::HEALTHY; cfg.cylinders()];
    c.noise = NoiseParams::NONE;
    c.sensor = SensorParams::ideal();
    let blank = Calibration {
        mean_rad_s: w0,
        scale: 0.0,
        model_mean: 0.0,
        healthy_pp_rad_s: 0.0,
        noise_sd_rad_s: 0.0,
    };
    let failed = ConfigError::OutOfRange {
        field: "physical parameters",
        range: "such that the healthy engine has a periodic cycle at the requested rpm",
    };
    let mut start: Option<(f64, f64)> = None; // (K0, T_load0)
    let mut pp = 0.0;
    let mut converged = false;
    for _ in 0..60 {
        let mut sim = Simulator::build(c.clone(), blank, false);
        let mut tb = TbState::new(&sim, &params);
        if let Some((k0, load0)) = start {
            tb.kin = k0;
            tb.load0_nm = load0;
            tb.load_nm = load0;
        }
        let (k0, load0) = (tb.kin, tb.load0_nm);
        sim.tb = Some(tb);
        sim.stats = Some(Stats {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            integral: 0.0,
            span: 0.0,
        });
        let from = sim.theta;
        sim.advance(from + 720.0, &mut SimOutput::default());
        let k_end = sim.tb.as_ref().map_or(f64::NAN, |tb| tb.kin);
        let w_mean = FOUR_PI / sim.t;
        if let Some(s) = sim.stats {
            pp = s.max - s.min;
        }
        if !(k_end.is_finite() && w_mean.is_finite() && w_mean > 0.0) {
            return Err(failed);
        }
        let surplus = k_end - k0;
        let speed_err = w_mean / w0 - 1.0;
        start = Some((k0 * (w0 / w_mean).powi(2), load0 + surplus / FOUR_PI));
        if speed_err.abs() < 1e-11 && surplus.abs() < 1e-11 * k0 {
            converged = true;
            break;
        }
    }
    let Some((k0, load0)) = start.filter(|_| converged) else {
        return Err(failed);
    };
    let calibration = Calibration {
        noise_sd_rad_s: cfg.noise.speed_noise * pp,
        healthy_pp_rad_s: pp,
        ..blank
    };
    let mut sim = Simulator::build(cfg, calibration, true);
    let mut tb = TbState::new(&sim, &params);
    tb.kin = k0;
    tb.load0_nm = load0;
    tb.load_nm = load0;
    tb.freeze_load = false;
    tb.op.load_torque_nm = load0;
    tb.op.healthy_pp_rad_s = pp;
    sim.tb = Some(tb);
    Ok(sim)
}
