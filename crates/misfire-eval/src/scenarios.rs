//! The simulated engines of the detection goals: 4 cylinders, 36-1 wheel (and a 60-2 row),
//! 3 % cycle-to-cycle variation, 0.05 degree tooth error, 0.5 us timer, on either of
//! `engine-sim`'s dynamics.

use engine_sim::{CylinderFault, EngineConfig, FiringOrder};
use misfire::Wheel;

/// Which engine model a scenario runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// The thesis's hybrid model (`engine_sim::Dynamics::Thesis`, Eq 5.16), with the thesis's
    /// 10 % additive speed noise.
    Thesis,
    /// The physical torque balance of a 2.0 l inline four
    /// (`engine_sim::Dynamics::TorqueBalance` with its default parameters), no additive speed
    /// noise.
    TorqueBalance,
}

impl Model {
    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Model::Thesis => "thesis model",
            Model::TorqueBalance => "torque balance",
        }
    }
}

/// The integration step of the torque-balance runs, degrees: 1 instead of the simulator's
/// 0.25 default, four times faster; over 200 cycles with 20 % misfire at 800 rpm / load 0.2,
/// 4000 / 1.0 and 6000 / 0.2 every tooth edge lies within 15 ns of the 0.25-degree run's (the
/// timer's quantum is 500 ns).
pub const TORQUE_BALANCE_STEP_DEG: f64 = 1.0;

/// Above this speed the torque-balance engine runs without the simulator's idle-speed governor
/// (a real idle speed control is off above idle; with it a 20 % misfire keeps the engine
/// ringing for several strokes after each misfire).
pub const IDLE_GOVERNOR_MAX_RPM: f64 = 1000.0;

/// A goal engine on `model` with `wheel` at `rpm` and `load` with seed `seed`, healthy.
pub fn goal_engine_on(model: Model, wheel: Wheel, rpm: f64, load: f64, seed: u64) -> EngineConfig {
    let order = FiringOrder::parse("1-3-4-2").unwrap_or_else(|_| unreachable!("valid literal"));
    let mut cfg = match model {
        Model::Thesis => EngineConfig::new(order, wheel, rpm),
        Model::TorqueBalance => {
            let mut c = EngineConfig::torque_balance(order, wheel, rpm, load);
            c.max_step_deg = TORQUE_BALANCE_STEP_DEG;
            // The idle-speed governor acts at idle only.
            if rpm > IDLE_GOVERNOR_MAX_RPM {
                c.governor_gain = 0.0;
            }
            c
        }
    };
    cfg.load = load;
    cfg.seed = seed;
    cfg.noise.cycle_variation = 0.03;
    cfg.sensor.spacing_error_sd_deg = 0.05;
    cfg.sensor.quantum_ns = 500;
    cfg
}

/// A goal engine on the thesis model with the 36-1 wheel.
pub fn goal_engine(rpm: f64, load: f64, seed: u64) -> EngineConfig {
    goal_engine_on(Model::Thesis, crate::run::GOAL_WHEEL, rpm, load, seed)
}

/// `cfg` with cylinder `cyl` misfiring with probability `p`.
pub fn with_misfire(mut cfg: EngineConfig, cyl: u8, p: f64) -> EngineConfig {
    cfg.set_fault(
        cyl,
        CylinderFault {
            misfire_probability: p,
            gain: 1.0,
        },
    );
    cfg
}
