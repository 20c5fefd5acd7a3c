//! Engine models producing crank tone-wheel tooth timing, with misfire scenarios.
//!
//! Two crankshaft dynamics ([`Dynamics`], on [`EngineConfig::dynamics`]):
//!
//! * [`Dynamics::Thesis`] (the default): the hybrid (switched second-order) model of
//!   *Misfire fault detection in spark ignition engine using hybrid model* (2010), chapter 5,
//!   with the parameters of its Table 7.1 and the scenarios of its sections 7.3 - 7.5.
//!   Equation numbers in the docs are the thesis's. How its output becomes crank speed, and
//!   the calibration, are described in [`engine`].
//! * [`Dynamics::TorqueBalance`] ([`EngineConfig::torque_balance`]): the physical torque
//!   balance of the crankshaft, with combustion and compression torques, slider-crank
//!   reciprocating inertia, friction and load ([`torque`], [`slider_crank`], [`physical`],
//!   `docs/engine-sim.md`): a misfire removes one cylinder's indicated work whatever the
//!   speed.
//!
//! ```
//! use engine_sim::{simulate, CylinderFault, EngineConfig, FiringOrder};
//! use misfire::Wheel;
//!
//! let mut cfg = EngineConfig::new(FiringOrder::parse("1-3-4-2").unwrap(), Wheel::W36_1, 800.0);
//! cfg.set_fault(3, CylinderFault::misfiring(1.0));
//! let out = simulate(&cfg, 10).unwrap();
//! assert_eq!(out.events.iter().filter(|e| e.channel == misfire::Channel::Cam).count(), 10);
//! assert!(out.combustions.iter().filter(|c| c.cylinder == 3).all(|c| c.misfire));
//!
//! // The same engine with the physical dynamics at 6000 rpm, light load.
//! let mut cfg = EngineConfig::torque_balance(FiringOrder::common(4).unwrap(), Wheel::W36_1, 6000.0, 0.2);
//! cfg.set_fault(3, CylinderFault::misfiring(1.0));
//! let out = simulate(&cfg, 10).unwrap();
//! assert!(out.combustions.iter().filter(|c| c.cylinder == 3).all(|c| c.misfire));
//! ```
//!
//! Cost (criterion, `cargo bench -p engine-sim --bench simulate` prints the throughput: 4
//! cylinders, 36-1 wheel, 800 rpm, default noise, 0.25 degree RK4 steps): the torque balance
//! takes about 4 times as long per engine cycle as the thesis dynamics (per step three
//! evaluations of every cylinder's slider crank, compression and combustion torque); building
//! a simulator (its calibration) takes some tens of milliseconds.
#![forbid(unsafe_code)]

pub mod config;
pub mod dynamics;
pub mod engine;
pub mod firing;
#[cfg(any(test, feature = "fuzzing"))]
#[doc(hidden)]
pub mod fuzzing;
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
