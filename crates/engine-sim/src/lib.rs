//! Hybrid (switched second-order) engine model producing crank tone-wheel tooth timing, with
//! misfire scenarios: the model of *Misfire fault detection in spark ignition engine using
//! hybrid model* (2010), chapter 5, with the parameters of its Table 7.1 and the scenarios of
//! its sections 7.3 - 7.5. Equation numbers in the docs are the thesis's.
//!
//! ```
//! use engine_sim::{simulate, CylinderFault, EngineConfig, FiringOrder};
//! use misfire::Wheel;
//!
//! let mut cfg = EngineConfig::new(FiringOrder::parse("1-3-4-2").unwrap(), Wheel::W36_1, 800.0);
//! cfg.set_fault(3, CylinderFault { misfire_probability: 1.0, gain: 1.0 });
//! let out = simulate(&cfg, 10).unwrap();
//! assert_eq!(out.events.iter().filter(|e| e.channel == misfire::Channel::Cam).count(), 10);
//! assert!(out.combustions.iter().filter(|c| c.cylinder == 3).all(|c| c.misfire));
//! ```
//!
//! How the model's output becomes crank speed, and the calibration, are described in
//! [`engine`]. Throughput (criterion, `cargo bench -p engine-sim --bench simulate`): about
//! 0.85 ms per engine cycle for 4 cylinders on a 36-1 wheel at 800 rpm (2880 RK4 steps of
//! 0.25 degrees), i.e. about 1 200 cycles per second, 175 times real time; building a
//! simulator (three calibration runs) about 50 ms.
#![forbid(unsafe_code)]

pub mod config;
pub mod dynamics;
pub mod engine;
pub mod firing;
pub mod fuzz_entry;
pub mod params;
pub mod physical;
pub mod rng;
pub mod sensor;
pub mod slider_crank;
pub mod torque;

pub use config::{ConfigError, CylinderFault, EngineConfig, NoiseParams};
pub use dynamics::Dynamics;
pub use engine::{Calibration, CombustionEvent, SimOutput, Simulator, simulate};
pub use firing::{FiringOrder, FiringOrderError};
pub use params::ModelParams;
pub use physical::PhysicalParams;
pub use sensor::SensorParams;
