//! A simulation run's description: engine, operating point, tone wheel, faults (thesis
//! section 7.5: continuous, random and gradual misfire; section 7.3.1.4 experiment 3: a
//! cylinder with 10 % compression loss) and noise (section 7.3.1).

use core::fmt;

use misfire::Wheel;

use crate::dynamics::Dynamics;
use crate::firing::FiringOrder;
use crate::params::ModelParams;
use crate::physical::PhysicalParams;
use crate::sensor::SensorParams;

/// The fault of one cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderFault {
    /// Probability that a combustion event of this cylinder misfires (input gain 0):
    /// 1.0 is continuous misfire, values in between are the random misfire of section
    /// 7.5.1 (there a unit normal draw against a threshold; a uniform draw against the
    /// probability is the same distribution).
    pub misfire_probability: f64,
    /// Input gain of the cylinder's subsystem when it fires (1.0 healthy; 0.9 is a weak
    /// cylinder, like the thesis's 10 % compression loss).
    pub gain: f64,
}

impl CylinderFault {
    /// A healthy cylinder.
    pub const HEALTHY: CylinderFault = CylinderFault {
        misfire_probability: 0.0,
        gain: 1.0,
    };

    /// A cylinder at full gain that misfires with `probability` (1.0: every combustion).
    pub const fn misfiring(probability: f64) -> Self {
        CylinderFault {
            misfire_probability: probability,
            gain: 1.0,
        }
    }
}

/// Random variation added to the deterministic model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseParams {
    /// Additive crank-speed noise as a fraction of the healthy engine's peak-to-peak AC speed
    /// component at this operating point (thesis section 7.3.1: 10 % = 0.1).
    pub speed_noise: f64,
    /// Correlation length of that noise in crank degrees (it is an AR(1) process in angle).
    pub speed_noise_corr_deg: f64,
    /// Cycle-to-cycle variation: each combustion's gain is multiplied by
    /// `1 + cycle_variation * z`, `z` unit normal (0.02 = 2 % coefficient of variation).
    pub cycle_variation: f64,
    /// Rough road: a random load torque held for one stroke, its standard deviation a fraction
    /// of the mean combustion input (0 = smooth road).
    pub rough_road: f64,
}

impl NoiseParams {
    /// No noise at all: the model is deterministic.
    pub const NONE: NoiseParams = NoiseParams {
        speed_noise: 0.0,
        speed_noise_corr_deg: 10.0,
        cycle_variation: 0.0,
        rough_road: 0.0,
    };

    /// The thesis's simulation noise: 10 % of the AC component (section 7.3.1), nothing else.
    pub const THESIS: NoiseParams = NoiseParams {
        speed_noise: 0.1,
        speed_noise_corr_deg: 10.0,
        cycle_variation: 0.0,
        rough_road: 0.0,
    };
}

impl Default for NoiseParams {
    /// The thesis's 10 % speed noise plus 2 % cycle-to-cycle variation.
    fn default() -> Self {
        NoiseParams {
            cycle_variation: 0.02,
            ..Self::THESIS
        }
    }
}

/// Everything that defines a run. Build with [`EngineConfig::new`] and adjust fields.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineConfig {
    /// Firing order; its length is the number of cylinders `N`.
    pub firing_order: FiringOrder,
    /// The crank tone wheel.
    pub wheel: Wheel,
    /// Mean crank speed of the healthy engine, rpm.
    pub rpm: f64,
    /// Load as a fraction of the Table 7.1 combustion power `P` (1.0 = Table 7.1).
    pub load: f64,
    /// Cycle angle of cylinder 1's firing TDC, degrees in `[0, 720)` (the CSV's
    /// `tdc_offset_deg`).
    pub tdc_offset_deg: f64,
    /// The cam edge comes this many degrees before cycle angle 0, in `(0, 360)`.
    pub cam_before_deg: f64,
    /// Emit one igniter pulse per combustion this many degrees before its TDC (spark
    /// advance); `None` emits no igniter channel.
    pub ignition_advance_deg: Option<f64>,
    /// Parameters of the cylinder subsystems (Table 7.1 by default).
    pub model: ModelParams,
    /// Per-cylinder faults, indexed by cylinder number - 1.
    pub faults: Vec<CylinderFault>,
    /// Noise.
    pub noise: NoiseParams,
    /// Sensor imperfections.
    pub sensor: SensorParams,
    /// Healthy peak-to-peak crank-speed fluctuation at the reference point, as a fraction of
    /// the mean speed (0.04 = 4 %): the scale from the model's output to rad/s.
    pub fluctuation_pp: f64,
    /// Reference speed (rpm, at load 1.0) where `fluctuation_pp` holds; elsewhere the
    /// fluctuation follows the model (it falls with speed since `k3 = w^2`, Eq 5.22).
    pub reference_rpm: f64,
    /// Idle-speed governor: integral gain per engine cycle on the cycle-mean speed error,
    /// acting on all cylinders' input (an ECU's idle air control). 0 turns it off; then a
    /// dead cylinder lowers the mean speed as far as the model's DC gain says (about 18 % at
    /// 800 rpm for one of four cylinders). It never acts on a healthy steady engine.
    pub governor_gain: f64,
    /// Largest integration step in crank degrees.
    pub max_step_deg: f64,
    /// Seed of every random draw.
    pub seed: u64,
    /// The crankshaft dynamics ([`Dynamics::Thesis`] by default). With
    /// [`Dynamics::TorqueBalance`], `model`, `fluctuation_pp` and `reference_rpm` are not
    /// used (still validated) and `load` maps onto the IMEP
    /// ([`PhysicalParams::imep_pa`]).
    pub dynamics: Dynamics,
}

/// Why a configuration was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    /// `faults` does not have one entry per cylinder.
    FaultCount {
        /// Cylinders in the firing order.
        cylinders: usize,
        /// Entries in `faults`.
        faults: usize,
    },
    /// A numeric field is out of its range (named, with the accepted range).
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The accepted range, in words.
        range: &'static str,
    },
    /// The wheel failed its own validation.
    Wheel,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::FaultCount { cylinders, faults } => {
                write!(
                    f,
                    "{faults} cylinder faults given for {cylinders} cylinders"
                )
            }
            ConfigError::OutOfRange { field, range } => write!(f, "{field} must be {range}"),
            ConfigError::Wheel => f.write_str("invalid tone wheel"),
        }
    }
}

impl std::error::Error for ConfigError {}

impl EngineConfig {
    /// A healthy engine with `firing_order` and `wheel` at `rpm`, Table 7.1 model, load 1,
    /// cylinder 1's TDC at cycle angle 90, cam edge 57 degrees before cycle angle 0, no
    /// igniter channel, default noise and sensor, 4 % fluctuation at 800 rpm, idle governor
    /// gain 0.5, seed 0.
    pub fn new(firing_order: FiringOrder, wheel: Wheel, rpm: f64) -> Self {
        let n = firing_order.cylinders();
        EngineConfig {
            firing_order,
            wheel,
            rpm,
            load: 1.0,
            tdc_offset_deg: 90.0,
            cam_before_deg: 57.0,
            ignition_advance_deg: None,
            model: ModelParams::table_7_1(),
            faults: vec![CylinderFault::HEALTHY; n],
            noise: NoiseParams::default(),
            sensor: SensorParams::default(),
            fluctuation_pp: 0.04,
            reference_rpm: 800.0,
            governor_gain: 0.5,
            max_step_deg: 0.25,
            seed: 0,
            dynamics: Dynamics::Thesis,
        }
    }

    /// A healthy engine with the torque-balance dynamics and the default physical parameters
    /// ([`PhysicalParams::inline_four_2l`], the displacement shared by `firing_order`'s
    /// cylinders) at `rpm` and `load` (0 = zero brake torque, 1 = full load; 0.2 is light
    /// load). Everything else as [`EngineConfig::new`], except the noise: no additive speed
    /// noise (the thesis's 10 % of the AC component is not a physical source), 2 %
    /// cycle-to-cycle variation of the combustions.
    pub fn torque_balance(firing_order: FiringOrder, wheel: Wheel, rpm: f64, load: f64) -> Self {
        EngineConfig {
            load,
            noise: NoiseParams {
                speed_noise: 0.0,
                ..NoiseParams::default()
            },
            dynamics: Dynamics::TorqueBalance(PhysicalParams::inline_four_2l()),
            ..EngineConfig::new(firing_order, wheel, rpm)
        }
    }

    /// Number of cylinders.
    pub fn cylinders(&self) -> usize {
        self.firing_order.cylinders()
    }

    /// Sets the fault of cylinder `cylinder` (1-based); ignored if out of range.
    pub fn set_fault(&mut self, cylinder: u8, fault: CylinderFault) -> &mut Self {
        if let Some(f) = usize::from(cylinder)
            .checked_sub(1)
            .and_then(|i| self.faults.get_mut(i))
        {
            *f = fault;
        }
        self
    }

    /// Checks every range; [`crate::Simulator::new`] calls it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = self.cylinders();
        if self.faults.len() != n {
            return Err(ConfigError::FaultCount {
                cylinders: n,
                faults: self.faults.len(),
            });
        }
        self.wheel.validate().map_err(|_| ConfigError::Wheel)?;
        #[rustfmt::skip]
        first_out_of_range(&[
            (within(self.rpm, 50.0, 20_000.0), "rpm", "50 to 20000"),
            (within(self.reference_rpm, 50.0, 20_000.0), "reference_rpm", "50 to 20000"),
        ])?;
        match &self.dynamics {
            Dynamics::Thesis => {
                first_out_of_range(&[(within(self.load, 0.01, 10.0), "load", "0.01 to 10")])?
            }
            Dynamics::TorqueBalance(p) => {
                #[rustfmt::skip]
                first_out_of_range(&[
                    (within(self.load, 0.0, 1.5), "load", "0 to 1.5 (torque balance)"),
                    (self.rpm <= 10_000.0, "rpm", "at most 10000 (torque balance)"),
                ])?;
                p.validate(self.rpm)?;
            }
        }
        let fin = |x: f64| x.is_finite();
        let (m, z, s) = (&self.model, &self.noise, &self.sensor);
        #[rustfmt::skip]
        first_out_of_range(&[
            (fin(self.tdc_offset_deg) && (0.0..720.0).contains(&self.tdc_offset_deg),
                "tdc_offset_deg", "in [0, 720)"),
            (fin(self.cam_before_deg) && self.cam_before_deg > 0.0 && self.cam_before_deg < 360.0,
                "cam_before_deg", "in (0, 360)"),
            (self.ignition_advance_deg.is_none_or(|a| fin(a) && (0.0..90.0).contains(&a)),
                "ignition_advance_deg", "in [0, 90)"),
            (positive(m.mass_kg), "mass_kg", "> 0"),
            (positive(m.friction_b), "friction_b", "> 0"),
            (fin(m.friction_c) && m.friction_c >= 0.0, "friction_c", ">= 0"),
            (fin(m.gamma * m.efficiency * m.power_w) && m.gamma > 0.0 && m.efficiency > 0.0,
                "gamma, efficiency", "> 0"),
            (positive(m.power_w), "power_w", "> 0"),
            (positive(m.x_tdc_m), "x_tdc_m", "> 0"),
            (m.k3_override.is_none_or(positive), "k3_override", "> 0"),
            (positive(m.pulse_deg) && m.pulse_deg < self.firing_order.stroke_deg(),
                "pulse_deg", "> 0 and shorter than one stroke (720 / N)"),
        ])?;
        for f in &self.faults {
            #[rustfmt::skip]
            first_out_of_range(&[
                (within(f.misfire_probability, 0.0, 1.0), "misfire probability", "in [0, 1]"),
                (within(f.gain, 0.0, 2.0), "cylinder gain", "in [0, 2]"),
            ])?;
        }
        #[rustfmt::skip]
        first_out_of_range(&[
            (within(z.speed_noise, 0.0, 10.0), "speed_noise", "in [0, 10]"),
            (positive(z.speed_noise_corr_deg), "speed_noise_corr_deg", "> 0"),
            (within(z.cycle_variation, 0.0, 1.0), "cycle_variation", "in [0, 1]"),
            (within(z.rough_road, 0.0, 10.0), "rough_road", "in [0, 10]"),
            (within(s.spacing_error_sd_deg, 0.0, 1.0), "spacing_error_sd_deg", "in [0, 1]"),
            (within(s.jitter_sd_ns, 0.0, 1e6), "jitter_sd_ns", "in [0, 1e6]"),
            (s.quantum_ns <= 1_000_000, "quantum_ns", "at most 1 ms"),
            (positive(self.fluctuation_pp) && self.fluctuation_pp <= 0.5,
                "fluctuation_pp", "in (0, 0.5]"),
            (within(self.governor_gain, 0.0, 2.0), "governor_gain", "in [0, 2]"),
            (within(self.max_step_deg, 0.01, 2.0), "max_step_deg", "in [0.01, 2]"),
        ])?;
        Ok(())
    }
}

/// `x` is finite and in `lo..=hi`.
pub(crate) fn within(x: f64, lo: f64, hi: f64) -> bool {
    x.is_finite() && x >= lo && x <= hi
}

/// `x` is finite and above zero.
pub(crate) fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// The first check (in order) that failed, as [`ConfigError::OutOfRange`] naming its field
/// and the range it must be in.
pub(crate) fn first_out_of_range(
    checks: &[(bool, &'static str, &'static str)],
) -> Result<(), ConfigError> {
    match checks.iter().find(|c| !c.0) {
        Some(&(_, field, range)) => Err(ConfigError::OutOfRange { field, range }),
        None => Ok(()),
    }
}
