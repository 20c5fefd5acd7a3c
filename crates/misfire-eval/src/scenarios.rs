//! The simulated engines of the goals of issue 3: 4 cylinders, 36-1 wheel, 3 % cycle-to-cycle
//! variation, 0.05 degree tooth error, 0.5 us timer.

use engine_sim::{CylinderFault, EngineConfig, FiringOrder};

/// A goal engine at `rpm` and `load` with seed `seed`, healthy.
pub fn goal_engine(rpm: f64, load: f64, seed: u64) -> EngineConfig {
    let order = FiringOrder::parse("1-3-4-2").unwrap_or_else(|_| unreachable!("valid literal"));
    let mut cfg = EngineConfig::new(order, crate::run::GOAL_WHEEL, rpm);
    cfg.load = load;
    cfg.seed = seed;
    cfg.noise.cycle_variation = 0.03;
    cfg.sensor.spacing_error_sd_deg = 0.05;
    cfg.sensor.quantum_ns = 500;
    cfg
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
