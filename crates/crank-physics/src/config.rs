//! Configuration: engine, crank, sensor, operating schedule and faults. Every default is
//! documented on its field (units in the field name or the doc).

use misfire::Wheel;

/// Wiebe heat-release law `x_b(φ) = 1 − exp(−a ((φ − φ₀)/Δφ)^(m+1))` (Heywood §9.2.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wiebe {
    /// Start of combustion φ₀, degrees relative to firing TDC (negative = before). Default −8.
    pub start_deg: f64,
    /// Combustion duration Δφ, degrees. Default 55.
    pub duration_deg: f64,
    /// Efficiency parameter `a`. Default 5.
    pub a: f64,
    /// Form factor `m`. Default 2.
    pub m: f64,
}

impl Default for Wiebe {
    fn default() -> Self {
        Wiebe {
            start_deg: -8.0,
            duration_deg: 55.0,
            a: 5.0,
            m: 2.0,
        }
    }
}

impl Wiebe {
    /// Mass fraction burned at `phi_deg` (degrees from firing TDC).
    pub fn burned(&self, phi_deg: f64) -> f64 {
        let u = (phi_deg - self.start_deg) / self.duration_deg;
        if u <= 0.0 {
            0.0
        } else {
            1.0 - (-self.a * u.powf(self.m + 1.0)).exp()
        }
    }
}

/// Friction mean effective pressure in the Chen-Flynn form
/// `FMEP = A + B·p_max + C·S̄_p + D·S̄_p²` (Chen & Flynn, SAE 650733, 1965; see Heywood ch. 13),
/// with `p_max` the cylinder's peak pressure (bar) and `S̄_p = 2·stroke·n` the mean piston
/// speed (m/s), here evaluated from each throw's instantaneous speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Constant term A, bar. Default 0.5.
    pub a_bar: f64,
    /// Peak-pressure coefficient B (bar per bar). Default 0.005.
    pub b: f64,
    /// Linear coefficient C, bar per (m/s). Default 0.08.
    pub c_bar_per_mps: f64,
    /// Quadratic coefficient D, bar per (m/s)². Default 0.0009.
    pub d_bar_per_mps2: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Friction {
            a_bar: 0.5,
            b: 0.005,
            c_bar_per_mps: 0.08,
            d_bar_per_mps2: 0.0009,
        }
    }
}

impl Friction {
    /// No friction at all (free-vibration checks).
    pub const NONE: Friction = Friction {
        a_bar: 0.0,
        b: 0.0,
        c_bar_per_mps: 0.0,
        d_bar_per_mps2: 0.0,
    };
}

/// The engine: geometry, gas exchange, combustion, friction.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineConfig {
    /// Cylinders N (1..=12; tested with 3, 4, 5, 6, 8). Inline engine, cylinder `c` is the
    /// `c`-th throw from the nose. Default 4.
    pub cylinders: u8,
    /// Firing order (a permutation of 1..=N), equal intervals of 720/N degrees.
    /// Default [`default_firing_order`] (1-3-4-2 for four cylinders).
    pub firing_order: Vec<u8>,
    /// Bore, m. Default 0.086.
    pub bore_m: f64,
    /// Stroke, m. Default 0.086 (0.5 L per cylinder).
    pub stroke_m: f64,
    /// Connecting rod length, m. Default 0.1435.
    pub conrod_m: f64,
    /// Compression ratio. Default 10.5.
    pub compression_ratio: f64,
    /// Reciprocating mass per cylinder (piston, rings, pin, ~1/3 of the rod), kg. Default 0.55.
    pub reciprocating_mass_kg: f64,
    /// Constant rotating inertia per throw (crank pin, webs, counterweights, ~2/3 of the rod
    /// at the pin radius), kg·m². Default 0.0025.
    pub throw_inertia_kgm2: f64,
    /// Polytropic exponent κ of compression and expansion (also the ratio of specific heats
    /// in the heat-release equation). Default 1.3.
    pub polytropic_exponent: f64,
    /// Manifold (intake) pressure at load 0, bar absolute. Default 0.3.
    pub manifold_min_bar: f64,
    /// Manifold pressure at load 1 (full load), bar absolute. Default 1.0.
    pub manifold_max_bar: f64,
    /// Manifold filling time constant (the throttle-to-pressure lag), s. Default 0.05.
    pub manifold_time_constant_s: f64,
    /// Exhaust back pressure, bar absolute. Default 1.05.
    pub exhaust_bar: f64,
    /// Crankcase pressure (acts under the piston), bar absolute. Default 1.0.
    pub crankcase_bar: f64,
    /// Exhaust valve opening, degrees after firing TDC; the pressure blends from the
    /// polytropic curve to the exhaust pressure between EVO and BDC. Default 140.
    pub exhaust_valve_open_deg: f64,
    /// Combustion (Wiebe) parameters.
    pub wiebe: Wiebe,
    /// Net indicated mean effective pressure at full load (load 1, nominal heat), bar; the
    /// heat released per combustion is scaled to give it. Default 11.
    pub imep_full_load_bar: f64,
    /// Friction.
    pub friction: Friction,
}

/// The usual firing order for `n` cylinders of an inline engine: 1-2-3, 1-3-4-2, 1-2-4-5-3,
/// 1-5-3-6-2-4, 1-6-2-5-8-3-7-4 (straight eight); 1..=n in order otherwise.
pub fn default_firing_order(n: u8) -> Vec<u8> {
    match n {
        3 => vec![1, 2, 3],
        4 => vec![1, 3, 4, 2],
        5 => vec![1, 2, 4, 5, 3],
        6 => vec![1, 5, 3, 6, 2, 4],
        8 => vec![1, 6, 2, 5, 8, 3, 7, 4],
        _ => (1..=n).collect(),
    }
}

impl Default for EngineConfig {
    fn default() -> Self {
        EngineConfig {
            cylinders: 4,
            firing_order: default_firing_order(4),
            bore_m: 0.086,
            stroke_m: 0.086,
            conrod_m: 0.1435,
            compression_ratio: 10.5,
            reciprocating_mass_kg: 0.55,
            throw_inertia_kgm2: 0.0025,
            polytropic_exponent: 1.3,
            manifold_min_bar: 0.3,
            manifold_max_bar: 1.0,
            manifold_time_constant_s: 0.05,
            exhaust_bar: 1.05,
            crankcase_bar: 1.0,
            exhaust_valve_open_deg: 140.0,
            wiebe: Wiebe::default(),
            imep_full_load_bar: 11.0,
            friction: Friction::default(),
        }
    }
}

impl EngineConfig {
    /// The defaults with `n` cylinders and [`default_firing_order`].
    pub fn with_cylinders(n: u8) -> Self {
        EngineConfig {
            cylinders: n,
            firing_order: default_firing_order(n),
            ..Self::default()
        }
    }
}

/// How the crank twists.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Torsion {
    /// Nose and flywheel lumps joined by a torsional spring whose stiffness is chosen so that
    /// the first torsional mode (with the angle-mean inertias) is `mode_hz`; viscous damping
    /// with modal damping ratio `damping_ratio`.
    TwoMass {
        /// First torsional natural frequency, Hz.
        mode_hz: f64,
        /// Modal damping ratio ζ of that mode (crank damper plus material damping).
        damping_ratio: f64,
    },
    /// One rigid inertia (no twist).
    Rigid,
}

impl Torsion {
    /// The default: 300 Hz, ζ = 0.05 (a soft nose, as with a pulley-mounted tone wheel).
    pub const DEFAULT: Torsion = Torsion::TwoMass {
        mode_hz: 300.0,
        damping_ratio: 0.05,
    };
    /// A stiff crank: 900 Hz, ζ = 0.05.
    pub const STIFF: Torsion = Torsion::TwoMass {
        mode_hz: 900.0,
        damping_ratio: 0.05,
    };
}

/// The crank's lumped inertias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrankConfig {
    /// Nose lump without throws (pulley, damper hub, timing gear, front crank nose), kg·m².
    /// Default 0.008.
    pub nose_inertia_kgm2: f64,
    /// Flywheel lump without throws (flywheel, clutch, rear flange), kg·m². Default 0.12.
    pub flywheel_inertia_kgm2: f64,
    /// Torsion model. Default [`Torsion::DEFAULT`] (two masses, 300 Hz).
    pub torsion: Torsion,
}

impl Default for CrankConfig {
    fn default() -> Self {
        CrankConfig {
            nose_inertia_kgm2: 0.008,
            flywheel_inertia_kgm2: 0.12,
            torsion: Torsion::DEFAULT,
        }
    }
}

/// Where the tone wheel is mounted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// On the crank nose (pulley end): sees the torsional oscillation.
    Nose,
    /// On the flywheel.
    Flywheel,
}

/// The crank (and cam) sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// The tone wheel. Default 36-1.
    pub wheel: Wheel,
    /// Which lump carries it. Default [`Location::Nose`].
    pub location: Location,
    /// Cycle angle of cylinder 1's firing TDC, degrees (0 ≤ x < 720), cycle angle 0 being the
    /// first reference tooth after the cam edge (docs/tooth-event-csv.md). Default 90.
    pub tdc_offset_deg: f64,
    /// Cycle angle of the cam edge, degrees; must lie in the revolution before cycle angle 0
    /// (360 < x < 720). The cam is driven from the nose. Default 663 (57° before).
    pub cam_angle_deg: f64,
    /// Standard deviation of each tooth's angular position error, degrees (fixed per wheel
    /// from the seed). Default 0.
    pub tooth_error_deg: f64,
    /// Timer resolution, ns (times are floored to a multiple; 0 or 1 = none). Default 500.
    pub resolution_ns: u64,
    /// Gaussian timing jitter added to each edge before quantisation, ns (σ). Default 0.
    pub jitter_ns: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            wheel: Wheel::W36_1,
            location: Location::Nose,
            tdc_offset_deg: 90.0,
            cam_angle_deg: 663.0,
            tooth_error_deg: 0.0,
            resolution_ns: 500,
            jitter_ns: 0.0,
        }
    }
}

/// The dynamometer-like speed governor on the flywheel. Its load torque is the model
/// feed-forward (mean net engine torque at the current manifold pressure, minus `J·dω*/dt`)
/// plus a PI correction on the flywheel's sliding 720° mean speed (updated every firing
/// interval), through a first-order actuator lag. The PI integrator starts at the mean torque
/// the faults are expected to lose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Governor {
    /// Crossover of the speed loop, Hz (`Kp = J·2π f`, integral zero at `f/4`), limited to
    /// 1/6 of the engine-cycle rate (the speed is a sliding 720° mean, updated every 720/N
    /// degrees: 1.1 Hz at 800 rpm). Default 1.0.
    pub bandwidth_hz: f64,
    /// Actuator (load torque) time constant, s. Default 0.02.
    pub actuator_time_constant_s: f64,
}

impl Default for Governor {
    fn default() -> Self {
        Governor {
            bandwidth_hz: 1.0,
            actuator_time_constant_s: 0.02,
        }
    }
}

/// Operating schedule.
#[derive(Clone, Debug, PartialEq)]
pub struct Operation {
    /// Target speed: `(time s, rpm)` points, linear in between, constant before the first
    /// and after the last. Ramps up to ±1000 rpm/s are the intended range.
    pub speed_points: Vec<(f64, f64)>,
    /// Base load (throttle) 0..1; manifold pressure = min + (max − min)·load. Default 0.3.
    pub load: f64,
    /// Load (throttle) steps: `(time s, new base load)`, in time order.
    pub load_steps: Vec<(f64, f64)>,
    /// Extra load added to the base load per +1000 rpm/s of target ramp (the driver opens the
    /// throttle to accelerate, closes it to decelerate). Default 0.2.
    pub ramp_load_per_krpm_s: f64,
    /// External load-torque steps on the flywheel, not known to the governor's feed-forward
    /// (an accessory switching on): `(time s, extra torque N·m)` in time order, each replacing
    /// the previous.
    pub torque_steps: Vec<(f64, f64)>,
    /// The speed governor.
    pub governor: Governor,
}

impl Operation {
    /// Constant `rpm` at load 0.3.
    pub fn constant(rpm: f64) -> Operation {
        Operation {
            speed_points: vec![(0.0, rpm)],
            load: 0.3,
            load_steps: Vec::new(),
            ramp_load_per_krpm_s: 0.2,
            torque_steps: Vec::new(),
            governor: Governor::default(),
        }
    }
}

/// What a faulty cylinder does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// No heat release on every combustion (100 % misfire).
    Continuous,
    /// Each combustion misfires with this probability (0..1).
    Random(f64),
    /// Every combustion releases only this fraction of the nominal heat (partial burn).
    Weak(f64),
}

/// A fault on one cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// Cylinder number (1-based).
    pub cylinder: u8,
    /// What it does.
    pub kind: FaultKind,
}

/// A whole simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// The engine.
    pub engine: EngineConfig,
    /// The crank.
    pub crank: CrankConfig,
    /// The sensor.
    pub sensor: SensorConfig,
    /// The operating schedule.
    pub operation: Operation,
    /// Faults (empty = healthy; several entries = a set of cylinders).
    pub faults: Vec<Fault>,
    /// Cycle-to-cycle variation: σ of the Gaussian scale of each combustion's heat, percent
    /// (0–5 typical). Default 2.
    pub ccv_sigma_pct: f64,
    /// Seed of every random choice. Default 1.
    pub seed: u64,
    /// Engine cycles (720° of flywheel rotation) recorded after the warm-up.
    pub cycles: u32,
    /// Cycles simulated and discarded first (the start transient). Default 10.
    pub warmup_cycles: u32,
    /// Integration steps per (shortest) tooth interval at the highest target speed + 10 %.
    /// Default 20.
    pub steps_per_tooth: u32,
    /// Largest crank angle per step, degrees. Default 1.
    pub max_deg_per_step: f64,
    /// Record a [`crate::TracePoint`] every this many steps during the recorded part
    /// (0 = no trace). Default 0.
    pub trace_every: u32,
}

impl SimConfig {
    /// A healthy default engine at constant `rpm` for `cycles` recorded cycles.
    pub fn new(rpm: f64, cycles: u32) -> SimConfig {
        SimConfig {
            engine: EngineConfig::default(),
            crank: CrankConfig::default(),
            sensor: SensorConfig::default(),
            operation: Operation::constant(rpm),
            faults: Vec::new(),
            ccv_sigma_pct: 2.0,
            seed: 1,
            cycles,
            warmup_cycles: 10,
            steps_per_tooth: 20,
            max_deg_per_step: 1.0,
            trace_every: 0,
        }
    }

    /// Adds a fault on `cylinder`.
    pub fn with_fault(mut self, cylinder: u8, kind: FaultKind) -> SimConfig {
        self.faults.push(Fault { cylinder, kind });
        self
    }
}

/// Why a configuration was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    /// A field is out of its range; the message names it.
    Invalid(String),
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Invalid(s) => write!(f, "invalid configuration: {s}"),
        }
    }
}

impl std::error::Error for ConfigError {}

pub(crate) fn check(ok: bool, what: &str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid(what.to_string()))
    }
}
